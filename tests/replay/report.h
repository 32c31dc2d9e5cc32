// report.json and report.md of a replay: per scenario, per configuration exactly the keys of
// issue 6 (name, contact_frames, penetration_frames_ratio, max_penetration_m, float_frames_ratio,
// sliding_m_p95, jitter_m_p99, skating_ratio, overreach_frames_ratio), the extras under
// "details", and the targets check of toes+probes+lock with the frames that miss.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/replay/replay.h"

namespace footfall::replay {

// The configuration the targets apply to, and the targets (issue 6).
inline constexpr const char* kTargetConfiguration = "toes+probes+lock";
inline constexpr float kTargetFloatRatio = 0.01f;
inline constexpr float kTargetSliding_m = 0.01f;
inline constexpr float kTargetJitter_m = 0.01f;

struct TargetCheck {
  bool met = true;
  std::vector<std::string> misses;  // "float 3.2% (target < 1%)"
};
TargetCheck CheckTargets(const Metrics& m);

// Where the data of a result comes from, with its licenses (one line for a report).
extern const char* const kAttribution;

// A configuration's metrics under exactly the keys of issue 6 (report.json).
nlohmann::json IssueKeys(const std::string& name, const Metrics& m);

nlohmann::json ScenarioJson(const ScenarioResult& result, const FootClip& clip);
// One scenario's report.md body (plots referenced relative to the scenario's folder, or
// `plot_prefix` + file when embedded in a summary).
std::string ScenarioMarkdown(const ScenarioResult& result, const FootClip& clip,
                             const std::string& plot_prefix);
// The summary of several scenarios (--all-scenarios): one table per scenario and the seed's
// comparisons.
std::string SummaryMarkdown(const std::vector<ScenarioResult>& results, const FootClip& clip);

bool WriteText(const std::filesystem::path& path, const std::string& text);

}  // namespace footfall::replay
