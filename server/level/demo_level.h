// The embedded demo level, generated (no binary blob): a walk along +X through flat ground,
// 10 and 25 degree slopes, a field of bumps, a flight of stairs built twice (steps on layer
// kStepsLayer with a hidden ramp over them on kRampLayer: the seed's fake stairs; and steps
// alone, on both layers), a gap to fall into, and a low ceiling. Layout in demo_level.cc.
#pragma once

#include <cstdint>
#include <vector>

#include "server/level/mesh_data.h"

namespace footfall::level {

inline constexpr uint32_t kGroundLayer = 0;  // everything walkable that is not stairs
inline constexpr uint32_t kStepsLayer = 1;   // stair steps: foot rays see them
inline constexpr uint32_t kRampLayer = 2;    // the ramp hidden over the fake stairs: body only
inline constexpr uint32_t kCeilingLayer = 3;

// Demo geometry with group names ("ground", "slope10", "slope25", "bumps", "steps_fake",
// "ramp", "steps", "gap", "ceiling") and explicit layers.
MeshData BuildDemoLevel();

// Where each feature starts along the path (world X, meters), for tests and tools.
struct DemoLevelLayout {
  float slope10_begin_x, slope10_end_x;
  float slope25_begin_x, slope25_end_x;
  float bumps_begin_x, bumps_end_x;
  float fake_stairs_begin_x, fake_stairs_end_x;
  float step_stairs_begin_x, step_stairs_end_x;
  float stair_rise_m, stair_run_m;
  float gap_begin_x, gap_end_x;
  float ceiling_begin_x, ceiling_end_x, ceiling_height_m;
};
DemoLevelLayout DemoLayout();

}  // namespace footfall::level
