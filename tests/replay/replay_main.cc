// footfall-replay: walks a captured animation (BVH) over a level through a real footfall server
// and measures how well the feet touch the ground, for every algorithm and option, with
// pictures (issue 6). See docs/EVALUATION.md.
//
//   footfall-replay --all-scenarios --out replay-out       every built-in scenario
//   footfall-replay --scenario slope25 --out out           one of them
//   footfall-replay --level my.glb --start 3,0,-2 --heading-deg 90 --out out
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "footfall/client.h"
#include "server/level/demo_level.h"
#include "server/level/embree_device.h"
#include "tests/replay/bvh.h"
#include "tests/replay/clip.h"
#include "tests/replay/clip_contact.h"
#include "tests/replay/path_probe.h"
#include "tests/replay/plots.h"
#include "tests/replay/replay.h"
#include "tests/replay/report.h"
#include "tests/replay/scenarios.h"
#include "tests/replay/server_process.h"
#include "tests/replay/sweep.h"

namespace footfall::replay {
namespace {

namespace fs = std::filesystem;

bool ParseVec3(const std::string& text, glm::vec3* out) {
  std::istringstream in(text);
  char c1 = 0, c2 = 0;
  float x = 0, y = 0, z = 0;
  if (!(in >> x >> c1 >> y >> c2 >> z) || c1 != ',' || c2 != ',') return false;
  *out = {x, y, z};
  return true;
}

std::vector<std::string> Split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, separator)) parts.push_back(part);
  return parts;
}

