// footfall-demo: a headless engine loop through the client library, nothing else of footfall.
// N characters walk the demo level's lanes (server/level/demo_level.h: eight lanes along +X from
// x = 0 to 16 m at z = 0, 6, ..., 42, walker's right = +Z) at --hz, with a procedural walk
// cycle (two feet, contact weights from the gait phase, toe positions). Every tick it submits
// the frame and reads the newest correction, as an engine would; once a second it prints the
// round trip, the share of feet grounded and locked over that second, and the skipped frames.
// When the server is down it keeps running: the weights fade to 0 and the session reconnects in
// the background.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "footfall/client.h"
#include "footfall/engine_frame.h"
#include "footfall/session.h"

namespace {

using footfall::EngineFrame;
using footfall::Quat;
using footfall::Vec3;
using Clock = std::chrono::steady_clock;

// The demo level's lanes (server/level/demo_level.h), hard-coded: the client never links the
// level ring.
constexpr int kLaneCount = 8;
constexpr float kLaneSpacingM = 6.0f;
constexpr float kLaneBeginXM = 0.5f;
constexpr float kLaneEndXM = 15.5f;

// Gait: one stride per second, feet on the ground 60% of it (a walk), 1.4 m/s.
constexpr float kStridePeriodS = 1.0f;
constexpr float kStanceFraction = 0.6f;
constexpr float kFootLiftM = 0.12f;     // swing apex above the stance height
constexpr float kAnkleHeightM = 0.08f;  // ankle above the sole (the server's foot_height_m)
constexpr float kHalfHipWidthM = 0.1f;  // feet either side of the root, along the walker's right
constexpr Vec3 kToeFromAnkleM{0.13f, -0.05f, 0.0f};  // toe base ahead of and below the ankle
// Yaw +90 degrees about +Y: the canonical model forward (+Z) turned to +X, the walking direction.
constexpr Quat kFacingPlusX{0.0f, 0.70710678f, 0.0f, 0.70710678f};

float Smoothstep(float edge0, float edge1, float x) {
  const float t = std::clamp((x - edge0) / (edge1 - edge0), 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}

struct Walker {
  uint64_t id = 0;
  float lane_z_m = 0.0f;   // world Z of the walking line
  float start_x_m = 0.0f;  // world X at t = 0
  float root_y_m = 0.0f;   // follows the body probe's ground height (the engine's controller)
};

// One foot of a walker at time t (canonical frame). side: -1 left (-Z), +1 right (+Z).
footfall::FootPose AnimateFoot(const Vec3& root, float speed_mps, float t_s, float side) {
  const float phase = std::fmod(t_s / kStridePeriodS + (side > 0 ? 0.5f : 0.0f), 1.0f);
  const float stance_length_m = speed_mps * kStridePeriodS * kStanceFraction;
  float forward_m = 0.0f, lift_m = 0.0f, contact = 1.0f;
  if (phase < kStanceFraction) {
    // Planted: the foot moves back relative to the root at the root's speed (still in the world).
    forward_m = stance_length_m * (0.5f - phase / kStanceFraction);
  } else {
    const float q = (phase - kStanceFraction) / (1.0f - kStanceFraction);
    forward_m = stance_length_m * (Smoothstep(0.0f, 1.0f, q) - 0.5f);
    lift_m = kFootLiftM * std::sin(3.14159265f * q);
    contact = 1.0f - Smoothstep(0.0f, 0.15f, q) * (1.0f - Smoothstep(0.85f, 1.0f, q));
  }
  footfall::FootPose foot;
  foot.ankle_position = {root.x + forward_m, root.y + kAnkleHeightM + lift_m,
                         root.z + side * kHalfHipWidthM};
  foot.ankle_rotation = kFacingPlusX;
  foot.toe_position = Vec3{foot.ankle_position.x + kToeFromAnkleM.x,
                           foot.ankle_position.y + kToeFromAnkleM.y, foot.ankle_position.z};
  foot.contact_weight = contact;
  return foot;
}

// Canonical -> the engine frame the session was opened with (what an engine would hand in).
void ToEngine(EngineFrame frame, footfall::CharacterPose* c) {
  if (frame == EngineFrame::kCanonical) return;
  c->root_position = footfall::PositionFromCanonical(frame, c->root_position);
  c->root_rotation = footfall::OrientationFromCanonical(frame, c->root_rotation);
  c->root_velocity = footfall::PositionFromCanonical(frame, c->root_velocity);
  for (footfall::FootPose& f : c->feet) {
    f.ankle_position = footfall::PositionFromCanonical(frame, f.ankle_position);
    f.ankle_rotation = footfall::OrientationFromCanonical(frame, f.ankle_rotation);
    if (f.toe_position) f.toe_position = footfall::PositionFromCanonical(frame, *f.toe_position);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string server = "127.0.0.1:50051";
  std::string level = "demo";
  std::string frame_name = "canonical";
  int characters = 1;
  double seconds = 10.0;
  double hz = 60.0;
  float speed_mps = 1.4f;
  CLI::App app{"footfall-demo: characters walking the demo level through the client library"};
  app.add_option("--server", server, "footfall server (host:port or unix:/path)")
      ->capture_default_str();
  app.add_option("--characters", characters, "characters in the crowd")
      ->check(CLI::Range(1, 20000))
      ->capture_default_str();
  app.add_option("--seconds", seconds, "run time, seconds (0 = until killed)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--hz", hz, "engine frame rate, hertz")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  app.add_option("--level", level, "level id")->capture_default_str();
  app.add_option("--speed", speed_mps, "walking speed, meters per second")
      ->check(CLI::Range(0.0f, 5.0f))
      ->capture_default_str();
  app.add_option("--frame", frame_name, "engine frame of the poses: canonical, unity, unreal")
      ->check(CLI::IsMember({"canonical", "unity", "unreal"}))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  const EngineFrame frame = frame_name == "unity"    ? EngineFrame::kUnity
                            : frame_name == "unreal" ? EngineFrame::kUnreal
                                                     : EngineFrame::kCanonical;

  footfall::ClientOptions client_options;
  client_options.require_connection = false;  // a demo (and an engine) outlives its sidecar
  client_options.connect_timeout = std::chrono::milliseconds(500);
  auto client = footfall::Client::Connect(server, client_options);
  if (!client.ok()) {
    std::fprintf(stderr, "footfall-demo: %s\n", client.status().ToString().c_str());
    return 2;
  }
  footfall::SessionOptions session_options;
  session_options.level_id = level;
  session_options.frame = frame;
  auto session = (*client)->OpenSession(session_options);
  if (!session.ok()) {
    std::fprintf(stderr, "footfall-demo: %s\n", session.status().ToString().c_str());
    return 2;
  }
  std::printf("footfall-demo: %d character(s) at %.0f Hz on level '%s' of %s (%s frame)%s\n",
              characters, hz, level.c_str(), server.c_str(), frame_name.c_str(),
              (*client)->connected() ? "" : " - server not reachable yet, running anyway");
  std::fflush(stdout);

  std::vector<Walker> walkers(static_cast<size_t>(characters));
  for (size_t i = 0; i < walkers.size(); ++i) {
    const size_t lane = i % kLaneCount, slot = i / kLaneCount;
    walkers[i].id = 1 + i;
    walkers[i].lane_z_m =
        static_cast<float>(lane) * kLaneSpacingM + 0.8f * (static_cast<float>(slot % 3) - 1.0f);
    walkers[i].start_x_m = std::fmod(static_cast<float>(slot) * 1.7f, kLaneEndXM - kLaneBeginXM);
  }

  footfall::PoseFrame pose;
  pose.characters.resize(walkers.size());
  footfall::CorrectionFrame answer;
  const auto tick =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / hz));
  const Clock::time_point start = Clock::now();
  Clock::time_point next_tick = start, next_report = start + std::chrono::seconds(1);
  footfall::LatestStatus latest;
  // Feet seen in the answers since the last report (summed over frames).
  uint64_t feet_seen = 0, feet_grounded = 0, feet_locked = 0;
  for (;;) {
    const double t_s = std::chrono::duration<double>(Clock::now() - start).count();
    if (seconds > 0 && t_s >= seconds) break;
    pose.frame_id = 0;  // the session numbers the frames
    pose.time_s = t_s;
    for (size_t i = 0; i < walkers.size(); ++i) {
      const Walker& w = walkers[i];
      const float travel =
          std::fmod(w.start_x_m + speed_mps * static_cast<float>(t_s), kLaneEndXM - kLaneBeginXM);
      const Vec3 root{kLaneBeginXM + travel, w.root_y_m, w.lane_z_m};
      footfall::CharacterPose& c = pose.characters[i];
      c.character_id = w.id;
      c.root_position = root;
      c.root_rotation = kFacingPlusX;
      c.root_velocity = {speed_mps, 0.0f, 0.0f};
      c.feet = {AnimateFoot(root, speed_mps, static_cast<float>(t_s), -1.0f),
                AnimateFoot(root, speed_mps, static_cast<float>(t_s), +1.0f)};
      ToEngine(frame, &c);
    }
    (*session)->Submit(pose);
    latest = (*session)->Latest(&answer);

    // The engine's side: blend the feet (here: count them) and let the character controller
    // follow the body probe, holding its height over gaps (more than a step down).
    for (size_t i = 0; i < answer.characters.size() && i < walkers.size(); ++i) {
      const footfall::CharacterCorrection& c = answer.characters[i];
      for (const footfall::FootCorrection& f : c.feet) {
        ++feet_seen;
        feet_grounded += f.grounded && f.position_weight > 0.0f;
        feet_locked += f.locked;
      }
      const float ground_m = footfall::LengthToCanonical(frame, c.ground.ground_height_m);
      if (latest.weight_scale > 0.0f && c.ground.grounded &&
          std::abs(ground_m - walkers[i].root_y_m) < 0.5f) {
        walkers[i].root_y_m += 0.3f * (ground_m - walkers[i].root_y_m);
      }
    }

    const Clock::time_point now = Clock::now();
    if (now >= next_report) {
      next_report += std::chrono::seconds(1);
      const footfall::SessionStats s = (*session)->Stats();
      const std::string server_state =
          latest.connected
              ? "connected"
              : fmt::format("server away, reconnecting (weight {:.2f})", latest.weight_scale);
      const auto percent = [&](uint64_t n) {
        return feet_seen ? 100.0 * static_cast<double>(n) / static_cast<double>(feet_seen) : 0.0;
      };
      std::printf(
          "t=%5.1fs  sent %llu answered %llu skipped %llu (local %llu, server %llu)  rtt p50 %.2f "
          "ms p99 %.2f ms  feet grounded %.0f%% locked %.0f%% of %zu  weight %.2f  %s  "
          "reconnects %llu\n",
          t_s, static_cast<unsigned long long>(s.frames_sent),
          static_cast<unsigned long long>(s.frames_answered),
          static_cast<unsigned long long>(s.frames_skipped()),
          static_cast<unsigned long long>(s.frames_skipped_local),
          static_cast<unsigned long long>(s.frames_skipped_server), s.rtt_p50_ms, s.rtt_p99_ms,
          percent(feet_grounded), percent(feet_locked), 2 * walkers.size(), latest.weight_scale,
          server_state.c_str(), static_cast<unsigned long long>(s.reconnects));
      feet_seen = feet_grounded = feet_locked = 0;
      std::fflush(stdout);
    }
    next_tick += tick;
    if (next_tick < now) next_tick = now;  // late (a slow machine): do not try to catch up
    std::this_thread::sleep_until(next_tick);
  }
  const footfall::SessionStats s = (*session)->Stats();
  std::printf(
      "done: %llu frames submitted, %llu answered, %llu skipped, %llu lost, %llu reconnects\n",
      static_cast<unsigned long long>(s.frames_submitted),
      static_cast<unsigned long long>(s.frames_answered),
      static_cast<unsigned long long>(s.frames_skipped()),
      static_cast<unsigned long long>(s.frames_lost),
      static_cast<unsigned long long>(s.reconnects));
  return 0;
}
