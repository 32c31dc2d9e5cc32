// Critically damped smoothing on a stream: frame-rate independent (exact closed-form spring,
// driven by time_s), rate-limited while planted, snapping on a first frame or a frame without
// progress, reset by a foot count change.
#include "server/core/smoothing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "server/core/solver.h"
#include "tests/core/analytic_ground.h"
#include "tests/core/solver_test_util.h"

namespace footfall::testing {
namespace {

using core::SolverSettings;

SolverSettings Settings() {
  SolverSettings settings;
  settings.algorithm = core::Algorithm::kAnkle;
  settings.probe_count = 1;
  settings.foot_lock = false;  // smoothing alone
  return settings;
}

constexpr float kSlideSpeed = 0.4f;  // m/s along +X

// Runs `seconds` of a stream at `hz`: one planted foot (contact 1) sliding along +X so that it
// crosses x = 0 at t = 0.5 s exactly, a frame time at 30, 60 and 144 Hz. Returns the output
// ik position keyed by the frame index at 6 Hz (t = n / 6 s, common to all three rates).
std::map<int, glm::vec3> Trajectory(const AnalyticGround& ground, const SolverSettings& settings,
                                    int hz, double seconds, float* max_step_y = nullptr) {
  core::CharacterState state;
  std::map<int, glm::vec3> common;
  float previous_y = 0.0f;
  for (int k = 0; k <= static_cast<int>(seconds * hz); ++k) {
    const double t = static_cast<double>(k) / hz;
    const float x = kSlideSpeed * static_cast<float>(t - 0.5);
    const std::vector<core::FootInput> feet = {
        Foot({x, 0.08f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg), 1.0f)};
    const core::CharacterOutput out =
        Solve(ground, settings, Character(feet, {x - 0.1f, 0.0f, 0.1f}, {}, t), &state);
    const glm::vec3 p = out.feet[0].ik_position;
    if (max_step_y != nullptr && k > 0) {
      *max_step_y = std::max(*max_step_y, std::abs(p.y - previous_y));
    }
    previous_y = p.y;
    if ((k * 6) % hz == 0) common[k * 6 / hz] = p;
  }
  return common;
}

float WorstDifference(const std::map<int, glm::vec3>& a, const std::map<int, glm::vec3>& b) {
  float worst = 0.0f;
  for (const auto& [n, p] : a) worst = std::max(worst, glm::distance(p, b.at(n)));
  return worst;
}

//   the planted foot slides over a riser at t = 0.5 s
//        ->  +=======   y = h
//   ========+           y = 0
AnalyticGround Step(float height) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({0.0f, -1.0f, -1.0f}, {5.0f, height, 1.0f});
  return ground;
}

//   the planted foot slides off a ledge at t = 0.5 s
//   ========+   ->      y = h
//           +=======    y = 0
AnalyticGround Ledge(float height) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({-5.0f, -1.0f, -1.0f}, {0.0f, height, 1.0f});
  return ground;
}

TEST(SmoothingTest, TheSpringUpdateIsExactSoStepSizeDoesNotMatter) {
  float x1 = 1.0f, v1 = 0.0f, x2 = 1.0f, v2 = 0.0f;
  core::CriticallyDampedDecay(x1, v1, 30.0f, 0.1f);
  for (int i = 0; i < 100; ++i) core::CriticallyDampedDecay(x2, v2, 30.0f, 0.001f);
  EXPECT_NEAR(x1, x2, 1e-6f);
  EXPECT_NEAR(v1, v2, 1e-5f);
  EXPECT_NEAR(x1, (1.0f + 3.0f) * std::exp(-3.0f), 1e-6f);  // (x0 + omega x0 t) e^(-omega t)
}

