#include "tests/replay/replay.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <glm/geometric.hpp>
#include <map>
#include <thread>

#include "server/level/demo_level.h"
#include "server/level/level_file.h"
#include "tests/replay/terrain_gen.h"

namespace footfall::replay {

namespace {

using Clock = std::chrono::steady_clock;

footfall::Vec3 ToApi(const glm::vec3& v) { return {v.x, v.y, v.z}; }
footfall::Quat ToApi(const glm::quat& q) { return {.x = q.x, .y = q.y, .z = q.z, .w = q.w}; }
glm::vec3 FromApi(const footfall::Vec3& v) { return {v.x, v.y, v.z}; }
glm::quat FromApi(const footfall::Quat& q) { return glm::quat(q.w, q.x, q.y, q.z); }

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0f;
  const size_t k = std::min(values.size() - 1,
                            static_cast<size_t>(fraction * static_cast<double>(values.size())));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

// One mesh per layer, vertices compacted, for Client::UploadLevel.
footfall::UploadLevelRequest MakeUpload(const std::string& level_id, const ReplayLevel& level) {
  footfall::UploadLevelRequest request;
  request.level_id = level_id;
  std::map<uint32_t, footfall::Mesh> by_layer;
  std::map<uint32_t, std::vector<int64_t>> remap;
  const size_t vertex_count = level.mesh.vertex_count();
  for (size_t t = 0; t < level.mesh.triangle_count(); ++t) {
    const uint32_t layer = level.layers[t];
    footfall::Mesh& mesh = by_layer[layer];
    std::vector<int64_t>& map = remap[layer];
    if (map.empty()) {
      map.assign(vertex_count, -1);
      mesh.name = fmt::format("layer{}", layer);
      mesh.layer = layer;
    }
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = level.mesh.indices[3 * t + static_cast<size_t>(k)];
      if (map[v] < 0) {
        map[v] = static_cast<int64_t>(mesh.positions.size() / 3);
        mesh.positions.insert(mesh.positions.end(), &level.mesh.positions[3 * v],
                              &level.mesh.positions[3 * v] + 3);
      }
      mesh.indices.push_back(static_cast<uint32_t>(map[v]));
    }
  }
  for (auto& [layer, mesh] : by_layer) request.meshes.push_back(std::move(mesh));
  return request;
}

// The engine's side of one frame: the animated pose of every walker.
void FillPoseFrame(const FootClip& clip, const std::vector<PlacedWalk>& walks,
                   const ClipContacts& contacts, size_t f, ContactSource source,
                   footfall::PoseFrame* frame) {
  frame->frame_id = f + 1;
  frame->time_s = walks.front().frames[f].time_s;
  frame->characters.resize(walks.size());
  for (size_t w = 0; w < walks.size(); ++w) {
    const PlacedFrame& p = walks[w].frames[f];
    footfall::CharacterPose& c = frame->characters[w];
    c.character_id = w + 1;
    c.root_position = ToApi(p.root_m);
    c.root_rotation = ToApi(p.root_rotation);
    c.root_velocity = ToApi(p.root_velocity_mps);
    c.feet.resize(kFeet);
    for (size_t foot = 0; foot < kFeet; ++foot) {
      footfall::FootPose& fp = c.feet[foot];
      fp.ankle_position = ToApi(p.feet[foot].ankle_m);
      fp.ankle_rotation = ToApi(p.feet[foot].rotation);
      fp.toe_position = ToApi(p.feet[foot].toe_m);
      // The skeleton's hip joint and leg length: the engine knows both.
      fp.hip_position = ToApi(p.feet[foot].hip_m);
      fp.leg_length_m = clip.leg_length_m[foot];
      if (source == ContactSource::kCurve) {
        fp.contact_weight = contacts.feet[foot].curve[f];
      } else {
        fp.contact_weight.reset();
      }
    }
  }
}

// The engine applying one answer (evaluation.h spells out the rules).
void ApplyCorrection(const FootClip& clip, const PlacedFrame& p,
                     const footfall::CharacterCorrection* correction, bool use_pelvis,
                     std::array<FootSample, kFeet>* feet, glm::vec3* hips, glm::vec3* pelvis) {
  *pelvis = glm::vec3(0.0f);
  if (correction != nullptr && use_pelvis) *pelvis = FromApi(correction->pelvis_offset);
  *hips = p.hips_m + *pelvis;
  for (size_t foot = 0; foot < kFeet; ++foot) {
    const ClipFootPose& a = p.feet[foot];
    FootSample& s = (*feet)[foot];
    s.hip_m = a.hip_m + *pelvis;
    s.ankle_m = a.ankle_m + *pelvis;
    s.rotation = a.rotation;
    s.position_weight = 0.0f;
    s.locked = false;
    s.grounded = false;
    if (correction != nullptr && foot < correction->feet.size()) {
      const footfall::FootCorrection& c = correction->feet[foot];
      const float wp = std::clamp(c.position_weight, 0.0f, 1.0f);
      const float wr = std::clamp(c.rotation_weight, 0.0f, 1.0f);
      s.ankle_m = glm::mix(s.ankle_m, FromApi(c.ik_position), wp);
      s.rotation =
          glm::normalize(glm::slerp(a.rotation, glm::normalize(FromApi(c.ik_rotation)), wr));
      s.position_weight = wp;
      s.locked = c.locked;
      s.grounded = c.grounded;
      s.contact_weight = c.contact_weight;
    }
    const glm::quat delta = s.rotation * glm::inverse(a.rotation);
    s.toe_m = s.ankle_m + delta * (a.toe_m - a.ankle_m);
    s.tip_m = s.ankle_m + delta * (a.tip_m - a.ankle_m);
    s.sole_m[kHeel] = HeelSole(s.ankle_m, s.rotation, clip.foot_height_m, clip.heel_back_m);
    s.sole_m[kBall] = BallSole(s.toe_m, s.rotation, clip.toe_height_m);
    s.sole_m[kTip] = TipSole(s.tip_m, s.rotation, clip.toe_height_m);
  }
}

}  // namespace

