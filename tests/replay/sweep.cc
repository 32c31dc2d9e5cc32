#include "tests/replay/sweep.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <optional>

#include "tests/replay/bvh.h"
#include "tests/replay/report.h"
#include "tests/replay/terrain_gen.h"

namespace footfall::replay {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kFull = "toes+probes+lock+pelvis";
constexpr float kPelvisReach_m = 0.35f;  // the solver's default pelvis_max_offset_m

float Median(std::vector<float> v) {
  if (v.empty()) return 0.0f;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

float P95(std::vector<float> v) {
  if (v.empty()) return 0.0f;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(0.95 * static_cast<double>(v.size())))];
}

uint32_t NameSeed(const std::string& a, const std::string& b, uint32_t seed) {
  uint32_t h = 2166136261u ^ seed;
  for (char c : a + "|" + b) h = (h ^ static_cast<uint8_t>(c)) * 16777619u;
  return h;
}

struct LoadedClip {
  std::string name;
  FootClip clip;
  ClipContacts contacts;
  bool has_inserted_pose = false;
  FootClip clip_from_0;  // with the inserted pose (has_inserted_pose only)
  ClipContacts contacts_from_0;
};

core::StatusOr<LoadedClip> LoadClip(const SweepClip& spec) {
  LoadedClip out;
  out.name = spec.name;
  if (spec.bvh.empty()) {
    out.clip = MakeSyntheticWalk(spec.max_frames > 0 ? spec.max_frames / 120.0 : 8.0);
    out.contacts = AnalyzeContacts(out.clip);
    return out;
  }
  auto bvh = LoadBvhFile(spec.bvh);
  if (!bvh.ok()) return bvh.status();
  auto joints = DetectClipJoints(*bvh, spec.bvh.filename().string());
  if (!joints.ok()) return joints.status();
  ClipOptions options;
  options.joints = *joints;
  options.unit_scale = DetectUnitScale(*bvh, *joints);
  out.has_inserted_pose = FirstFrameIsInsertedPose(*bvh, *joints, options.unit_scale);
  const auto make = [&](size_t first) -> core::StatusOr<FootClip> {
    options.first_frame = first;
    options.last_frame = spec.max_frames > 0 ? first + spec.max_frames : 0;
    return MakeFootClip(*bvh, spec.bvh.filename().string(), options);
  };
  auto clip = make(out.has_inserted_pose ? 1 : 0);
  if (!clip.ok()) return clip.status();
  out.clip = std::move(*clip);
  out.contacts = AnalyzeContacts(out.clip);
  if (out.has_inserted_pose) {
    auto from_0 = make(0);
    if (!from_0.ok()) return from_0.status();
    out.clip_from_0 = std::move(*from_0);
    out.contacts_from_0 = AnalyzeContacts(out.clip_from_0);
  }
  return out;
}

// The exclusion rule of sweep.h, on the `none` configuration's track.
std::string ExclusionReason(const ScenarioResult& scenario, const ClipContacts& contacts) {
  const ConfigurationResult* none = nullptr;
  for (const ConfigurationResult& c : scenario.configurations) {
    if (c.name == "none") none = &c;
  }
  if (none == nullptr || none->tracks.empty()) return "";
  size_t contact = 0, far = 0;
  float worst = 0.0f;
  const WalkerTrack& track = none->tracks[0];
  const PlacedWalk& walk = scenario.walks[0];
  for (size_t f = 0; f < track.feet.size(); ++f) {
    for (size_t foot = 0; foot < kFeet; ++foot) {
      if (!contacts.feet[foot].contact[f]) continue;
      ++contact;
      const FootSample& s = track.feet[f][foot];
      float ground = -std::numeric_limits<float>::infinity();
      for (size_t k = 0; k < kSolePoints; ++k) {
        if (s.ground[k]) ground = std::max(ground, s.ground_y_m[k]);
      }
      if (std::isinf(ground)) continue;
      const float below = walk.frames[f].root_m.y - ground;
      if (below > kPelvisReach_m || -below > kMaxRiseAboveFloor_m) {
        ++far;
        worst = std::max(worst, std::abs(below));
      }
    }
  }
  if (contact == 0 || static_cast<float>(far) <= kExcludeFarFraction * static_cast<float>(contact))
    return "";
  return fmt::format(
      "the ground under {:.0f}% of the planted foot-frames lies beyond the leg's reach from the "
      "body (up to {:.2f} m from the root's ground; the rule allows {:.2f} m below, {:.2f} m "
      "above)",
      100.0 * static_cast<double>(far) / static_cast<double>(contact), worst, kPelvisReach_m,
      kMaxRiseAboveFloor_m);
}

