// footfall-solver-figure: draws what the ankle and toes algorithms do on a slope, a bump and a
// step edge (side view, the real solver on analytic ground), as SVG for the README.
//   footfall-solver-figure --out docs/ankle_vs_toes.svg
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <glm/gtc/quaternion.hpp>
#include <string>
#include <vector>

#include "server/core/solver.h"
#include "tests/core/analytic_ground.h"

namespace {

using footfall::testing::AnalyticGround;
namespace core = footfall::core;

constexpr float kPanelWidthPx = 330.0f, kPanelHeightPx = 250.0f, kPixelsPerM = 600.0f;
constexpr float kViewMinZ = -0.26f, kViewMinY = -0.14f;  // meters, lower left of a panel

struct Panel {
  std::string title;
  AnalyticGround ground;
  float ankle_z_m;  // where the animated ankle is, along the walk (+Z)
};

struct Style {
  std::string label, color;
  core::Algorithm algorithm;
  uint32_t probes;
};

// A foot outline in the foot's frame (+Z forward, +Y up), ankle joint at the origin, meters.
std::vector<glm::vec3> FootOutline(float foot_height_m) {
  const float s = -foot_height_m;
  return {{0, s, -0.07f},   {0, s, 0.17f},      {0, s + 0.035f, 0.18f}, {0, s + 0.06f, 0.08f},
          {0, 0.04f, 0.0f}, {0, 0.05f, -0.05f}, {0, s + 0.05f, -0.075f}};
}

std::string Point(float x0, float y0, const glm::vec3& p) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.1f,%.1f", x0 + (p.z - kViewMinZ) * kPixelsPerM,
                y0 + kPanelHeightPx - (p.y - kViewMinY) * kPixelsPerM);
  return buffer;
}