const char* ContactSourceName(ContactSource source) {
  return source == ContactSource::kCurve ? "curve" : "derived";
}

std::vector<Configuration> StandardConfigurations(const FootClip& clip, uint32_t ik_layer_mask,
                                                  uint32_t body_layer_mask) {
  footfall::SolverSettings base;
  base.foot_height_m = clip.foot_height_m;
  base.toe_height_m = clip.toe_height_m;
  // The solver's leg_length_m is hip to sole; the clip's is hip to ankle.
  base.leg_length_m =
      std::max(clip.leg_length_m[kLeft], clip.leg_length_m[kRight]) + clip.foot_height_m;
  // The footprint of this skeleton (both offsets from the ankle, as the solver lays out its
  // probes): the heel probe heel_back_m behind the ankle, the ball probe under the toe tip.
  const FootprintExtent footprint = MeasureFootprint(clip);
  base.probe_heel_offset_m = std::clamp(footprint.heel_behind_ankle_m, 0.0f, 0.5f);
  base.probe_ball_offset_m = std::clamp(footprint.tip_ahead_of_ankle_m, 0.0f, 0.5f);
  base.ik_layer_mask = ik_layer_mask;
  base.body_layer_mask = body_layer_mask;
  const auto make = [&](const char* name, footfall::Algorithm algorithm, uint32_t probes, bool lock,
                        bool pelvis) {
    Configuration c;
    c.name = name;
    c.settings = base;
    c.settings.algorithm = algorithm;
    c.settings.probe_count = probes;
    c.settings.foot_lock = lock;
    c.settings.pelvis = pelvis;
    return c;
  };
  std::vector<Configuration> out;
  Configuration none;
  none.name = "none";
  none.corrected = false;
  out.push_back(none);
  out.push_back(make("ankle", footfall::Algorithm::kAnkle, 1, false, false));
  out.push_back(make("toes", footfall::Algorithm::kToes, 1, false, false));
  out.push_back(make("toes+probes", footfall::Algorithm::kToes, 5, false, false));
  out.push_back(make("toes+probes+lock", footfall::Algorithm::kToes, 5, true, false));
  out.push_back(make("toes+probes+lock+pelvis", footfall::Algorithm::kToes, 5, true, true));
  return out;
}

core::StatusOr<ReplayLevel> LoadReplayLevel(const level::EmbreeDevice& device,
                                            const std::filesystem::path& path,
                                            const std::vector<level::LayerRule>& rules) {
  ReplayLevel out;
  const std::string text = path.string();
  if (path.empty()) {
    out.name = "demo";
    out.mesh = level::BuildDemoLevel();
  } else if (text.starts_with(kGeneratedPrefix)) {
    auto terrain = FindTerrain(text.substr(std::string_view(kGeneratedPrefix).size()));
    if (!terrain.ok()) return terrain.status();
    out.name = terrain->name;
    out.mesh = MakeTerrainMesh(*terrain);
  } else {
    out.name = path.filename().string();
    auto mesh = level::LoadLevelFile(path, out.name, level::LoadLimits{});
    if (!mesh.ok()) return mesh.status();
    out.mesh = std::move(*mesh);
  }
  out.layers = level::AssignLayers(out.mesh, rules);
  auto built = level::Level::Build(device, out.mesh, out.layers, out.name, 1, out.name);
  if (!built.ok()) return built.status();
  out.level = *built;
  return out;
}