// A score of how far the full configuration misses its targets (0: met), for the worst run.
float MissScore(const SweepRunResult& run) {
  float score = 0.0f;
  for (const ConfigurationResult& c : run.configurations) {
    if (c.name != kFull) continue;
    const Metrics& m = c.metrics;
    score = std::max(
        {score, m.penetration_frames_ratio / kSweepPenetration, m.float_frames_ratio / kSweepFloat,
         m.sliding_m_p95 / kSweepSliding_m, m.jitter_m_p99 / kSweepJitter_m,
         m.overreach_frames_ratio > 0.0f ? 1.0f + 100.0f * m.overreach_frames_ratio : 0.0f});
  }
  if (run.agreement.foot_frames > 0 && run.agreement.f1 < kSweepF1) {
    score = std::max(score, (1.0f - run.agreement.f1) / (1.0f - kSweepF1));
  }
  return score;
}

std::string Command(const SweepOptions& o, const SweepRunResult& r, bool short_sweep) {
  return fmt::format(
      "build/bin/footfall-replay --sweep{} --sweep-clip {} --sweep-level {} --sweep-path {} "
      "--sweep-variant {} --out sweep-repro",
      short_sweep ? " --sweep-short" : "", r.clip, r.level, r.path_index, r.variant);
  (void)o;
}

}  // namespace

SweepOptions DefaultSweep(const fs::path& data_dir, bool short_sweep) {
  SweepOptions o;
  std::vector<fs::path> bvhs;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(data_dir / "mocap", ec)) {
    if (entry.path().extension() == ".bvh") bvhs.push_back(entry.path());
  }
  std::sort(bvhs.begin(), bvhs.end());
  for (const fs::path& p : bvhs) o.clips.push_back({p.stem().string(), p, 0});
  const std::vector<TerrainSpec> terrains = SweepTerrains();
  if (short_sweep) {
    // Two clips of other subjects than the first solver was tuned on (or the synthetic walk),
    // 2.5 s each; four terrains; two paths; the full configuration only.
    std::vector<SweepClip> chosen;
    for (const SweepClip& c : o.clips) {
      if (c.name == "cmu_02_01_walk" || c.name == "cmu_16_30_turn") chosen.push_back(c);
    }
    if (chosen.empty()) chosen.push_back({"synthetic-walk", {}, 0});
    for (SweepClip& c : chosen) c.max_frames = 300;
    o.clips = chosen;
    for (const TerrainSpec& t : terrains) {
      if (t.name == "noise_a5_w0.6" || t.name == "slope15_h60" || t.name == "stairs_r15_t30" ||
          t.name == "mixed_far_4km") {
        o.levels.push_back({t.name, std::string(kGeneratedPrefix) + t.name});
      }
    }
    o.paths = 2;
    o.replay.only = {kFull};
    return o;
  }
  if (o.clips.empty()) o.clips.push_back({"synthetic-walk", {}, 0});
  if (fs::exists(data_dir / "levels" / "nav_test.obj")) {
    SweepLevel nav{"nav_test", data_dir / "levels" / "nav_test.obj"};
    o.levels.push_back(nav);
  }
  if (fs::exists(data_dir / "levels" / "jungle" / "scene.gltf")) {
    SweepLevel jungle{"jungle", data_dir / "levels" / "jungle" / "scene.gltf"};
    jungle.probe_from_y_m = 0.0f;  // the terrain under roofs and canopies
    jungle.margin_m = 40.0f;
    o.levels.push_back(jungle);
  }
  for (const TerrainSpec& t : terrains) {
    o.levels.push_back({t.name, std::string(kGeneratedPrefix) + t.name});
  }
  return o;
}

