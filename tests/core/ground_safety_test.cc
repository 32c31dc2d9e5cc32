// Holes, ledges and ceilings: a foot gets weight 0 or the correct surface, never a hit above it.
#include <gtest/gtest.h>

#include <vector>

#include "server/core/solver.h"
#include "tests/core/analytic_ground.h"
#include "tests/core/solver_test_util.h"

namespace footfall::testing {
namespace {

using core::SolverSettings;

SolverSettings Settings(uint32_t probes) {
  SolverSettings settings;
  settings.algorithm = core::Algorithm::kAnkle;
  settings.probe_count = probes;
  return settings;
}

class GroundSafetyTest : public ::testing::TestWithParam<uint32_t> {};

TEST_P(GroundSafetyTest, AFootOverAHoleGetsWeightZeroAndKeepsItsAnimatedPose) {
  //   ======+   +======   floor y = 0 with a 0.6 m hole around x = 0, nothing below it
  //         | v |
  AnalyticGround ground;
  ground.AddFloor(0.0f, 0, {}, {RectXz{{-0.3f, -0.3f}, {0.3f, 0.3f}}});
  const core::FootInput animated = Foot({0.0f, 0.09f, 0.0f}, YawPitchRoll(0.3f), 1.0f);
  const std::vector<core::FootInput> feet = {animated};
  const core::FootOutput foot =
      Solve(ground, Settings(GetParam()), Character(feet, {0.5f, 0.0f, 0.0f})).feet[0];
  EXPECT_FALSE(foot.grounded);
  EXPECT_EQ(foot.position_weight, 0.0f);
  EXPECT_EQ(foot.rotation_weight, 0.0f);
  EXPECT_EQ(foot.ik_position, animated.ankle_position);
}

TEST_P(GroundSafetyTest, AFootPastALedgeWithTheFloorOutOfRangeGetsWeightZero) {
  //   ledge y = 0 |  foot
  //   ============+   v
  //               |
  //               |          ray range ends 0.6 m under the ankle
  //               +=======   floor y = -1
  AnalyticGround ground;
  ground.AddFloor(0.0f, 0, RectXz{{-5.0f, -5.0f}, {0.0f, 5.0f}});
  ground.AddFloor(-1.0f);
  const std::vector<core::FootInput> feet = {Foot({0.2f, 0.09f, 0.0f}, YawPitchRoll(0.0f))};
  const core::FootOutput foot =
      Solve(ground, Settings(GetParam()), Character(feet, {-0.2f, 0.0f, 0.0f})).feet[0];
  EXPECT_FALSE(foot.grounded);
  EXPECT_EQ(foot.position_weight, 0.0f);
}

TEST_P(GroundSafetyTest, AFootPastALowLedgeFindsTheFloorBelow) {
  // The same ledge with the floor 0.3 m down: within range, the correct surface.
  AnalyticGround ground;
  ground.AddFloor(0.0f, 0, RectXz{{-5.0f, -5.0f}, {0.0f, 5.0f}});
  ground.AddFloor(-0.3f);
  const std::vector<core::FootInput> feet = {
      Foot({0.3f, 0.09f, 0.0f}, YawPitchRoll(0.0f))};  // heel ray at 0.23: past the edge too
  const core::FootOutput foot =
      Solve(ground, Settings(GetParam()), Character(feet, {-0.2f, 0.0f, 0.0f})).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_NEAR(foot.ground_point.y, -0.3f, 1e-5f);
}

TEST_P(GroundSafetyTest, ARayStartingAboveACeilingSlabPassesThroughItToTheFloor) {
  //   o          ray origin y = 0.59 (0.5 above the ankle)
  //   |
  //   ######     slab y in [0.47, 0.52]: its top is 0.51 above the animated sole, more than
  //   ######     step_max_height_m (0.45): a ceiling, not a step. Re-cast through it.
  //   |
  //   a          ankle y = 0.09, sole 0.01 above the floor
  //   ========   floor y = 0
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({-1.0f, 0.47f, -1.0f}, {1.0f, 0.52f, 1.0f});
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.09f, 0.0f}, YawPitchRoll(0.0f))};
  const core::FootOutput foot =
      Solve(ground, Settings(GetParam()), Character(feet, {0.0f, 0.0f, -0.1f})).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_NEAR(foot.ground_point.y, 0.0f, 1e-5f);
  EXPECT_NEAR(foot.ik_position.y, 0.08f, 1e-5f);
  EXPECT_FLOAT_EQ(foot.position_weight, 1.0f);
}

TEST_P(GroundSafetyTest, ARayStartingInsideACeilingSlabIgnoresItsInnerFace) {
  //   ######
  //   ##o###     origin inside the slab y in [0.55, 0.65]: the first surface crossed is the
  //   ##|###     slab's bottom (a back face, hit from inside), 0.54 above the sole: rejected.
  //   a
  //   ========
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({-1.0f, 0.55f, -1.0f}, {1.0f, 0.65f, 1.0f});
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.09f, 0.0f}, YawPitchRoll(0.0f))};
  const core::FootOutput foot =
      Solve(ground, Settings(GetParam()), Character(feet, {0.0f, 0.0f, -0.1f})).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_NEAR(foot.ground_point.y, 0.0f, 1e-5f);
}

TEST_P(GroundSafetyTest, ARayStartingUnderALowCeilingFindsTheFloor) {
  //   ########   ceiling y >= 0.62, origin y = 0.59 under it
  //   o
  //   a
  //   ========
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({-1.0f, 0.62f, -1.0f}, {1.0f, 0.8f, 1.0f});
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.09f, 0.0f}, YawPitchRoll(0.0f))};
  const core::FootOutput foot =
      Solve(ground, Settings(GetParam()), Character(feet, {0.0f, 0.0f, -0.1f})).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_NEAR(foot.ground_point.y, 0.0f, 1e-5f);
}

TEST_P(GroundSafetyTest, ACeilingOverAHoleLeavesTheFootUngroundedNeverOnTheCeiling) {
  AnalyticGround ground;
  ground.AddFloor(0.0f, 0, {}, {RectXz{{-0.3f, -0.3f}, {0.3f, 0.3f}}});
  ground.AddBox({-1.0f, 0.47f, -1.0f}, {1.0f, 0.52f, 1.0f});
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.09f, 0.0f}, YawPitchRoll(0.0f))};
  const core::FootOutput foot =
      Solve(ground, Settings(GetParam()), Character(feet, {0.5f, 0.0f, 0.0f})).feet[0];
  EXPECT_FALSE(foot.grounded);
  EXPECT_EQ(foot.position_weight, 0.0f);
  EXPECT_LT(foot.ik_position.y, 0.1f);
}

INSTANTIATE_TEST_SUITE_P(OneThreeAndFiveProbes, GroundSafetyTest, ::testing::Values(1u, 3u, 5u));

TEST(GroundSafetyTest, TheCapsuleProbeUnderATableFindsTheFloor) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  // Capsule rays start 0.5 above the root, over the table top (0.49, more than step_max_height_m
  // above the root): a ceiling, passed through.
  ground.AddBox({-1.0f, 0.46f, -1.0f}, {1.0f, 0.49f, 1.0f});
  SolverSettings settings;
  const std::vector<core::FootInput> feet;
  const core::CharacterOutput out = Solve(ground, settings, Character(feet));
  ASSERT_TRUE(out.ground.grounded);
  EXPECT_NEAR(out.ground.ground_height_m, 0.0f, 1e-5f);
  EXPECT_EQ(out.ground.surface, core::SurfaceClass::kFlat);
}

}  // namespace
}  // namespace footfall::testing
