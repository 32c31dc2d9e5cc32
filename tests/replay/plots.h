// The replay's pictures (SVG, and PNG beside them when rsvg-convert is on PATH):
//   profile.svg     per configuration one panel: the ground profile along the path (grey), each
//                   foot's lowest sole point over the clip (left blue, right green; dots on
//                   contact frames, red where the sole is > 1 cm under the ground, orange where
//                   it floats > 2 cm), and under it the contact error strip (sole - ground, cm).
//   footprints.svg  per configuration a top view: the ground's height (tint), the hips' path,
//                   and every contact frame's sole (heel to ball) drawn faintly, so a planted
//                   foot is one crisp footprint and a sliding one a smear; worst frames circled.
// Distances along the path are measured from the first walker's start along its heading.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tests/replay/replay.h"

namespace footfall::replay {

// Writes both plots for `source` into `dir` and returns the files written (SVG and PNG).
std::vector<std::filesystem::path> WritePlots(const ScenarioResult& result, const FootClip& clip,
                                              const ClipContacts& contacts, ContactSource source,
                                              const std::filesystem::path& dir, bool png);

// The seed's stairs comparison: hips height along the path on fake and on step stairs (`none`
// and toes+probes+lock+pelvis), over the steps' profile. Written by --all-scenarios.
std::vector<std::filesystem::path> WriteStairsRootPlot(const ScenarioResult& fake,
                                                       const ScenarioResult& step,
                                                       const std::filesystem::path& dir, bool png);

}  // namespace footfall::replay
