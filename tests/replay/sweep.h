// The sweep (issue 10): every clip x every level x several random walkable straight paths, with
// every configuration and both contact sources, summarized per metric as the median and the
// worst over all runs, with the worst run's reproduction command.
//
//   footfall-replay --sweep --out sweep-out              the full sweep (docs/EVALUATION.md)
//   footfall-replay --sweep --sweep-short --out out      the short sweep of the quality test
//
// Runs. For each clip (every .bvh of data/mocap, joints and units detected: clip.h) and each
// level (the real levels of data/levels and the generated terrains of terrain_gen.h), `paths`
// random walkable paths (FindRandomPaths, seeded), each a run of its own. Variants, on the first
// path of every level:
//   from_frame_0   a clip whose first frame is an inserted T-pose, replayed from that frame
//                  (the other runs start after it)
//   teleport       at mid-clip the character jumps to the start of the second path
// Contact agreement (derived contact only): per foot-frame the server's contact weight >= 0.5
// against the clip's own contact (clip_contact.h): precision, recall, F1; per clip phase the
// offsets of the server's phase start and end (frames; the overlapping server phase).
//
// Exclusion rule (stated in the report): a run is excluded from the targets when the `none`
// configuration shows that the ground asks more than the leg can give: in more than
// kExcludeFarFraction of its contact foot-frames the ground under the planted foot lies more
// than pelvis_max_offset_m (0.35 m) below, or more than kMaxRiseAboveFloor_m above, the
// animation's floor under the root. Excluded runs are listed with that reason.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "footfall/client.h"
#include "server/core/status.h"
#include "server/level/embree_device.h"
#include "tests/replay/path_probe.h"
#include "tests/replay/replay.h"

namespace footfall::replay {

inline constexpr float kExcludeFarFraction = 0.05f;
inline constexpr float kMaxRiseAboveFloor_m = 0.30f;

// Targets of issue 10 (the worst run and the median must meet them).
inline constexpr float kSweepPenetration = 0.005f;  // ratio of contact foot-frames > 1 cm deep
inline constexpr float kSweepFloat = 0.01f;         // ratio of contact foot-frames > 2 cm above
inline constexpr float kSweepSliding_m = 0.01f;     // p95
inline constexpr float kSweepJitter_m = 0.01f;      // p99
inline constexpr float kSweepOverreach = 0.0f;
inline constexpr float kSweepF1 = 0.95f;

struct SweepClip {
  std::string name;           // file stem: "cmu_02_01_walk"
  std::filesystem::path bvh;  // empty: the synthetic walk
  size_t first_frame = 0;     // after an inserted pose: 1
  bool has_inserted_pose = false;
  size_t max_frames = 0;  // 0: all
};

struct SweepLevel {
  std::string name;            // "nav_test", "stairs_r15_t30"
  std::filesystem::path path;  // a level file or "gen:NAME"
  std::vector<level::LayerRule> layer_rules;
  uint32_t ik_layer_mask = core::kAllLayers;
  uint32_t body_layer_mask = core::kAllLayers;
  float probe_from_y_m = std::numeric_limits<float>::quiet_NaN();  // PathSearch
  float margin_m = 2.5f;                                           // PathSearch
};

struct SweepOptions {
  std::vector<SweepClip> clips;
  std::vector<SweepLevel> levels;
  size_t paths = 3;
  uint32_t seed = 1;
  bool variants = true;  // from_frame_0 and teleport runs
  ReplayOptions replay;  // sources, configurations
  // Only the runs whose clip, level, path index and variant match (empty / -1: all): what the
  // reproduction command of a run sets.
  std::string only_clip, only_level, only_variant;
  int only_path = -1;
};

// Every clip of data_dir/mocap and the real levels of data_dir/levels that exist, and every
// generated terrain. `short_sweep`: two clips cut to 2.5 s, four terrains, two paths, no real
// level (the ctest quality test, under a minute).
SweepOptions DefaultSweep(const std::filesystem::path& data_dir, bool short_sweep);

struct ContactAgreement {
  size_t foot_frames = 0;
  float precision = 1.0f, recall = 1.0f, f1 = 1.0f;
  size_t phases = 0;             // clip phases
  size_t phases_matched = 0;     // with a server phase overlapping
  float phases_within_2 = 0.0f;  // fraction of clip phases whose start and end are within 2
                                 // frames of the matching server phase's
  float start_offset_p95_frames = 0.0f, end_offset_p95_frames = 0.0f;  // |offset|
};

struct SweepRunResult {
  std::string clip, level, variant;  // variant "base", "from_frame_0", "teleport"
  size_t path_index = 0;
  PathCandidate path;
  std::vector<ConfigurationResult> configurations;  // metrics only (no tracks)
  ContactAgreement agreement;                       // of the full configuration, derived
  std::string excluded;                             // why, when excluded; empty: counted
  std::string command;                              // reproduces the run
  double seconds = 0.0;
};

struct SweepResult {
  std::vector<SweepRunResult> runs;
  std::vector<std::string> skipped;  // levels or clips that could not run, and why
  size_t worst_run = 0;              // index of the full configuration's worst counted run
  double seconds = 0.0;
};

// Runs the sweep against a running server. `on_worst`: called with the worst run's scenario
// result (tracks included) and its clip, to draw its pictures.
core::StatusOr<SweepResult> RunSweep(
    footfall::Client& client, const level::EmbreeDevice& device, const SweepOptions& options,
    const std::function<void(const ScenarioResult&, const FootClip&, const ClipContacts&)>&
        on_worst);

ContactAgreement MeasureContactAgreement(const ClipContacts& contacts, const WalkerTrack& track);

nlohmann::json SweepJson(const SweepResult& result);
std::string SweepMarkdown(const SweepResult& result);

// True when the full configuration meets every target for both sources over the counted runs
// (worst and median); `misses` lists what does not.
bool SweepMeetsTargets(const SweepResult& result, std::vector<std::string>* misses);

}  // namespace footfall::replay
