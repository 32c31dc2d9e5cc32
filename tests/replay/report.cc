#include "tests/replay/report.h"

#include <fmt/format.h>

#include <fstream>

namespace footfall::replay {

const char* const kAttribution =
    "Data: CMU Graphics Lab Motion Capture Database (mocap.cs.cmu.edu; free for research and "
    "commercial use): subject 131 trial 01 (meter-scaled copy from yuki-koyama/bvh11, MIT) and "
    "trials 02_01, 02_03, 16_30, 83_09 (Bruce Hahne's 'cgspeed' BVH conversion); the database was "
    "created with funding from NSF EIA-0196217. nav_test.obj from "
    "recastnavigation (zlib, (c) 2009 Mikko Mononen); \"Low Poly Environment Jungle Scene\" by "
    "Lowpolyprincipal (CC-BY-4.0). See docs/EVALUATION.md.";

nlohmann::json IssueKeys(const std::string& name, const Metrics& m) {
  return {{"name", name},
          {"contact_frames", m.contact_frames},
          {"penetration_frames_ratio", m.penetration_frames_ratio},
          {"max_penetration_m", m.max_penetration_m},
          {"float_frames_ratio", m.float_frames_ratio},
          {"sliding_m_p95", m.sliding_m_p95},
          {"jitter_m_p99", m.jitter_m_p99},
          {"skating_ratio", m.skating_ratio},
          {"overreach_frames_ratio", m.overreach_frames_ratio}};
}

namespace {

nlohmann::json LocationJson(const Location& l, double frame_time_s) {
  return {{"metric", l.metric},
          {"walker", l.walker},
          {"frame", l.frame},
          {"time_s", frame_time_s * static_cast<double>(l.frame)},
          {"foot", l.foot == kLeft ? "left" : "right"},
          {"value_m", l.value_m},
          {"where_m", {l.where_m.x, l.where_m.y, l.where_m.z}}};
}

nlohmann::json Details(const ConfigurationResult& c, double frame_time_s) {
  const Metrics& m = c.metrics;
  nlohmann::json worst = nlohmann::json::array();
  for (const Location& l : m.worst) worst.push_back(LocationJson(l, frame_time_s));
  return {{"contact_source", ContactSourceName(c.source)},
          {"frames", m.frames},
          {"sliding_m_max", m.sliding_m_max},
          {"jitter_m_max", m.jitter_m_max},
          {"jitter_d3_m_p99", m.jitter_d3_m_p99},
          {"root_jitter_d3_m_p99", m.root_jitter_d3_m_p99},
          {"root_jump_m_max", m.root_jump_m_max},
          {"swing_penetration_frames_ratio", m.swing_penetration_frames_ratio},
          {"mean_abs_contact_gap_m", m.mean_abs_contact_gap_m},
          {"locked_contact_ratio", m.locked_contact_ratio},
          {"weighted_contact_ratio", m.weighted_contact_ratio},
          {"round_trip_ms_p50", c.round_trip_ms_p50},
          {"round_trip_ms_p99", c.round_trip_ms_p99},
          {"worst", worst}};
}

const ConfigurationResult* Find(const ScenarioResult& r, const std::string& name,
                                ContactSource source) {
  for (const ConfigurationResult& c : r.configurations) {
    if (c.name == name && c.source == source) return &c;
  }
  return nullptr;
}

std::string Pct(float ratio) { return fmt::format("{:.1f}%", 100.0f * ratio); }
std::string Cm(float m) { return fmt::format("{:.2f}", 100.0f * m); }

std::string Table(const ScenarioResult& r, ContactSource source) {
  std::string md =
      "| configuration | contact frames | penetrating > 1 cm | max penetration cm | floating > 2 "
      "cm "
      "| sliding p95 cm | jitter p99 cm | jitter d3 p99 cm | skating (GMD) | overreach | root "
      "jitter d3 p99 mm |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const ConfigurationResult& c : r.configurations) {
    const bool include =
        c.source == source || (c.name == "none" && c.source == ContactSource::kDerived);
    if (!include) continue;
    const Metrics& m = c.metrics;
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2f} |\n", c.name,
                      m.contact_frames, Pct(m.penetration_frames_ratio), Cm(m.max_penetration_m),
                      Pct(m.float_frames_ratio), Cm(m.sliding_m_p95), Cm(m.jitter_m_p99),
                      Cm(m.jitter_d3_m_p99), Pct(m.skating_ratio), Pct(m.overreach_frames_ratio),
                      1000.0f * m.root_jitter_d3_m_p99);
  }
  return md;
}