TEST(SmoothingTest, CurvedGroundGivesTheSameTrajectoryAt30And60And144Hz) {
  //        .--.        sphere r = 1 m, cap 6 cm high, the foot's whole path on it:
  //   ___.'  ->      '.___   the ground under the foot changes every frame, continuously.
  // Between two frames the goal is taken to move linearly (first-order hold), so the rates differ
  // only by how well a line follows the curve over one frame. Stated tolerance: 0.1 mm (measured
  // about 0.02 mm; the cap is 60 mm high).
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddSphere({0.1f, -0.94f, 0.0f}, 1.0f);
  const auto at30 = Trajectory(ground, Settings(), 30, 1.5);
  const auto at60 = Trajectory(ground, Settings(), 60, 1.5);
  const auto at144 = Trajectory(ground, Settings(), 144, 1.5);
  ASSERT_EQ(at30.size(), 10u);
  const float worst = std::max(WorstDifference(at30, at144), WorstDifference(at60, at144));
  std::printf("  worst difference between rates (curved ground): %.4f mm\n", 1000.0f * worst);
  EXPECT_LT(worst, 0.1e-3f);
  // The correction follows the ground with no horizontal lag behind the animation: it is the
  // animation's own travel plus the (smoothed) ground offset.
  for (const auto& [n, p] : at144) {
    const float x = kSlideSpeed * (static_cast<float>(n) / 6.0f - 0.5f);
    EXPECT_NEAR(p.x, x, 0.08f * 0.35f);  // at most foot_height * sin(cap slope) from it
  }
}

TEST(SmoothingTest, ADropIsFollowedSmoothlyAndRatesDifferOnlyByWhenTheJumpIsSeen) {
  // A 2 cm drop crossed at t = 0.5 s. Its time is known only to within a frame: a frame that
  // sees a new goal takes it to have moved linearly during the frame before. So a slower rate
  // starts moving earlier, by at most the step response over one 30 Hz frame:
  //   0.02 m * (1 - (1 + w dt) e^(-w dt)), w = 2 pi 20 Hz, dt = 1/30 s   (= 18.4 mm).
  // The spring's peak rate (0.92 m/s) stays under planted_max_speed_mps: no rate limit here.
  const AnalyticGround ground = Ledge(0.02f);
  const float omega = core::SpringOmega(Settings().smoothing_hz);
  const float w_dt = omega / 30.0f;
  const float bound = 0.02f * (1.0f - (1.0f + w_dt) * std::exp(-w_dt));
  float step30 = 0.0f;
  const auto at30 = Trajectory(ground, Settings(), 30, 1.5, &step30);
  const auto at144 = Trajectory(ground, Settings(), 144, 1.5);
  const float worst = WorstDifference(at30, at144);
  std::printf("  worst difference 30 vs 144 Hz (2 cm drop): %.2f mm, bound %.2f mm\n",
              1000.0f * worst, 1000.0f * bound);
  EXPECT_LE(worst, bound);
  EXPECT_NEAR(at30.rbegin()->second.y, 0.08f, 1e-5f);              // settled under the ledge
  EXPECT_NEAR(at30.at(2).y, 0.10f, 1e-6f);                         // nothing moved before it
  EXPECT_LT(at30.at(4).y, at30.at(3).y);                           // still falling after it, and
  for (const auto& [n, p] : at144) EXPECT_GE(p.y, 0.08f - 1e-6f);  // never past it
}

TEST(SmoothingTest, ATallDropUnderAPlantedFootGlidesAtThePlantedRateAtEveryFrameRate) {
  // A 15 cm drop: the correction moves at planted_max_speed_mps (1 m/s) instead of jumping, so
  // no frame moves the foot more than 1 m/s * dt. The glide itself is the same at any rate; it
  // starts up to one frame earlier at the slower rate (see above), so the trajectories differ
  // by at most 1 m/s * (1/30 - 1/144) s = 26.4 mm while gliding, and agree once settled.
  const AnalyticGround ground = Ledge(0.15f);
  const SolverSettings settings = Settings();
  float step30 = 0.0f, step144 = 0.0f;
  const auto at30 = Trajectory(ground, settings, 30, 1.5, &step30);
  const auto at144 = Trajectory(ground, settings, 144, 1.5, &step144);
  const float bound = settings.planted_max_speed_mps * (1.0f / 30.0f - 1.0f / 144.0f);
  const float worst = WorstDifference(at30, at144);
  std::printf(
      "  worst difference 30 vs 144 Hz (15 cm drop, rate-limited): %.2f mm, bound "
      "%.2f mm\n",
      1000.0f * worst, 1000.0f * bound);
  EXPECT_LE(worst, bound + 1e-4f);
  EXPECT_LE(step30, settings.planted_max_speed_mps / 30.0f + 1e-5f);
  EXPECT_LE(step144, settings.planted_max_speed_mps / 144.0f + 1e-5f);
  EXPECT_NEAR(at30.rbegin()->second.y, 0.08f, 1e-4f);
  EXPECT_NEAR(at144.rbegin()->second.y, 0.08f, 1e-4f);
}