std::vector<ProfileSample> GroundProfile(const core::GroundQuery& level, uint32_t mask,
                                         const PlacedWalk& walk, float from_m, float to_m,
                                         float step_m) {
  std::vector<core::GroundRay> rays;
  std::vector<float> distances;
  float top = -1e9f;
  for (const PlacedFrame& f : walk.frames) top = std::max(top, f.root_m.y);
  for (float d = from_m; d <= to_m; d += step_m) {
    const glm::vec3 p = walk.start_m + walk.heading * d;
    rays.push_back({.origin = {p.x, top + 2.0f, p.z},
                    .direction = {0.0f, -1.0f, 0.0f},
                    .max_distance_m = 50.0f,
                    .layer_mask = mask});
    distances.push_back(d);
  }
  std::vector<core::GroundHit> hits(rays.size());
  level.CastRays(rays, hits);
  std::vector<ProfileSample> out(rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    out[i] = {distances[i], hits[i].hit ? hits[i].point.y : 0.0f, hits[i].hit};
  }
  return out;
}

core::StatusOr<ScenarioResult> RunScenario(footfall::Client& client,
                                           const level::EmbreeDevice& device, const FootClip& clip,
                                           const ClipContacts& contacts, const ScenarioSpec& spec,
                                           const ReplayOptions& options) {
  const auto started = Clock::now();
  auto level = LoadReplayLevel(device, spec.level_path, spec.layer_rules);
  if (!level.ok()) return level.status();
  const std::string level_id = "replay-" + spec.name;
  const core::Status uploaded = UploadReplayLevel(client, *level, level_id);
  if (!uploaded.ok()) return core::Internal("scenario " + spec.name + ": " + uploaded.message());
  if (options.progress) {
    options.progress(fmt::format("{}: level {} ({} triangles) uploaded as '{}'", spec.name,
                                 level->name, level->mesh.triangle_count(), level_id));
  }
  auto result = RunScenarioOn(client, *level, level_id, clip, contacts, spec, options);
  if (result.ok()) result->seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return result;
}

core::Status UploadReplayLevel(footfall::Client& client, const ReplayLevel& level,
                               const std::string& level_id) {
  auto uploaded = client.UploadLevel(MakeUpload(level_id, level));
  if (!uploaded.ok()) {
    return core::Internal(
        fmt::format("upload of {}: {}", level.name, uploaded.status().ToString()));
  }
  return core::Status{};
}

