// Renders a Level to SVG by casting rays through it (the same Embree scene the server queries):
// a top view (hillshaded heights, colored by layer, the ramp and ceiling layers drawn translucent
// over what lies under them) and vertical side sections along +X. Pure vector output (merged
// rectangles per color, simplified polylines), so the file stays small and diffs stay readable.
//
// Layers are colored by the demo level's meaning (server/level/demo_level.h): 0 ground, 1 steps,
// 2 ramp, 3 ceiling; any other layer gets a color of its own and is drawn like ground.
#pragma once

#include <string>
#include <vector>

#include "server/level/demo_level.h"
#include "server/level/level.h"

namespace footfall::tools {

// A vertical section of the level in the plane z = z_m, drawn from begin_x_m to end_x_m.
struct ProfileSection {
  std::string title;                       // e.g. the lane name
  std::string note;                        // one line of numbers under the title
  float z_m = 0.0f;                        // world Z of the section plane, meters
  float begin_x_m = 0.0f, end_x_m = 0.0f;  // world X range, meters
};

// A text label in the top view at world (x_m, z_m); `lane` labels also draw the lane's heading
// arrow from (x_m, z_m) to (arrow_end_x_m, z_m) when arrow_end_x_m > x_m.
struct TopLabel {
  std::string text;
  float x_m = 0.0f, z_m = 0.0f;                        // world, meters: where the text starts
  float arrow_begin_x_m = 0.0f, arrow_end_x_m = 0.0f;  // world X of the heading arrow, meters
  bool small = false;                                  // a feature note rather than a lane name
};

struct RenderOptions {
  std::string title;
  float top_cell_m = 0.1f;       // top view raster cell, meters [Limit: > 0]
  float profile_step_m = 0.02f;  // section sampling step along X, meters [Limit: > 0]
  int width_px = 1400;           // the SVG's width in pixels; its height keeps the aspect
  std::vector<ProfileSection> sections;
  std::vector<TopLabel> labels;
};

// Sections and labels for the demo level, one section per lane.
RenderOptions DemoRenderOptions(const level::DemoLevelLayout& layout);

// Three sections along X (at a quarter, half and three quarters of the Z extent) and no labels.
RenderOptions DefaultRenderOptions(const level::LevelInfo& info);

// The SVG document. Casts about (extent / top_cell_m)^2 rays for the top view plus four per
// section sample.
std::string RenderLevelSvg(const level::Level& level, const RenderOptions& options);

}  // namespace footfall::tools
