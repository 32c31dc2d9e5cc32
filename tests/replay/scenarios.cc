#include "tests/replay/scenarios.h"

#include <fmt/format.h>

#include "server/level/demo_level.h"

namespace footfall::replay {

namespace {

// Walkers along a demo lane, starting at each x (world, meters) on the lane's center line.
std::vector<PlacementOptions> LaneWalkers(const level::DemoLane& lane, std::vector<float> xs,
                                          Controller controller) {
  std::vector<PlacementOptions> walkers;
  for (float x : xs) {
    PlacementOptions p;
    p.start_m = {x, 0.0f, lane.z_center_m};
    p.heading_deg = 0.0f;
    p.controller = controller;
    walkers.push_back(p);
  }
  return walkers;
}

ScenarioSpec Demo(std::string name, std::string title, const level::DemoLane& lane,
                  std::vector<float> xs, Controller controller, std::string notes) {
  ScenarioSpec s;
  s.name = std::move(name);
  s.title = std::move(title);
  s.ik_layer_mask = DemoIkLayerMask();
  s.body_layer_mask = DemoBodyLayerMask();
  s.walkers = LaneWalkers(lane, std::move(xs), controller);
  s.notes = std::move(notes);
  return s;
}

}  // namespace

uint32_t DemoIkLayerMask() { return (1u << level::kGroundLayer) | (1u << level::kStepsLayer); }
uint32_t DemoBodyLayerMask() { return (1u << level::kGroundLayer) | (1u << level::kRampLayer); }

std::vector<ScenarioSpec> BuiltinScenarios(const std::filesystem::path& data_dir) {
  const level::DemoLevelLayout& demo = level::DemoLayout();
  // Five walkers 2.7 m apart cover x = 0.5 .. ~14 m: run-in, feature, run-out.
  const std::vector<float> lane = {0.5f, 3.2f, 5.9f, 8.6f, 11.3f};
  std::vector<ScenarioSpec> out;
  out.push_back(Demo("flat", "demo level, flat lane (z = 0): the reference walk", demo.flat, {1.0f},
                     Controller::kCapsule,
                     "The clip on flat ground at its own floor height: what `none` scores here "
                     "is the capture's own error against the estimated floor."));
  out.push_back(Demo("slope10", "demo level, 10 degree slope lane (z = 6): up, plateau, down",
                     demo.slope10.lane, lane, Controller::kCapsule,
                     "Up from x = 2 to 6 m, plateau to 9 m, down to 13 m."));
  out.push_back(Demo("slope25", "demo level, 25 degree slope lane (z = 12): up, plateau, down",
                     demo.slope25.lane, lane, Controller::kCapsule,
                     "Up from x = 2 to 6 m (1.87 m rise), plateau to 9 m, down to 13 m."));
  out.push_back(Demo("bumps", "demo level, bumps lane (z = 18): smooth bumps and dips",
                     demo.bumps.lane, {2.2f, 4.9f, 7.6f, 10.3f}, Controller::kCapsule,
                     "Sums of cosines up to 11.5 cm, rougher towards +X, on 7.5 cm triangles: "
                     "curved ground, where the seed prefers the toes algorithm."));
  out.push_back(Demo("fake_stairs",
                     "demo level, fake stairs (z = 24): steps for the feet, a ramp for the body",
                     demo.fake_stairs.lane, {0.6f, 2.9f, 5.2f, 7.5f}, Controller::kCapsule,
                     "9 steps of 17/28 cm up, a 1.5 m landing, 9 down. The capsule glides on the "
                     "ramp (body layers), the feet see the steps (seed IV-A)."));
  out.push_back(Demo("step_stairs",
                     "demo level, step stairs (z = 30): the same steps for feet and body",
                     demo.step_stairs.lane, {0.6f, 2.9f, 5.2f, 7.5f}, Controller::kStepRule,
                     "The same steps on the ground layer and no ramp: the capsule stands on the "
                     "steps and climbs them by the seed's step rule (II-C)."));

  // Real levels: the best candidate of `footfall-replay --probe-paths` (path_probe.h) for the
  // CMU clip, grid of 1/60 of the level's width, headings every 30 degrees, scored by how uneven
  // the ground under the feet is. Reproduce with the commands in the notes.
  ScenarioSpec nav;
  nav.name = "nav_test";
  nav.title = "nav_test.obj (recastnavigation, zlib, Mikko Mononen): across the hilly terrain";
  nav.level_path = data_dir / "levels" / "nav_test.obj";
  PlacementOptions nav_walker;
  nav_walker.start_m = {46.74f, -1.02f, -4.18f};
  nav_walker.heading_deg = 120.0f;
  nav.walkers = {nav_walker};
  nav.notes =
      "Path: the best of 15 walkable candidates of `footfall-replay --probe-paths --level "
      "nav_test.obj` (96 s; grid 1.52 m, headings every 30°): the triangulated hills east of the "
      "buildings, mean |ground under the ankles - root| 0.16 m, root rise 1.25 m.";
  out.push_back(nav);

  ScenarioSpec jungle;
  jungle.name = "jungle";
  jungle.title =
      "jungle scene.gltf (Lowpolyprincipal, CC-BY-4.0): across the uneven terrain under the trees";
  jungle.level_path = data_dir / "levels" / "jungle" / "scene.gltf";
  PlacementOptions jungle_walker;
  jungle_walker.start_m = {85.41f, -46.52f, 61.00f};
  jungle_walker.heading_deg = 150.0f;
  jungle.walkers = {jungle_walker};
  jungle.notes =
      "The file's own units, taken as meters (glTF's unit): a 390 m by 434 m scene of large, "
      "faceted low-poly terrain. Path: the best of `footfall-replay --probe-paths --level "
      "jungle/scene.gltf --probe-from-y 0` (51 s; grid 6.5 m, headings every 30°, ground "
      "probed from y = 0 so that the walk is on the terrain, not on roofs or canopies): mean "
      "|ground under the ankles - root| 0.20 m, root rise 1.06 m.";
  out.push_back(jungle);
  return out;
}

}  // namespace footfall::replay