ContactAgreement MeasureContactAgreement(const ClipContacts& contacts, const WalkerTrack& track) {
  ContactAgreement a;
  size_t tp = 0, fp = 0, fn = 0;
  std::vector<float> start_offsets, end_offsets;
  size_t within = 0;
  for (size_t foot = 0; foot < kFeet; ++foot) {
    const FootContacts& c = contacts.feet[foot];
    const size_t n = std::min(c.contact.size(), track.feet.size());
    std::vector<uint8_t> server(n);
    for (size_t f = 0; f < n; ++f) {
      server[f] = track.feet[f][foot].contact_weight >= 0.5f;
      const bool truth = c.contact[f] != 0;
      tp += truth && server[f];
      fp += !truth && server[f];
      fn += truth && !server[f];
      ++a.foot_frames;
    }
    // Server phases, then the one overlapping each clip phase most.
    std::vector<ContactPhase> phases;
    for (size_t f = 0; f < n; ++f) {
      if (server[f] && (f == 0 || !server[f - 1])) phases.push_back({f, f + 1});
      if (server[f] && !phases.empty()) phases.back().end = f + 1;
    }
    for (const ContactPhase& p : c.phases) {
      if (p.end > n) continue;
      ++a.phases;
      const ContactPhase* best = nullptr;
      size_t best_overlap = 0;
      for (const ContactPhase& q : phases) {
        const size_t lo = std::max(p.begin, q.begin), hi = std::min(p.end, q.end);
        if (hi > lo && hi - lo > best_overlap) {
          best_overlap = hi - lo;
          best = &q;
        }
      }
      if (best == nullptr) continue;
      ++a.phases_matched;
      const float ds = std::abs(static_cast<float>(best->begin) - static_cast<float>(p.begin));
      const float de = std::abs(static_cast<float>(best->end) - static_cast<float>(p.end));
      start_offsets.push_back(ds);
      end_offsets.push_back(de);
      within += ds <= 2.0f && de <= 2.0f;
    }
  }
  a.precision = tp + fp > 0 ? static_cast<float>(tp) / static_cast<float>(tp + fp) : 1.0f;
  a.recall = tp + fn > 0 ? static_cast<float>(tp) / static_cast<float>(tp + fn) : 1.0f;
  a.f1 = a.precision + a.recall > 0.0f ? 2.0f * a.precision * a.recall / (a.precision + a.recall)
                                       : 0.0f;
  a.phases_within_2 =
      a.phases > 0 ? static_cast<float>(within) / static_cast<float>(a.phases) : 1.0f;
  a.start_offset_p95_frames = P95(start_offsets);
  a.end_offset_p95_frames = P95(end_offsets);
  return a;
}