TEST(SmoothingTest, ARiserIsClimbedAtOnceNeverThroughTheGround) {
  // Smoothing and the planted rate limit only ever lag a correction downward: a foot lagging
  // under its goal is a foot in the ground. Over a 2 cm and a 15 cm riser, at 30 and 144 Hz,
  // every frame's ankle is at or above the ground's (the animated ankle is at 8 cm).
  for (const float height : {0.02f, 0.15f}) {
    for (const int hz : {30, 144}) {
      const AnalyticGround ground = Step(height);
      core::CharacterState state;
      for (int k = 0; k <= static_cast<int>(1.5 * hz); ++k) {
        const double t = static_cast<double>(k) / hz;
        const float x = kSlideSpeed * static_cast<float>(t - 0.5);
        const std::vector<core::FootInput> feet = {
            Foot({x, 0.08f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg), 1.0f)};
        const core::CharacterOutput out =
            Solve(ground, Settings(), Character(feet, {x - 0.1f, 0.0f, 0.1f}, {}, t), &state);
        const float ground_y = x >= 0.0f ? height : 0.0f;
        EXPECT_GE(out.feet[0].ik_position.y, ground_y + 0.08f - 1e-5f)
            << "riser " << height << " m at " << hz << " Hz, frame " << k;
      }
    }
  }
}

TEST(SmoothingTest, TheFirstFrameAndAFrameWithoutProgressSnapToTheUnsmoothedAnswer) {
  const AnalyticGround ground = Step(0.1f);
  const SolverSettings settings = Settings();
  core::CharacterState state;
  const std::vector<core::FootInput> before = {
      Foot({-0.05f, 0.08f, 0.0f}, YawPitchRoll(0.0f), 1.0f)};
  const std::vector<core::FootInput> after = {Foot({0.05f, 0.08f, 0.0f}, YawPitchRoll(0.0f), 1.0f)};
  const core::CharacterOutput first =
      Solve(ground, settings, Character(before, {}, {}, 1.0), &state);
  EXPECT_EQ(first.feet[0].ik_position,
            Solve(ground, settings, Character(before)).feet[0].ik_position);
  // Same time_s again (dt = 0) and then a time in the past: no smoothing, no NaN.
  for (double t : {1.0, 0.5}) {
    const core::CharacterOutput out = Solve(ground, settings, Character(after, {}, {}, t), &state);
    EXPECT_EQ(out.feet[0].ik_position,
              Solve(ground, settings, Character(after)).feet[0].ik_position);
  }
}

TEST(SmoothingTest, AFootCountChangeResetsTheState) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  const SolverSettings settings = Settings();
  core::CharacterState state;
  const std::vector<core::FootInput> two = {FootAbove(ground, 0.1f, 0, 0, 0.05f),
                                            FootAbove(ground, -0.1f, 0, 0, 0.05f)};
  Solve(ground, settings, Character(two, {}, {}, 0.0), &state);
  const std::vector<core::FootInput> four = {
      FootAbove(ground, 0.3f, 0.2f, 0, 0.0f), FootAbove(ground, -0.3f, 0.2f, 0, 0.0f),
      FootAbove(ground, 0.3f, -0.2f, 0, 0.0f), FootAbove(ground, -0.3f, -0.2f, 0, 0.0f)};
  const core::CharacterOutput out = Solve(ground, settings, Character(four, {}, {}, 0.1), &state);
  ASSERT_EQ(state.feet.size(), 4u);
  const core::CharacterOutput fresh = Solve(ground, settings, Character(four));
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(out.feet[i].ik_position, fresh.feet[i].ik_position);
}

}  // namespace
}  // namespace footfall::testing
