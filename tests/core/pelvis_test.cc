// Pelvis offset: lowered by what the lowest planted foot needs, bounded, rate-limited and
// smoothed on a stream, unsmoothed (but bounded) in one shot.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "server/core/solver.h"
#include "tests/core/analytic_ground.h"
#include "tests/core/solver_test_util.h"

namespace footfall::testing {
namespace {

using core::SolverSettings;

//   left foot on the floor, right foot over a dip of depth D
//   ======+     +======  y = 0
//         |  R  |
//         +=====+        y = -D
AnalyticGround Dip(float depth) {
  AnalyticGround ground;
  ground.AddFloor(0.0f, 0, {}, {RectXz{{0.05f, -1.0f}, {1.0f, 1.0f}}});
  ground.AddFloor(-depth);
  return ground;
}

SolverSettings Settings() {
  SolverSettings settings;
  settings.algorithm = core::Algorithm::kAnkle;
  settings.probe_count = 1;
  return settings;
}

std::vector<core::FootInput> Feet(float right_contact, float right_x = 0.15f) {
  return {Foot({-0.15f, 0.08f, 0.0f}, YawPitchRoll(0.0f), 1.0f),
          Foot({right_x, 0.08f, 0.0f}, YawPitchRoll(0.0f), right_contact)};
}

TEST(PelvisTest, LowersByWhatTheLowestPlantedFootNeeds) {
  const AnalyticGround ground = Dip(0.2f);
  const std::vector<core::FootInput> feet = Feet(1.0f);
  const core::CharacterOutput out = Solve(ground, Settings(), Character(feet));
  EXPECT_NEAR(out.pelvis_offset.y, -0.2f, 1e-5f);
  EXPECT_EQ(out.pelvis_offset.x, 0.0f);
  EXPECT_EQ(out.pelvis_offset.z, 0.0f);
}

TEST(PelvisTest, IsWeightedByTheFootsContact) {
  const AnalyticGround ground = Dip(0.2f);
  const std::vector<core::FootInput> half = Feet(0.5f);
  EXPECT_NEAR(Solve(ground, Settings(), Character(half)).pelvis_offset.y, -0.1f, 1e-5f);
  const std::vector<core::FootInput> lifted = Feet(0.0f);
  EXPECT_EQ(Solve(ground, Settings(), Character(lifted)).pelvis_offset.y, 0.0f);
}

TEST(PelvisTest, IsBoundedByTheMaxOffset) {
  const AnalyticGround ground = Dip(0.5f);  // within the ray range (0.6 m under the ankle)
  const std::vector<core::FootInput> feet = Feet(1.0f);
  const core::CharacterOutput out = Solve(ground, Settings(), Character(feet));
  ASSERT_TRUE(out.feet[1].grounded);
  EXPECT_NEAR(out.pelvis_offset.y, -0.35f, 1e-6f);
}

TEST(PelvisTest, AFootOnAStepUpNeverRaisesIt) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({0.05f, -1.0f, -1.0f}, {1.0f, 0.2f, 1.0f});
  const std::vector<core::FootInput> feet = Feet(1.0f);
  EXPECT_EQ(Solve(ground, Settings(), Character(feet)).pelvis_offset.y, 0.0f);
}

TEST(PelvisTest, SwitchedOffItIsZero) {
  const AnalyticGround ground = Dip(0.2f);
  SolverSettings settings = Settings();
  settings.pelvis = false;
  const std::vector<core::FootInput> feet = Feet(1.0f);
  EXPECT_EQ(Solve(ground, settings, Character(feet)).pelvis_offset.y, 0.0f);
}

TEST(PelvisTest, OnAStreamItIsRateLimitedAndSmoothedWithoutOvershoot) {
  // At t = 0.5 s the right foot steps over the 0.3 m dip. The pelvis follows no faster than
  // pelvis_max_speed_mps (1.5 m/s), never past the target, and settles there.
  const AnalyticGround ground = Dip(0.3f);
  SolverSettings settings = Settings();
  settings.foot_lock = false;  // the foot jumps 0.2 m: no lock to release, the goal steps at once
  core::CharacterState state;
  const double dt = 1.0 / 60.0;
  float previous = 0.0f;
  float max_step = 0.0f;
  float lowest = 0.0f;
  for (int frame = 0; frame <= 90; ++frame) {
    const double t = frame * dt;
    const std::vector<core::FootInput> feet = Feet(1.0f, t < 0.5 ? -0.05f : 0.15f);
    const core::CharacterOutput out = Solve(ground, settings, Character(feet, {}, {}, t), &state);
    max_step = std::max(max_step, std::abs(out.pelvis_offset.y - previous));
    lowest = std::min(lowest, out.pelvis_offset.y);
    previous = out.pelvis_offset.y;
  }
  EXPECT_LE(max_step, settings.pelvis_max_speed_mps * dt + 1e-6);
  EXPECT_GT(max_step, 0.9f * settings.pelvis_max_speed_mps * dt);  // the limit did bind
  EXPECT_GE(lowest, -0.3f - 1e-5f);
  EXPECT_NEAR(previous, -0.3f, 1e-3f);
}

}  // namespace
}  // namespace footfall::testing