core::StatusOr<SweepResult> RunSweep(
    footfall::Client& client, const level::EmbreeDevice& device, const SweepOptions& options,
    const std::function<void(const ScenarioResult&, const FootClip&, const ClipContacts&)>&
        on_worst) {
  const auto started = Clock::now();
  const auto say = [&](const std::string& line) {
    if (options.replay.progress) options.replay.progress(line);
  };
  const bool short_sweep = options.replay.only.size() == 1;
  SweepResult result;
  std::vector<LoadedClip> clips;
  for (const SweepClip& spec : options.clips) {
    if (!options.only_clip.empty() && spec.name != options.only_clip) continue;
    auto clip = LoadClip(spec);
    if (!clip.ok()) {
      result.skipped.push_back(spec.name + ": " + clip.status().message());
      continue;
    }
    say(fmt::format("clip {}: {} frames at {:.0f} Hz, leg {:.2f} m{}", spec.name,
                    clip->clip.frames.size(), 1.0 / clip->clip.frame_time_s,
                    clip->clip.leg_length_m[kLeft],
                    clip->has_inserted_pose ? ", inserted pose at frame 0" : ""));
    clips.push_back(std::move(*clip));
  }
  // The worst run is replayed once more at the end for its pictures (runs keep no tracks).
  float worst_score = -1.0f;
  ScenarioResult worst_scenario;
  const LoadedClip* worst_clip = nullptr;
  bool worst_from_0 = false;
  size_t level_number = 0;
  for (const SweepLevel& lv : options.levels) {
    ++level_number;
    if (!options.only_level.empty() && lv.name != options.only_level) continue;
    auto level = LoadReplayLevel(device, lv.path, lv.layer_rules);
    if (!level.ok()) {
      result.skipped.push_back(lv.name + ": " + level.status().message());
      continue;
    }
    const std::string level_id = "sweep-level";
    const core::Status up = UploadReplayLevel(client, *level, level_id);
    if (!up.ok()) return up;
    say(fmt::format("== level {}/{}: {} ({} triangles)", level_number, options.levels.size(),
                    lv.name, level->mesh.triangle_count()));
    const level::LevelInfo& info = level->level->info();
    PathSearch search;
    search.bounds_min_m = info.bounds_min;
    search.bounds_max_m = info.bounds_max;
    search.margin_m = lv.margin_m;
    search.probe_from_y_m = lv.probe_from_y_m;
    search.ik_layer_mask = lv.ik_layer_mask;
    search.body_layer_mask = lv.body_layer_mask;
    for (const LoadedClip& clip : clips) {
      const std::vector<PathCandidate> paths =
          FindRandomPaths(*level->level, clip.clip, search, options.paths,
                          NameSeed(clip.name, lv.name, options.seed));
      if (paths.empty()) {
        result.skipped.push_back(
            fmt::format("{} on {}: no walkable straight path found", clip.name, lv.name));
        continue;
      }
      struct Job {
        size_t path;
        std::string variant;
      };
      std::vector<Job> jobs;
      for (size_t k = 0; k < paths.size(); ++k) jobs.push_back({k, "base"});
      if (options.variants && clip.has_inserted_pose) jobs.push_back({0, "from_frame_0"});
      if (options.variants && paths.size() >= 2) jobs.push_back({0, "teleport"});
      for (const Job& job : jobs) {
        if (options.only_path >= 0 && job.path != static_cast<size_t>(options.only_path)) continue;
        if (!options.only_variant.empty() && job.variant != options.only_variant) continue;
        const bool from_0 = job.variant == "from_frame_0";
        const FootClip& c = from_0 ? clip.clip_from_0 : clip.clip;
        const ClipContacts& contacts = from_0 ? clip.contacts_from_0 : clip.contacts;
        ScenarioSpec spec;
        spec.name = fmt::format("{}-{}-{}-{}", clip.name, lv.name, job.path, job.variant);
        spec.ik_layer_mask = lv.ik_layer_mask;
        spec.body_layer_mask = lv.body_layer_mask;
        PlacementOptions walker;
        walker.start_m = paths[job.path].start_m;
        walker.heading_deg = paths[job.path].heading_deg;
        spec.walkers = {walker};
        if (job.variant == "teleport") {
          spec.teleport_frame = c.frames.size() / 2;
          spec.teleport_to.start_m = paths[1].start_m;
          spec.teleport_to.heading_deg = paths[1].heading_deg;
        }
        ReplayOptions replay = options.replay;
        replay.progress = nullptr;
        auto scenario = RunScenarioOn(client, *level, level_id, c, contacts, spec, replay);
        if (!scenario.ok()) return scenario.status();
        SweepRunResult run;
        run.clip = clip.name;
        run.level = lv.name;
        run.variant = job.variant;
        run.path_index = job.path;
        run.path = paths[job.path];
        run.seconds = scenario->seconds;
        const ClipContacts used =
            spec.teleport_frame > 0 ? CutContacts(contacts, spec.teleport_frame) : contacts;
        run.excluded = ExclusionReason(*scenario, used);
        for (const ConfigurationResult& cr : scenario->configurations) {
          ConfigurationResult slim;
          slim.name = cr.name;
          slim.source = cr.source;
          slim.metrics = cr.metrics;
          slim.round_trip_ms_p50 = cr.round_trip_ms_p50;
          slim.round_trip_ms_p99 = cr.round_trip_ms_p99;
          if (cr.name == kFull && cr.source == ContactSource::kDerived && !cr.tracks.empty()) {
            run.agreement = MeasureContactAgreement(used, cr.tracks[0]);
          }
          run.configurations.push_back(std::move(slim));
        }
        run.command = Command(options, run, short_sweep);
        const float score = MissScore(run);
        std::string line;
        for (const ConfigurationResult& cr : run.configurations) {
          if (cr.name != kFull) continue;
          line += fmt::format(
              " | {} pen {:.1f}% float {:.1f}% slide {:.1f} jit {:.1f} cm over {:.1f}%",
              ContactSourceName(cr.source), 100.0f * cr.metrics.penetration_frames_ratio,
              100.0f * cr.metrics.float_frames_ratio, 100.0f * cr.metrics.sliding_m_p95,
              100.0f * cr.metrics.jitter_m_p99, 100.0f * cr.metrics.overreach_frames_ratio);
        }
        say(fmt::format("[{}] {} F1 {:.2f}{}{}", result.runs.size() + 1, spec.name,
                        run.agreement.f1, line, run.excluded.empty() ? "" : " (excluded)"));
        if (run.excluded.empty() && score > worst_score) {
          worst_score = score;
          worst_scenario = std::move(*scenario);
          worst_clip = &clip;
          worst_from_0 = from_0;
          result.worst_run = result.runs.size();
        }
        result.runs.push_back(std::move(run));
      }
    }
    client.UnloadLevel(level_id);
    if (worst_clip != nullptr && worst_scenario.level == level->level && on_worst) {
      // Pictures need the level the worst run was on: draw them now, while it is at hand.
      on_worst(worst_scenario, worst_from_0 ? worst_clip->clip_from_0 : worst_clip->clip,
               worst_from_0 ? worst_clip->contacts_from_0 : worst_clip->contacts);
    }
  }
  result.seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return result;
}