std::string WorstList(const Metrics& m, double frame_time_s) {
  std::string md;
  for (const Location& l : m.worst) {
    md += fmt::format(
        "- {} {:.2f} cm: walker {}, frame {} (t = {:.2f} s), {} foot, at ({:.2f}, {:.2f}, "
        "{:.2f})\n",
        l.metric, 100.0f * l.value_m, l.walker, l.frame,
        frame_time_s * static_cast<double>(l.frame), l.foot == kLeft ? "left" : "right",
        l.where_m.x, l.where_m.y, l.where_m.z);
  }
  return md;
}

}  // namespace

TargetCheck CheckTargets(const Metrics& m) {
  TargetCheck t;
  const auto miss = [&](std::string text) {
    t.met = false;
    t.misses.push_back(std::move(text));
  };
  if (m.penetration_frames_ratio > 0.0f) {
    miss(fmt::format("penetration {} of contact frames > 1 cm (target 0%), max {} cm",
                     Pct(m.penetration_frames_ratio), Cm(m.max_penetration_m)));
  }
  if (m.float_frames_ratio >= kTargetFloatRatio) {
    miss(fmt::format("float {} > 2 cm (target < 1%)", Pct(m.float_frames_ratio)));
  }
  if (m.sliding_m_p95 >= kTargetSliding_m) {
    miss(fmt::format("sliding p95 {} cm (target < 1 cm)", Cm(m.sliding_m_p95)));
  }
  if (m.jitter_m_p99 >= kTargetJitter_m) {
    miss(fmt::format("jitter p99 {} cm (target < 1 cm)", Cm(m.jitter_m_p99)));
  }
  if (m.overreach_frames_ratio > 0.0f) {
    miss(fmt::format("overreach {} (target 0%)", Pct(m.overreach_frames_ratio)));
  }
  return t;
}

nlohmann::json ScenarioJson(const ScenarioResult& r, const FootClip& clip) {
  nlohmann::json walkers = nlohmann::json::array();
  for (size_t w = 0; w < r.walks.size(); ++w) {
    const PlacementOptions& p = r.spec.walkers[w];
    const PlacedWalk& walk = r.walks[w];
    walkers.push_back(
        {{"start_m", {p.start_m.x, walk.frames.front().root_m.y, p.start_m.z}},
         {"heading_deg", p.heading_deg},
         {"controller", p.controller == Controller::kStepRule ? "step_rule" : "capsule"},
         {"length_m", walk.length_m},
         {"blocked_frames", walk.blocked_frames},
         {"airborne_frames", walk.airborne_frames},
         {"ungrounded_frames", walk.ungrounded_frames}});
  }
  nlohmann::json derived = nlohmann::json::array();
  nlohmann::json curve = nlohmann::json::array();
  nlohmann::json details = nlohmann::json::object();
  for (const ConfigurationResult& c : r.configurations) {
    (c.source == ContactSource::kCurve ? curve : derived).push_back(IssueKeys(c.name, c.metrics));
    details[c.source == ContactSource::kCurve ? c.name + " (curve)" : c.name] =
        Details(c, clip.frame_time_s);
  }
  nlohmann::json targets = {{"configuration", kTargetConfiguration}, {"contact_source", "derived"}};
  if (const ConfigurationResult* c = Find(r, kTargetConfiguration, ContactSource::kDerived)) {
    const TargetCheck check = CheckTargets(c->metrics);
    targets["met"] = check.met;
    targets["misses"] = check.misses;
  }
  if (const ConfigurationResult* c = Find(r, kTargetConfiguration, ContactSource::kCurve)) {
    const TargetCheck check = CheckTargets(c->metrics);
    targets["curve_met"] = check.met;
    targets["curve_misses"] = check.misses;
  }
  return {{"scenario", r.spec.name},
          {"title", r.spec.title},
          {"level", r.spec.level_path.empty() ? "demo" : r.spec.level_path.filename().string()},
          {"ik_layer_mask", r.spec.ik_layer_mask},
          {"body_layer_mask", r.spec.body_layer_mask},
          {"clip",
           {{"name", clip.name},
            {"frames", clip.frames.size()},
            {"frame_time_s", clip.frame_time_s},
            {"floor_y_m", clip.floor_y_m},
            {"foot_height_m", clip.foot_height_m},
            {"toe_height_m", clip.toe_height_m},
            {"leg_length_m", {clip.leg_length_m[kLeft], clip.leg_length_m[kRight]}}}},
          {"walkers", walkers},
          {"configurations", derived},
          {"configurations_curve", curve},
          {"details", details},
          {"targets", targets},
          {"seconds", r.seconds}};
}

