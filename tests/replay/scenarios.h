// The built-in scenarios of footfall-replay (--scenario NAME, --all-scenarios). Demo-level lanes
// are walked along +X by several walkers (characters of the same frames) whose starts are spaced
// by about the clip's travel (2.6 m for the CMU clip), so together they cover the lane's feature
// from its run-in to its run-out. Real levels are walked along one straight path each, found by
// FindWalkablePaths (path_probe.h) and written down here with the search that found it.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tests/replay/replay.h"

namespace footfall::replay {

// `data_dir`: ../shared/data (levels/nav_test.obj, levels/jungle/scene.gltf). Scenarios on real
// levels are listed even when the files are absent (running them then fails with NOT_FOUND).
std::vector<ScenarioSpec> BuiltinScenarios(const std::filesystem::path& data_dir);

// Demo-level layer masks: feet see ground and steps, the body sees ground and the ramp.
uint32_t DemoIkLayerMask();
uint32_t DemoBodyLayerMask();

}  // namespace footfall::replay