namespace {

struct MetricColumn {
  const char* key;
  const char* label;
  float target;
  bool percent;
  bool higher_is_better;
};

constexpr MetricColumn kColumns[] = {
    {"penetration_frames_ratio", "penetration > 1 cm", kSweepPenetration, true, false},
    {"float_frames_ratio", "float > 2 cm", kSweepFloat, true, false},
    {"sliding_m_p95", "sliding p95", kSweepSliding_m, false, false},
    {"jitter_m_p99", "jitter p99", kSweepJitter_m, false, false},
    {"overreach_frames_ratio", "overreach", kSweepOverreach, true, false},
};

float MetricValue(const Metrics& m, std::string_view key) {
  if (key == "penetration_frames_ratio") return m.penetration_frames_ratio;
  if (key == "float_frames_ratio") return m.float_frames_ratio;
  if (key == "sliding_m_p95") return m.sliding_m_p95;
  if (key == "jitter_m_p99") return m.jitter_m_p99;
  return m.overreach_frames_ratio;
}

const Metrics* Find(const SweepRunResult& run, std::string_view configuration,
                    ContactSource source) {
  for (const ConfigurationResult& c : run.configurations) {
    if (c.name == configuration && (c.name == "none" || c.source == source)) return &c.metrics;
  }
  return nullptr;
}

std::string Format(float v, bool percent) {
  return percent ? fmt::format("{:.2f}%", 100.0f * v) : fmt::format("{:.2f} cm", 100.0f * v);
}

// Per metric over the counted runs: median, worst and the worst run's index.
struct Summary {
  float median = 0.0f, worst = 0.0f;
  size_t worst_run = 0;
  size_t runs = 0;
};

// The median and the worst of `value` over the counted runs that have one (`worse(a, b)`: a is
// worse than b).
template <typename Value, typename Worse>
Summary SummarizeRuns(const SweepResult& r, Value value, Worse worse) {
  Summary s;
  std::vector<float> values;
  for (size_t i = 0; i < r.runs.size(); ++i) {
    if (!r.runs[i].excluded.empty()) continue;
    const std::optional<float> v = value(r.runs[i]);
    if (!v.has_value()) continue;
    if (values.empty() || worse(*v, s.worst)) {
      s.worst = *v;
      s.worst_run = i;
    }
    values.push_back(*v);
  }
  s.runs = values.size();
  s.median = Median(values);
  return s;
}

Summary Summarize(const SweepResult& r, std::string_view configuration, ContactSource source,
                  std::string_view key) {
  return SummarizeRuns(
      r,
      [&](const SweepRunResult& run) -> std::optional<float> {
        const Metrics* m = Find(run, configuration, source);
        if (m == nullptr) return std::nullopt;
        return MetricValue(*m, key);
      },
      std::greater<float>());
}

Summary SummarizeF1(const SweepResult& r) {
  return SummarizeRuns(
      r,
      [](const SweepRunResult& run) -> std::optional<float> {
        if (run.agreement.foot_frames == 0) return std::nullopt;
        return run.agreement.f1;
      },
      std::less<float>());
}

// Runs where a configuration without the pelvis does worse than `none` (penetration + float),
// and where lock slides more than the same configuration without it (by more than 1 mm).
struct ConsistencyCheck {
  std::vector<std::string> worse_than_none, lock_slides_more;
};

ConsistencyCheck CheckConsistency(const SweepResult& r) {
  ConsistencyCheck out;
  for (const SweepRunResult& run : r.runs) {
    if (!run.excluded.empty()) continue;
    for (ContactSource source : {ContactSource::kDerived, ContactSource::kCurve}) {
      const Metrics* none = Find(run, "none", source);
      if (none == nullptr) continue;
      const float none_bad = none->penetration_frames_ratio + none->float_frames_ratio;
      for (const char* name : {"ankle", "toes", "toes+probes", "toes+probes+lock"}) {
        const Metrics* m = Find(run, name, source);
        if (m == nullptr) continue;
        if (m->penetration_frames_ratio + m->float_frames_ratio > none_bad + 1e-6f) {
          out.worse_than_none.push_back(fmt::format(
              "{} {} ({}): {:.1f}% vs none {:.1f}%", run.command, name, ContactSourceName(source),
              100.0f * (m->penetration_frames_ratio + m->float_frames_ratio), 100.0f * none_bad));
        }
      }
      const Metrics* lock = Find(run, "toes+probes+lock", source);
      const Metrics* free = Find(run, "toes+probes", source);
      if (lock != nullptr && free != nullptr &&
          lock->sliding_m_p95 > free->sliding_m_p95 + 0.001f) {
        out.lock_slides_more.push_back(
            fmt::format("{} ({}): {:.2f} cm vs {:.2f} cm", run.command, ContactSourceName(source),
                        100.0f * lock->sliding_m_p95, 100.0f * free->sliding_m_p95));
      }
    }
  }
  return out;
}

}  // namespace