bool ParseRule(const std::string& text, level::LayerRule* rule) {
  const size_t eq = text.rfind('=');
  if (eq == std::string::npos || eq == 0) return false;
  try {
    const int layer = std::stoi(text.substr(eq + 1));
    if (layer < 0 || layer > 31) return false;
    rule->pattern = text.substr(0, eq);
    rule->layer = static_cast<uint32_t>(layer);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

int Fail(const std::string& message) {
  std::fprintf(stderr, "footfall-replay: %s\n", message.c_str());
  return 1;
}

// frames.csv: every foot of every frame of every configuration (for digging into a miss).
void WriteFramesCsv(const ScenarioResult& r, const ClipContacts& contacts, const fs::path& path) {
  std::string csv =
      "configuration,source,walker,frame,foot,clip_contact,heel_down,ball_down,weight,locked,"
      "grounded,server_contact,ankle_x,ankle_y,ankle_z,heel_y,heel_ground_y,ball_y,ball_ground_y,"
      "tip_y,"
      "tip_ground_y,deepest_m,"
      "lowest_gap_m,sliding_m,pelvis_y,root_y\n";
  for (const ConfigurationResult& c : r.configurations) {
    for (size_t w = 0; w < c.tracks.size(); ++w) {
      const WalkerTrack& t = c.tracks[w];
      const std::vector<FrameValues> values = ComputeFrameValues(contacts, t);
      for (size_t f = 0; f < t.feet.size(); ++f) {
        for (size_t foot = 0; foot < kFeet; ++foot) {
          const FootSample& s = t.feet[f][foot];
          const FootContacts& fc = contacts.feet[foot];
          csv += fmt::format(
              "{},{},{},{},{},{},{},{},{:.3f},{},{},{:.3f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:."
              "4f},"
              "{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}\n",
              c.name, ContactSourceName(c.source), w, f, foot == kLeft ? "L" : "R",
              int(fc.contact[f]), int(fc.heel_down[f]), int(fc.ball_down[f]), s.position_weight,
              int(s.locked), int(s.grounded), s.contact_weight, s.ankle_m.x, s.ankle_m.y,
              s.ankle_m.z, s.sole_m[kHeel].y, s.ground_y_m[kHeel], s.sole_m[kBall].y,
              s.ground_y_m[kBall], s.sole_m[kTip].y, s.ground_y_m[kTip], values[f].deepest_m[foot],
              values[f].lowest_gap_m[foot], values[f].sliding_m[foot], t.pelvis_offset_m[f].y,
              r.walks[w].frames[f].root_m.y);
        }
      }
    }
  }
  WriteText(path, csv);
}

// Writes one scenario's folder: report.json, report.md, plots.
void WriteScenario(const ScenarioResult& r, const FootClip& clip, const ClipContacts& contacts,
                   const fs::path& dir, bool png, bool csv,
                   const std::vector<ContactSource>& sources) {
  fs::create_directories(dir);
  if (csv) WriteFramesCsv(r, contacts, dir / "frames.csv");
  WriteText(dir / "report.json", ScenarioJson(r, clip).dump(2) + "\n");
  WriteText(dir / "report.md",
            "# footfall-replay: " + r.spec.name + "\n\n" + ScenarioMarkdown(r, clip, ""));
  for (ContactSource source : sources) WritePlots(r, clip, contacts, source, dir, png);
}

// --sweep: starts (or connects to) the server, runs the sweep, writes sweep.json, sweep.md and
// the worst run's pictures (worst/). Exit 0 whether or not the targets are met (the quality test
// judges them); 1 when the sweep cannot run.
int RunSweepCommand(const std::string& data_dir, bool short_sweep, const std::string& binary,
                    std::string address, const std::string& out_dir, bool png,
                    const std::function<void(SweepOptions*)>& adjust) {
  SweepOptions options = DefaultSweep(data_dir, short_sweep);
  adjust(&options);
  options.replay.progress = [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
  std::unique_ptr<ServerProcess> server;
  if (address.empty()) {
    auto started = ServerProcess::Start(binary.empty() ? DefaultServerBinary() : fs::path(binary));
    if (!started.ok()) return Fail(started.status().message());
    server = std::move(*started);
    address = server->address();
  }
  auto client = footfall::Client::Connect(address);
  if (!client.ok()) return Fail("connect " + address + ": " + client.status().ToString());
  level::EmbreeDevice device;
  const fs::path out(out_dir);
  fs::create_directories(out);
  std::printf("sweep: %zu clips x %zu levels x %zu paths (+ variants) on %s\n",
              options.clips.size(), options.levels.size(), options.paths, address.c_str());
  auto result = RunSweep(
      **client, device, options,
      [&](const ScenarioResult& worst, const FootClip& clip, const ClipContacts& contacts) {
        fs::remove_all(out / "worst");
        WriteScenario(worst, clip, contacts, out / "worst", png, false, options.replay.sources);
      });
  if (!result.ok()) return Fail(result.status().message());
  WriteText(out / "sweep.json", SweepJson(*result).dump(2) + "\n");
  WriteText(out / "sweep.md", SweepMarkdown(*result));
  std::vector<std::string> misses;
  const bool met = SweepMeetsTargets(*result, &misses);
  std::printf("sweep: %zu runs in %.0f s; targets %s; wrote %s\n", result->runs.size(),
              result->seconds, met ? "met" : "missed", (out / "sweep.md").c_str());
  for (const std::string& m : misses) std::printf("  missed: %s\n", m.c_str());
  return 0;
}

int Main(int argc, char** argv) {
  CLI::App app{
      "footfall-replay: replay a motion-capture clip over a level through a real footfall server "
      "and measure foot contact (penetration, float, sliding, jitter, overreach, skating) for "
      "every solver configuration, with plots"};
  std::string level_path;
  std::string bvh_path = fs::path(FOOTFALL_DATA_DIR) / "mocap" / "cmu_131_01_walk.bvh";
  std::string joints = "auto";
  float unit_scale = 0.0f;
  bool keep_inserted_pose = false;
  bool sweep = false, sweep_short = false, sweep_no_variants = false;
  std::string sweep_clip, sweep_level, sweep_variant;
  int sweep_path = -1;
  size_t sweep_paths = 3;
  uint32_t sweep_seed = 1;
  float toe_height_m = 0.03f;
  std::string start_text = "1,0,0";
  float heading_deg = 0.0f;
  std::string server_address;
  std::string serve_address;
  std::string server_binary;
  std::string out_dir = "replay-out";
  std::string scenario_name;
  bool all_scenarios = false;
  bool list_scenarios = false;
  bool synthetic = false;
  bool no_png = false;
  bool probe_paths = false;
  bool csv = false;
  float probe_from_y = std::numeric_limits<float>::quiet_NaN();
  std::string contact = "both";
  std::string controller = "capsule";
  std::string frames_text;
  std::vector<std::string> rule_texts;
  int64_t ik_mask = -1, body_mask = -1;
  std::string data_dir = FOOTFALL_DATA_DIR;

  app.add_option("--level", level_path, "level file (.obj, .gltf, .glb); default: the demo level");
  app.add_option("--bvh", bvh_path, "BVH clip")->capture_default_str();
  app.add_option("--joints", joints,
                 "HIPS,LEFT_ANKLE,LEFT_TOE,RIGHT_ANKLE,RIGHT_TOE joint names, or auto (detected "
                 "from common names: LeftFoot, LeftAnkle, LeftToeBase, mixamorig:LeftFoot, ...)")
      ->capture_default_str();
  app.add_option("--unit-scale", unit_scale,
                 "meters per clip unit; 0: detected from the leg length (meters, cm, inches, mm, "
                 "the cgspeed CMU files' 0.056444)")
      ->capture_default_str();
  app.add_flag("--keep-inserted-pose", keep_inserted_pose,
               "replay an inserted T-pose first frame too (by default it is skipped)");
  app.add_flag("--sweep", sweep,
               "every clip of DATA/mocap x every level (real and generated) x random paths, "
               "both contact sources: sweep.json, sweep.md and the worst run's pictures");
  app.add_flag("--sweep-short", sweep_short,
               "the short sweep of the quality test (2 clips, 4 terrains, 2 paths)");
  app.add_option("--sweep-clip", sweep_clip, "only this clip (file stem)");
  app.add_option("--sweep-level", sweep_level, "only this level (name in sweep.md)");
  app.add_option("--sweep-path", sweep_path, "only this path index");
  app.add_option("--sweep-variant", sweep_variant,
                 "only this variant: base, from_frame_0, teleport");
  app.add_option("--sweep-paths", sweep_paths, "paths per clip and level")->capture_default_str();
  app.add_option("--sweep-seed", sweep_seed, "seed of the random paths")->capture_default_str();
  app.add_flag("--sweep-no-variants", sweep_no_variants, "no from_frame_0 / teleport runs");
  app.add_option("--toe-height", toe_height_m, "toe base above the sole, meters (clip.h)")
      ->capture_default_str();
  app.add_option("--frames", frames_text, "BEGIN:END frame range of the clip (default: all)");
  app.add_flag("--synthetic", synthetic, "use a generated walk instead of a BVH file");
  app.add_option("--start", start_text,
                 "X,Y,Z world start of the hips (the ground is probed from 2 m above Y)")
      ->capture_default_str();
  app.add_option("--heading-deg", heading_deg, "travel direction: 0 = +X, 90 = +Z")
      ->capture_default_str();
  app.add_option("--controller", controller, "capsule | step (the seed's step rule)")
      ->capture_default_str();
  app.add_option("--layer-rule", rule_texts, "PATTERN=LAYER for --level (first match wins)");
  app.add_option("--ik-mask", ik_mask,
                 "layers the feet see (default: demo ground|steps, else all)");
  app.add_option("--body-mask", body_mask,
                 "layers the body sees (default: demo ground|ramp, else all)");
  app.add_option("--server", server_address,
                 "footfall server address (host:port or unix:/path); default: start "
                 "footfall-server on 127.0.0.1:0");
  app.add_option("--serve", serve_address,
                 "watch the replay live: start the server with --viewer ADDR (host:port) and send "
                 "frames in real time; open the printed address in a browser");
  app.add_option("--server-binary", server_binary,
                 "footfall-server to start (default: beside "
                 "this binary)");
  app.add_option("--out", out_dir, "output folder")->capture_default_str();
  app.add_option("--scenario", scenario_name, "run one built-in scenario (--list-scenarios)");
  app.add_flag("--all-scenarios", all_scenarios, "run every built-in scenario");
  app.add_flag("--list-scenarios", list_scenarios, "list the built-in scenarios and exit");
  app.add_option("--contact", contact, "derived | curve | both (contact weights sent)")
      ->capture_default_str();
  app.add_option("--data-dir", data_dir, "the real data folder (levels/, mocap/)")
      ->capture_default_str();
  app.add_flag("--no-png", no_png, "write SVG only");
  app.add_option("--probe-from-y", probe_from_y,
                 "--probe-paths: start each candidate's ground probe at this world Y (walk the "
                 "terrain under roofs and canopies)");
  app.add_flag("--csv", csv, "also write frames.csv (every foot of every frame)");
  app.add_flag("--probe-paths", probe_paths,
               "search --level for walkable straight paths for the clip and print the best");
  CLI11_PARSE(app, argc, argv);

  const std::vector<ScenarioSpec> builtin = BuiltinScenarios(data_dir);
  if (list_scenarios) {
    for (const ScenarioSpec& s : builtin)
      std::printf("%-12s %s\n", s.name.c_str(), s.title.c_str());
    return 0;
  }

  if (sweep) {
    return RunSweepCommand(data_dir, sweep_short, server_binary, server_address, out_dir, !no_png,
                           [&](SweepOptions* o) {
                             o->only_clip = sweep_clip;
                             o->only_level = sweep_level;
                             o->only_path = sweep_path;
                             o->only_variant = sweep_variant;
                             if (!sweep_short) o->paths = sweep_paths;
                             o->seed = sweep_seed;
                             o->variants = !sweep_no_variants;
                             if (contact == "derived")
                               o->replay.sources = {ContactSource::kDerived};
                             if (contact == "curve") o->replay.sources = {ContactSource::kCurve};
                           });
  }

  // The clip.
  ClipOptions clip_options;
  auto bvh = synthetic ? core::StatusOr<BvhClip>(BvhClip{}) : LoadBvhFile(bvh_path);
  if (!bvh.ok()) return Fail(bvh.status().message());
  if (joints == "auto" && !synthetic) {
    auto detected = DetectClipJoints(*bvh, fs::path(bvh_path).filename().string());
    if (!detected.ok()) return Fail(detected.status().message());
    clip_options.joints = *detected;
  } else if (!synthetic) {
    const std::vector<std::string> names = Split(joints, ',');
    if (names.size() != 5) return Fail("--joints needs five names: HIPS,LA,LT,RA,RT, or auto");
    clip_options.joints = {names[0], names[1], names[2], names[3], names[4]};
  }
  clip_options.unit_scale =
      unit_scale > 0.0f || synthetic ? unit_scale : DetectUnitScale(*bvh, clip_options.joints);
  if (!synthetic && !keep_inserted_pose &&
      FirstFrameIsInsertedPose(*bvh, clip_options.joints, clip_options.unit_scale)) {
    clip_options.first_frame = 1;
  }
  clip_options.toe_height_m = toe_height_m;
  if (!frames_text.empty()) {
    const std::vector<std::string> range = Split(frames_text, ':');
    if (range.size() != 2) return Fail("--frames needs BEGIN:END");
    clip_options.first_frame = std::stoul(range[0]);
    clip_options.last_frame = std::stoul(range[1]);
  }
  FootClip clip;
  if (synthetic) {
    clip = MakeSyntheticWalk(8.0);
    if (!frames_text.empty()) {  // BEGIN:END of the generated walk too
      const size_t end = std::min(clip.frames.size(), static_cast<size_t>(clip_options.last_frame));
      const size_t begin = std::min(end, static_cast<size_t>(clip_options.first_frame));
      clip.frames = std::vector(clip.frames.begin() + static_cast<std::ptrdiff_t>(begin),
                                clip.frames.begin() + static_cast<std::ptrdiff_t>(end));
    }
  } else {
    auto made = MakeFootClip(*bvh, fs::path(bvh_path).filename().string(), clip_options);
    if (!made.ok()) return Fail(made.status().message());
    clip = std::move(*made);
  }
  const ClipContacts contacts = AnalyzeContacts(clip);
  size_t phases = 0;
  for (const FootContacts& c : contacts.feet) phases += c.phases.size();
  std::printf(
      "clip %s: %zu frames at %.0f Hz (%.2f s), floor %.3f m, foot height %.3f m, toe "
      "height %.3f m, legs %.3f/%.3f m, %zu contact phases\n",
      clip.name.c_str(), clip.frames.size(), 1.0 / clip.frame_time_s, clip.duration_s(),
      clip.floor_y_m, clip.foot_height_m, clip.toe_height_m, clip.leg_length_m[kLeft],
      clip.leg_length_m[kRight], phases);

  std::vector<level::LayerRule> rules;
  for (const std::string& text : rule_texts) {
    level::LayerRule rule;
    if (!ParseRule(text, &rule)) return Fail("--layer-rule " + text + ": expected PATTERN=LAYER");
    rules.push_back(rule);
  }
  level::EmbreeDevice device;

  if (probe_paths) {
    auto level = LoadReplayLevel(device, level_path, rules);
    if (!level.ok()) return Fail(level.status().message());
    const level::LevelInfo& info = level->level->info();
    PathSearch search;
    search.bounds_min_m = info.bounds_min;
    search.bounds_max_m = info.bounds_max;
    search.grid_step_m = std::max(0.5f, (info.bounds_max.x - info.bounds_min.x) / 60.0f);
    if (ik_mask >= 0) search.ik_layer_mask = static_cast<uint32_t>(ik_mask);
    if (body_mask >= 0) search.body_layer_mask = static_cast<uint32_t>(body_mask);
    search.max_results = 15;
    search.probe_from_y_m = probe_from_y;
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<PathCandidate> found = FindWalkablePaths(*level->level, clip, search);
    std::printf("%zu best walkable paths on %s (grid %.2f m, headings every %.0f deg, %.1f s):\n",
                found.size(), level->name.c_str(), search.grid_step_m, search.heading_step_deg,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    for (const PathCandidate& c : found) {
      std::printf("  --start %.2f,%.2f,%.2f --heading-deg %.0f   unevenness %.3f m, rise %.2f m\n",
                  c.start_m.x, c.start_m.y, c.start_m.z, c.heading_deg, c.unevenness_m, c.rise_m);
    }
    return 0;
  }

  // What to run.
  std::vector<ScenarioSpec> specs;
  if (all_scenarios) {
    specs = builtin;
  } else if (!scenario_name.empty()) {
    for (const ScenarioSpec& s : builtin) {
      if (s.name == scenario_name) specs.push_back(s);
    }
    if (specs.empty()) return Fail("no scenario '" + scenario_name + "' (--list-scenarios)");
  } else {
    ScenarioSpec custom;
    custom.name = "custom";
    custom.level_path = level_path;
    custom.layer_rules = rules;
    custom.title =
        fmt::format("{} from ({}) heading {:.0f}°",
                    level_path.empty() ? "demo level" : fs::path(level_path).filename().string(),
                    start_text, heading_deg);
    if (level_path.empty()) {
      custom.ik_layer_mask = DemoIkLayerMask();
      custom.body_layer_mask = DemoBodyLayerMask();
    }
    if (ik_mask >= 0) custom.ik_layer_mask = static_cast<uint32_t>(ik_mask);
    if (body_mask >= 0) custom.body_layer_mask = static_cast<uint32_t>(body_mask);
    PlacementOptions walker;
    if (!ParseVec3(start_text, &walker.start_m)) return Fail("--start needs X,Y,Z");
    walker.heading_deg = heading_deg;
    walker.controller = controller == "step" ? Controller::kStepRule : Controller::kCapsule;
    custom.walkers = {walker};
    specs.push_back(custom);
  }

  ReplayOptions options;
  if (contact == "derived") options.sources = {ContactSource::kDerived};
  if (contact == "curve") options.sources = {ContactSource::kCurve};
  options.progress = [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };

  // The server.
  std::unique_ptr<ServerProcess> server;
  if (!serve_address.empty() && !server_address.empty()) {
    return Fail("--serve starts its own server with the viewer: leave out --server");
  }
  if (server_address.empty()) {
    std::vector<std::string> extra;
    if (!serve_address.empty()) extra = {"--viewer", serve_address};
    auto started = ServerProcess::Start(
        server_binary.empty() ? DefaultServerBinary() : fs::path(server_binary),
        std::chrono::milliseconds(20000), extra, serve_address.empty() ? "" : "viewer on ");
    if (!started.ok()) return Fail(started.status().message());
    server = std::move(*started);
    server_address = server->address();
    std::printf("started footfall-server on %s\n", server_address.c_str());
    if (!serve_address.empty()) {
      options.realtime = true;
      std::printf("viewer: open %s in a browser (the replay runs in real time)\n",
                  server->marked().c_str());
    }
    std::fflush(stdout);
  }
  auto client = footfall::Client::Connect(server_address);
  if (!client.ok()) return Fail("connect " + server_address + ": " + client.status().ToString());

  const fs::path out(out_dir);
  fs::create_directories(out);
  std::vector<ScenarioResult> results;
  const bool png = !no_png;
  for (size_t i = 0; i < specs.size(); ++i) {
    std::printf("== scenario %zu/%zu: %s — %s\n", i + 1, specs.size(), specs[i].name.c_str(),
                specs[i].title.c_str());
    std::fflush(stdout);
    auto result = RunScenario(**client, device, clip, contacts, specs[i], options);
    if (!result.ok()) return Fail(result.status().message());
    const fs::path dir = specs.size() == 1 ? out : out / specs[i].name;
    WriteScenario(*result, clip, contacts, dir, png, csv, options.sources);
    std::printf("%s: wrote %s (%.1f s)\n", specs[i].name.c_str(), dir.c_str(), result->seconds);
    results.push_back(std::move(*result));
  }
  if (specs.size() > 1) {
    nlohmann::json all = {{"scenarios", nlohmann::json::array()}};
    for (const ScenarioResult& r : results) all["scenarios"].push_back(ScenarioJson(r, clip));
    WriteText(out / "report.json", all.dump(2) + "\n");
    WriteText(out / "report.md", SummaryMarkdown(results, clip));
    const ScenarioResult* fake = nullptr;
    const ScenarioResult* step = nullptr;
    for (const ScenarioResult& r : results) {
      if (r.spec.name == "fake_stairs") fake = &r;
      if (r.spec.name == "step_stairs") step = &r;
    }
    if (fake != nullptr && step != nullptr) WriteStairsRootPlot(*fake, *step, out, png);
    std::printf("wrote %s\n", (out / "report.md").c_str());
  }
  return 0;
}

}  // namespace
}  // namespace footfall::replay

int main(int argc, char** argv) { return footfall::replay::Main(argc, argv); }