std::string ScenarioMarkdown(const ScenarioResult& r, const FootClip& clip,
                             const std::string& plot_prefix) {
  std::string md = fmt::format("## {}\n\n{}\n\n", r.spec.name, r.spec.title);
  if (!r.spec.notes.empty()) md += r.spec.notes + "\n\n";
  md += fmt::format("Level `{}`; {} walker(s):",
                    r.spec.level_path.empty() ? "demo" : r.spec.level_path.filename().string(),
                    r.walks.size());
  for (size_t w = 0; w < r.walks.size(); ++w) {
    const PlacementOptions& p = r.spec.walkers[w];
    md += fmt::format(" {}({:.2f}, {:.2f}, {:.2f}) heading {:.0f}°", w == 0 ? "" : "· ",
                      p.start_m.x, r.walks[w].frames.front().root_m.y, p.start_m.z, p.heading_deg);
    if (r.walks[w].blocked_frames + r.walks[w].airborne_frames > 0) {
      md += fmt::format(" [{} blocked, {} airborne frames]", r.walks[w].blocked_frames,
                        r.walks[w].airborne_frames);
    }
  }
  md +=
      fmt::format("; controller {}.\n\n", r.spec.walkers.front().controller == Controller::kStepRule
                                              ? "step rule (seed II-C)"
                                              : "capsule");
  md += "Contact weights derived by the server (no curve sent):\n\n" +
        Table(r, ContactSource::kDerived);
  bool has_curve = false;
  for (const ConfigurationResult& c : r.configurations)
    has_curve |= c.source == ContactSource::kCurve;
  if (has_curve) {
    md += "\nWith the clip's own contact curve sent:\n\n" + Table(r, ContactSource::kCurve);
  }
  for (ContactSource source : {ContactSource::kDerived, ContactSource::kCurve}) {
    const ConfigurationResult* c = Find(r, kTargetConfiguration, source);
    if (c == nullptr) continue;
    const TargetCheck check = CheckTargets(c->metrics);
    md += fmt::format("\nTargets, `{}` ({} contact): **{}**", kTargetConfiguration,
                      ContactSourceName(source), check.met ? "met" : "missed");
    for (const std::string& miss : check.misses) md += "\n- " + miss;
    md += "\n";
    if (!c->metrics.worst.empty()) {
      md += "\nWorst frames:\n\n" + WorstList(c->metrics, clip.frame_time_s);
    }
  }
  md += fmt::format(
      "\n![profile]({0}profile.png) ![footprints]({0}footprints.png)\n\n"
      "Plots: [profile.svg]({0}profile.svg), [footprints.svg]({0}footprints.svg)",
      plot_prefix);
  if (has_curve) {
    md += fmt::format(
        ", [profile_curve.svg]({0}profile_curve.svg), "
        "[footprints_curve.svg]({0}footprints_curve.svg)",
        plot_prefix);
  }
  md += fmt::format(". Wall time {:.1f} s.\n\n", r.seconds);
  if (plot_prefix.empty()) md += std::string(kAttribution) + "\n";
  return md;
}

std::string SummaryMarkdown(const std::vector<ScenarioResult>& results, const FootClip& clip) {
  std::string md = fmt::format(
      "# footfall-replay report\n\nClip `{}`: {} frames at {:.0f} Hz; floor {:.3f} m, foot height "
      "{:.3f} m, toe height {:.3f} m, legs {:.3f} / {:.3f} m (clip.h).\n\n",
      clip.name, clip.frames.size(), 1.0 / clip.frame_time_s, clip.floor_y_m, clip.foot_height_m,
      clip.toe_height_m, clip.leg_length_m[kLeft], clip.leg_length_m[kRight]);
  md +=
      "| scenario | none: pen / float / slide p95 cm | toes+probes+lock: pen / float / slide "
      "p95 cm / jitter p99 cm / overreach | targets |\n|---|---|---|---|\n";
  for (const ScenarioResult& r : results) {
    const ConfigurationResult* none = Find(r, "none", ContactSource::kDerived);
    const ConfigurationResult* lock = Find(r, kTargetConfiguration, ContactSource::kDerived);
    if (none == nullptr || lock == nullptr) continue;
    const Metrics& a = none->metrics;
    const Metrics& b = lock->metrics;
    const TargetCheck check = CheckTargets(b);
    md += fmt::format("| {} | {} / {} / {} | {} / {} / {} / {} / {} | {} |\n", r.spec.name,
                      Pct(a.penetration_frames_ratio), Pct(a.float_frames_ratio),
                      Cm(a.sliding_m_p95), Pct(b.penetration_frames_ratio),
                      Pct(b.float_frames_ratio), Cm(b.sliding_m_p95), Cm(b.jitter_m_p99),
                      Pct(b.overreach_frames_ratio), check.met ? "met" : "missed");
  }
  md += "\n" + std::string(kAttribution) + "\n\n";
  for (const ScenarioResult& r : results) md += ScenarioMarkdown(r, clip, r.spec.name + "/");
  return md;
}

bool WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  return static_cast<bool>(out);
}

}  // namespace footfall::replay