std::string Polygon(float x0, float y0, const std::vector<glm::vec3>& points,
                    const std::string& attributes) {
  std::string s = "<polygon points=\"";
  for (const glm::vec3& p : points) s += Point(x0, y0, p) + " ";
  return s + "\" " + attributes + "/>\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "docs/ankle_vs_toes.svg";
  CLI::App app{"footfall-solver-figure: ankle vs toes algorithms on a slope, a bump, a step"};
  app.add_option("--out", out, "SVG file to write")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  std::vector<Panel> panels(3);
  const float slope = 25.0f * 3.14159265f / 180.0f;
  panels[0].title = "25 degree slope";
  panels[0].ground.AddPlane({0, 0, 0}, {0, 1.0f, -std::tan(slope)});
  panels[0].ankle_z_m = 0.0f;
  panels[1].title = "convex bump (r = 0.25 m)";
  panels[1].ground.AddFloor(0.0f).AddSphere({0, -0.17f, 0.0f}, 0.25f);
  panels[1].ankle_z_m = -0.1f;
  panels[2].title = "step edge (15 cm), half the foot over it";
  panels[2].ground.AddFloor(0.0f).AddBox({-1, 0, 0.0f}, {1, 0.15f, 1});
  panels[2].ankle_z_m = -0.03f;

  const std::vector<Style> styles = {
      {"ankle, 1 ray (seed III-B)", "#d62728", core::Algorithm::kAnkle, 1},
      {"toes, 1 ray (seed III-C)", "#1f77b4", core::Algorithm::kToes, 1},
      {"toes, 5-ray footprint", "#2ca02c", core::Algorithm::kToes, 5}};
  const float width = kPanelWidthPx * panels.size() + 20.0f;
  const float height = kPanelHeightPx + 110.0f;
  std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(width) +
                    "\" height=\"" + std::to_string(height) +
                    "\" font-family=\"sans-serif\" font-size=\"12\">\n"
                    "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  for (size_t p = 0; p < panels.size(); ++p) {
    const float x0 = 10.0f + p * kPanelWidthPx, y0 = 30.0f;
    Panel& panel = panels[p];
    const std::string clip = "panel" + std::to_string(p);
    svg += "<clipPath id=\"" + clip + "\"><rect x=\"" + std::to_string(x0) + "\" y=\"" +
           std::to_string(y0) + "\" width=\"" + std::to_string(kPanelWidthPx - 6) + "\" height=\"" +
           std::to_string(kPanelHeightPx) + "\"/></clipPath>\n<g clip-path=\"url(#" + clip +
           ")\">\n";
    svg += "<text x=\"" + std::to_string(x0 + 8) + "\" y=\"" + std::to_string(y0 + 16) +
           "\" font-weight=\"bold\">" + panel.title + "</text>\n";
    // Ground profile, sampled with the same rays the solver uses.
    std::vector<core::GroundRay> rays;
    for (int i = 0; i <= 200; ++i) {
      core::GroundRay ray;
      ray.origin = {0.0f, 2.0f, kViewMinZ + i * (kPanelWidthPx / kPixelsPerM) / 200.0f};
      ray.max_distance_m = 4.0f;
      rays.push_back(ray);
    }
    std::vector<core::GroundHit> hits(rays.size());
    panel.ground.CastRays(rays, hits);
    std::vector<glm::vec3> profile;
    for (const core::GroundHit& hit : hits) {
      if (hit.hit) profile.push_back(hit.point);
    }
    profile.push_back({0, kViewMinY, profile.back().z});
    profile.push_back({0, kViewMinY, profile.front().z});
    svg += Polygon(x0, y0, profile, "fill=\"#e6e0d4\" stroke=\"#8c7b5a\" stroke-width=\"1.5\"");

    // The animated foot: flat, its sole 3 cm above the highest ground under it.
    core::SolverSettings settings;
    const float ground_y = std::max(hits[static_cast<size_t>((panel.ankle_z_m - kViewMinZ) /
                                                             (kPanelWidthPx / kPixelsPerM) * 200)]
                                        .point.y,
                                    hits[static_cast<size_t>((panel.ankle_z_m + 0.12f - kViewMinZ) /
                                                             (kPanelWidthPx / kPixelsPerM) * 200)]
                                        .point.y);
    core::FootInput foot;
    foot.ankle_position = {0.0f, ground_y + settings.foot_height_m + 0.03f, panel.ankle_z_m};
    foot.toe_position = foot.ankle_position + glm::vec3(0.0f, -0.05f, 0.12f);
    foot.contact_weight = 1.0f;
    std::vector<glm::vec3> animated;
    for (const glm::vec3& q : FootOutline(settings.foot_height_m)) {
      animated.push_back(foot.ankle_position + q);
    }
    svg += Polygon(x0, y0, animated,
                   "fill=\"none\" stroke=\"#777\" stroke-width=\"1.2\" stroke-dasharray=\"4 3\"");
    for (const Style& style : styles) {
      settings.algorithm = style.algorithm;
      settings.probe_count = style.probes;
      core::CharacterInput input;
      input.root_position = foot.ankle_position - glm::vec3(0, settings.foot_height_m, 0);
      input.feet = std::span<const core::FootInput>(&foot, 1);
      core::CharacterOutput output;
      core::SolveCharacter(panel.ground, settings, input, nullptr, &output);
      const core::FootOutput& solved = output.feet[0];
      std::vector<glm::vec3> outline;
      for (const glm::vec3& q : FootOutline(settings.foot_height_m)) {
        outline.push_back(solved.ik_position + solved.ik_rotation * q);
      }
      svg += Polygon(x0, y0, outline,
                     "fill=\"" + style.color + "\" fill-opacity=\"0.18\" stroke=\"" + style.color +
                         "\" stroke-width=\"2\"");
    }
    svg += "</g>\n<rect x=\"" + std::to_string(x0) + "\" y=\"" + std::to_string(y0) +
           "\" width=\"" + std::to_string(kPanelWidthPx - 6) + "\" height=\"" +
           std::to_string(kPanelHeightPx) + "\" fill=\"none\" stroke=\"#ccc\"/>\n";
  }
  // Legend.
  float lx = 20.0f;
  const float ly = kPanelHeightPx + 60.0f;
  svg += "<line x1=\"" + std::to_string(lx) + "\" y1=\"" + std::to_string(ly - 4) + "\" x2=\"" +
         std::to_string(lx + 24) + "\" y2=\"" + std::to_string(ly - 4) +
         "\" stroke=\"#777\" stroke-width=\"1.5\" stroke-dasharray=\"4 3\"/>\n<text x=\"" +
         std::to_string(lx + 30) + "\" y=\"" + std::to_string(ly) + "\">animated foot</text>\n";
  lx += 140.0f;
  for (const Style& style : styles) {
    svg += "<rect x=\"" + std::to_string(lx) + "\" y=\"" + std::to_string(ly - 10) +
           "\" width=\"24\" height=\"10\" fill=\"" + style.color +
           "\" fill-opacity=\"0.3\" stroke=\"" + style.color + "\"/>\n<text x=\"" +
           std::to_string(lx + 30) + "\" y=\"" + std::to_string(ly) + "\">" + style.label +
           "</text>\n";
    lx += 230.0f;
  }
  svg +=
      "<text x=\"20\" y=\"" + std::to_string(ly + 30) +
      "\" fill=\"#555\">Side view, walking to the right; the real solver (server/core) on analytic "
      "ground; foot_height 8 cm, contact weight 1.</text>\n</svg>\n";
  std::ofstream(out) << svg;
  std::printf("wrote %s\n", out.c_str());
  return 0;
}