bool SweepMeetsTargets(const SweepResult& result, std::vector<std::string>* misses) {
  for (ContactSource source : {ContactSource::kDerived, ContactSource::kCurve}) {
    for (const MetricColumn& col : kColumns) {
      const Summary s = Summarize(result, kFull, source, col.key);
      if (s.runs == 0) continue;
      const bool worst_met = col.target == 0.0f ? s.worst <= 0.0f : s.worst < col.target;
      if (!worst_met) {
        misses->push_back(fmt::format(
            "{} ({}): worst {} (target {}{}) at {}", col.label, ContactSourceName(source),
            Format(s.worst, col.percent), col.target == 0.0f ? "" : "< ",
            Format(col.target, col.percent), result.runs[s.worst_run].command));
      }
    }
  }
  const Summary f1 = SummarizeF1(result);
  if (f1.runs > 0 && f1.worst < kSweepF1) {
    misses->push_back(fmt::format("derived-contact F1: worst {:.3f} (target >= {:.2f}) at {}",
                                  f1.worst, kSweepF1, result.runs[f1.worst_run].command));
  }
  return misses->empty();
}

nlohmann::json SweepJson(const SweepResult& result) {
  nlohmann::json j;
  j["seconds"] = result.seconds;
  j["skipped"] = result.skipped;
  j["worst_run"] = result.worst_run;
  j["exclusion_rule"] = fmt::format(
      "excluded when in more than {:.0f}% of the planted foot-frames of `none` the ground under "
      "the foot lies more than {:.2f} m below or {:.2f} m above the root's ground",
      100.0f * kExcludeFarFraction, kPelvisReach_m, kMaxRiseAboveFloor_m);
  nlohmann::json summary = nlohmann::json::object();
  for (ContactSource source : {ContactSource::kDerived, ContactSource::kCurve}) {
    for (const MetricColumn& col : kColumns) {
      const Summary s = Summarize(result, kFull, source, col.key);
      summary[ContactSourceName(source)][col.key] = {
          {"median", s.median},
          {"worst", s.worst},
          {"target", col.target},
          {"runs", s.runs},
          {"worst_command", s.runs > 0 ? result.runs[s.worst_run].command : ""}};
    }
  }
  const Summary f1 = SummarizeF1(result);
  summary["derived"]["contact_f1"] = {
      {"median", f1.median},
      {"worst", f1.worst},
      {"target", kSweepF1},
      {"runs", f1.runs},
      {"worst_command", f1.runs > 0 ? result.runs[f1.worst_run].command : ""}};
  j["summary"] = summary;
  std::vector<std::string> misses;
  j["targets_met"] = SweepMeetsTargets(result, &misses);
  j["misses"] = misses;
  const ConsistencyCheck consistency = CheckConsistency(result);
  j["worse_than_none"] = consistency.worse_than_none;
  j["lock_slides_more"] = consistency.lock_slides_more;
  nlohmann::json runs = nlohmann::json::array();
  for (const SweepRunResult& run : result.runs) {
    nlohmann::json r = {{"clip", run.clip},
                        {"level", run.level},
                        {"variant", run.variant},
                        {"path", run.path_index},
                        {"start_m", {run.path.start_m.x, run.path.start_m.y, run.path.start_m.z}},
                        {"heading_deg", run.path.heading_deg},
                        {"excluded", run.excluded},
                        {"command", run.command},
                        {"seconds", run.seconds}};
    const ContactAgreement& a = run.agreement;
    r["contact_agreement"] = {{"foot_frames", a.foot_frames},
                              {"precision", a.precision},
                              {"recall", a.recall},
                              {"f1", a.f1},
                              {"phases", a.phases},
                              {"phases_matched", a.phases_matched},
                              {"phases_within_2_frames", a.phases_within_2},
                              {"start_offset_p95_frames", a.start_offset_p95_frames},
                              {"end_offset_p95_frames", a.end_offset_p95_frames}};
    for (const ConfigurationResult& c : run.configurations) {
      nlohmann::json keys = IssueKeys(c.name, c.metrics);
      keys["source"] = ContactSourceName(c.source);
      keys["root_jitter_d3_m_p99"] = c.metrics.root_jitter_d3_m_p99;
      r["configurations"].push_back(std::move(keys));
    }
    runs.push_back(std::move(r));
  }
  j["runs"] = std::move(runs);
  return j;
}