core::StatusOr<ScenarioResult> RunScenarioOn(footfall::Client& client, const ReplayLevel& level_in,
                                             const std::string& level_id, const FootClip& clip,
                                             const ClipContacts& contacts, const ScenarioSpec& spec,
                                             const ReplayOptions& options) {
  const auto started = Clock::now();
  const auto say = [&](const std::string& line) {
    if (options.progress) options.progress(line);
  };
  if (spec.walkers.empty()) {
    return core::InvalidArgument(fmt::format("scenario {}: no walkers", spec.name));
  }
  const ReplayLevel* level = &level_in;
  ScenarioResult result;
  result.spec = spec;
  result.level = level->level;
  for (const PlacementOptions& placement : spec.walkers) {
    PlacementOptions p = placement;
    p.body_layer_mask = spec.body_layer_mask;
    result.walks.push_back(PlaceClip(clip, *level->level, p));
    if (spec.teleport_frame > 0 && spec.teleport_frame < clip.frames.size()) {
      PlacementOptions to = spec.teleport_to;
      to.body_layer_mask = spec.body_layer_mask;
      const PlacedWalk there = PlaceClip(clip, *level->level, to);
      PlacedWalk& walk = result.walks.back();
      std::copy(there.frames.begin() + static_cast<std::ptrdiff_t>(spec.teleport_frame),
                there.frames.end(),
                walk.frames.begin() + static_cast<std::ptrdiff_t>(spec.teleport_frame));
    }
  }
  // At a teleport the clip's contact phases end (a planted foot does not slide to the new place).
  ClipContacts cut_contacts;
  const ClipContacts* contacts_used = &contacts;
  if (spec.teleport_frame > 0 && spec.teleport_frame < clip.frames.size()) {
    cut_contacts = CutContacts(contacts, spec.teleport_frame);
    contacts_used = &cut_contacts;
  }

  std::vector<Configuration> configurations;
  for (Configuration& c : StandardConfigurations(clip, spec.ik_layer_mask, spec.body_layer_mask)) {
    if (options.only.empty() ||
        std::find(options.only.begin(), options.only.end(), c.name) != options.only.end()) {
      configurations.push_back(std::move(c));
    }
  }
  const size_t n = clip.frames.size();
  const size_t runs = configurations.size() * options.sources.size();
  size_t run = 0;
  for (ContactSource source : options.sources) {
    for (const Configuration& configuration : configurations) {
      ++run;
      ConfigurationResult out;
      out.name = configuration.name;
      out.source = source;
      out.tracks.resize(result.walks.size());
      for (WalkerTrack& track : out.tracks) {
        track.feet.resize(n);
        track.hips_m.resize(n);
        track.pelvis_offset_m.resize(n);
      }
      // `none` sends nothing: run once, with the first source, listed as derived.
      if (!configuration.corrected && source != options.sources.front()) continue;
      if (!configuration.corrected) out.source = ContactSource::kDerived;
      std::unique_ptr<footfall::Session> session;
      if (configuration.corrected) {
        footfall::SessionOptions session_options;
        session_options.level_id = level_id;
        session_options.settings = configuration.settings;
        auto opened = client.OpenSession(session_options);
        if (!opened.ok()) {
          return core::Internal(
              fmt::format("scenario {}: open session: {}", spec.name, opened.status().ToString()));
        }
        session = std::move(*opened);
      }
      footfall::PoseFrame frame;
      footfall::CorrectionFrame answer;
      std::vector<double> rtt_ms;
      rtt_ms.reserve(n);
      const Clock::time_point run_start = Clock::now();
      for (size_t f = 0; f < n; ++f) {
        if (options.realtime) {
          std::this_thread::sleep_until(
              run_start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                              static_cast<double>(f) * clip.frame_time_s)));
        }
        if (session) {
          FillPoseFrame(clip, result.walks, *contacts_used, f, source, &frame);
          footfall::Status status;
          for (int attempt = 0;; ++attempt) {
            const auto sent = Clock::now();
            status = session->Correct(frame, options.frame_timeout, &answer);
            rtt_ms.push_back(
                std::chrono::duration<double, std::milli>(Clock::now() - sent).count());
            // The stream comes up in the background: the first frames may find it not yet up.
            if (status.code() != footfall::StatusCode::kUnavailable || f > 0 || attempt >= 50)
              break;
            rtt_ms.pop_back();
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
          }
          if (!status.ok()) {
            return core::Internal(fmt::format("scenario {}: {} frame {}: {}", spec.name,
                                              configuration.name, f, status.ToString()));
          }
          if (answer.characters.size() != result.walks.size()) {
            return core::Internal(
                fmt::format("scenario {}: {} frame {}: {} characters answered of {}", spec.name,
                            configuration.name, f, answer.characters.size(), result.walks.size()));
          }
        }
        for (size_t w = 0; w < result.walks.size(); ++w) {
          const footfall::CharacterCorrection* c = session ? &answer.characters[w] : nullptr;
          if (c != nullptr && !c->error.empty()) {
            return core::Internal(fmt::format("scenario {}: {} frame {} walker {}: {}", spec.name,
                                              configuration.name, f, w, c->error));
          }
          const bool pelvis = configuration.settings.pelvis.value_or(false);
          ApplyCorrection(clip, result.walks[w].frames[f], c, pelvis, &out.tracks[w].feet[f],
                          &out.tracks[w].hips_m[f], &out.tracks[w].pelvis_offset_m[f]);
        }
      }
      for (size_t w = 0; w < result.walks.size(); ++w) {
        MeasureGround(*level->level, spec.ik_layer_mask, result.walks[w], &out.tracks[w]);
      }
      out.metrics = ComputeMetrics(clip, *contacts_used, out.tracks, clip.frame_time_s);
      out.round_trip_ms_p50 = Percentile(rtt_ms, 0.5);
      out.round_trip_ms_p99 = Percentile(rtt_ms, 0.99);
      say(fmt::format(
          "{}: [{}/{}] {:<24} ({}) pen {:.1f}% float {:.1f}% slide p95 {:.1f} cm "
          "jitter p99 {:.1f} cm",
          spec.name, run, runs, configuration.name, ContactSourceName(out.source),
          100.0f * out.metrics.penetration_frames_ratio, 100.0f * out.metrics.float_frames_ratio,
          100.0f * out.metrics.sliding_m_p95, 100.0f * out.metrics.jitter_m_p99));
      result.configurations.push_back(std::move(out));
    }
  }
  result.seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return result;
}

}  // namespace footfall::replay