std::string SweepMarkdown(const SweepResult& result) {
  std::string md = "# footfall-replay --sweep\n\n";
  size_t counted = 0;
  std::map<std::string, int> clips, levels;
  for (const SweepRunResult& r : result.runs) {
    counted += r.excluded.empty();
    clips[r.clip]++;
    levels[r.level]++;
  }
  md += fmt::format(
      "{} runs ({} counted, {} excluded) of {} clips on {} levels, {:.0f} s. Configuration "
      "`{}`; the median and the worst over the counted runs.\n\n",
      result.runs.size(), counted, result.runs.size() - counted, clips.size(), levels.size(),
      result.seconds, kFull);
  md +=
      "| metric | source | median | worst | target | met | worst run "
      "|\n|---|---|---|---|---|---|---|\n";
  for (ContactSource source : {ContactSource::kDerived, ContactSource::kCurve}) {
    for (const MetricColumn& col : kColumns) {
      const Summary s = Summarize(result, kFull, source, col.key);
      if (s.runs == 0) continue;
      const bool met = col.target == 0.0f ? s.worst <= 0.0f : s.worst < col.target;
      md += fmt::format("| {} | {} | {} | {} | {}{} | {} | `{}` |\n", col.label,
                        ContactSourceName(source), Format(s.median, col.percent),
                        Format(s.worst, col.percent), col.target == 0.0f ? "" : "< ",
                        Format(col.target, col.percent), met ? "yes" : "**no**",
                        result.runs[s.worst_run].command);
    }
  }
  const Summary f1 = SummarizeF1(result);
  if (f1.runs > 0) {
    md += fmt::format("| contact F1 | derived | {:.3f} | {:.3f} | >= {:.2f} | {} | `{}` |\n",
                      f1.median, f1.worst, kSweepF1, f1.worst >= kSweepF1 ? "yes" : "**no**",
                      result.runs[f1.worst_run].command);
  }
  std::vector<float> within;
  for (const SweepRunResult& r : result.runs) {
    if (r.excluded.empty() && r.agreement.phases > 0) within.push_back(r.agreement.phases_within_2);
  }
  if (!within.empty()) {
    md += fmt::format(
        "\nDerived contact phases whose start and end are both within 2 frames of the clip's: "
        "median {:.0f}%, worst {:.0f}% of a run's phases.\n",
        100.0f * Median(within), 100.0f * *std::min_element(within.begin(), within.end()));
  }
  md += fmt::format(
      "\n**Exclusion rule**: a run is excluded when in more than {:.0f}% of the planted "
      "foot-frames of `none` the ground under the foot lies more than {:.2f} m below (the "
      "pelvis's reach) or {:.2f} m above the root's ground: terrain the leg cannot take.\n",
      100.0f * kExcludeFarFraction, kPelvisReach_m, kMaxRiseAboveFloor_m);
  const ConsistencyCheck consistency = CheckConsistency(result);
  md += fmt::format(
      "\nWithout the pelvis: {} run-configurations do worse than `none` (penetration + float); "
      "{} runs where `toes+probes+lock` slides more than `toes+probes`.\n",
      consistency.worse_than_none.size(), consistency.lock_slides_more.size());
  for (const std::string& s : consistency.worse_than_none) md += "- worse than none: " + s + "\n";
  for (const std::string& s : consistency.lock_slides_more) md += "- lock slides more: " + s + "\n";
  md += std::string("\n") + kAttribution + "\n";
  if (!result.skipped.empty()) {
    md += "\nSkipped:\n";
    for (const std::string& s : result.skipped) md += "- " + s + "\n";
  }
  md += "\n## Every run (`" + std::string(kFull) +
        "`)\n\n| clip | level | variant | path | source | pen | float | slide p95 | jitter p99 | "
        "overreach | F1 | excluded |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const SweepRunResult& r : result.runs) {
    for (const ConfigurationResult& c : r.configurations) {
      if (c.name != kFull) continue;
      const Metrics& m = c.metrics;
      md += fmt::format(
          "| {} | {} | {} | {} | {} | {:.2f}% | {:.2f}% | {:.2f} cm | {:.2f} cm | "
          "{:.2f}% | {} | {} |\n",
          r.clip, r.level, r.variant, r.path_index, ContactSourceName(c.source),
          100.0f * m.penetration_frames_ratio, 100.0f * m.float_frames_ratio,
          100.0f * m.sliding_m_p95, 100.0f * m.jitter_m_p99, 100.0f * m.overreach_frames_ratio,
          c.source == ContactSource::kDerived ? fmt::format("{:.3f}", r.agreement.f1) : "",
          r.excluded);
    }
  }
  return md;
}

}  // namespace footfall::replay
