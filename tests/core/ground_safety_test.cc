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

TEST_P(GroundSafetyTest, AFootUnderALowShelfStandsOnTheFloorNotOnTheShelfsUnderside) {
  //   o          ray origins y = 0.6 (ankle) and 0.55 (toe base): above the shelf
  //   |
  //   X######    top y = 0.50, a front face, 0.48 above the animated sole: a ceiling. The
  //   ###X###    re-cast starts inside the slab and meets its underside y = 0.40 from within,
  //   |          a back face only 0.38 above the sole: not ground, the ray is still in the slab.
  //   a          ankle y = 0.1, toe base y = 0.05 (sole 0.02 above the floor)
  //   X=======   floor y = 0: the ground
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({-1.0f, 0.40f, -1.0f}, {1.0f, 0.50f, 1.0f});
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.1f, 0.0f}, YawPitchRoll(0.0f))};
  for (const core::Algorithm algorithm : {core::Algorithm::kAnkle, core::Algorithm::kToes}) {
    SolverSettings settings = Settings(GetParam());
    settings.algorithm = algorithm;
    const core::FootOutput foot =
        Solve(ground, settings, Character(feet, {0.0f, 0.0f, -0.1f})).feet[0];
    ASSERT_TRUE(foot.grounded);
    EXPECT_NEAR(foot.ground_point.y, 0.0f, 1e-5f);
    EXPECT_NEAR(AnkleSole(foot).y, 0.0f, 1e-4f);
    EXPECT_LT(foot.ik_position.y, 0.40f);
    EXPECT_FLOAT_EQ(foot.position_weight, 1.0f);
  }
}

TEST_P(GroundSafetyTest, AFloorWoundUpsideDownIsStillGround) {
  //   o
  //   a
  //   X-------   floor y = 0, its normal down: the ray hits its back face first. A first hit is
  //              never refused for its face.
  AnalyticGround ground;
  ground.AddPlane(glm::vec3(0.0f), {0.0f, -1.0f, 0.0f});
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.09f, 0.0f}, YawPitchRoll(0.0f))};
  const core::FootOutput foot =
      Solve(ground, Settings(GetParam()), Character(feet, {0.0f, 0.0f, -0.1f})).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_NEAR(foot.ground_point.y, 0.0f, 1e-5f);
}

TEST_P(GroundSafetyTest, AShelfOverAFloorWoundUpsideDownStillFindsTheFloor) {
  //   X######    the shelf of the test above, wound outward
  //   ###X###    its underside: the far side of the slab, skipped
  //   a
  //   X-------   floor y = 0 wound upside down (a back face), met outside the slab: ground
  AnalyticGround ground;
  ground.AddPlane(glm::vec3(0.0f), {0.0f, -1.0f, 0.0f});
  ground.AddBox({-1.0f, 0.40f, -1.0f}, {1.0f, 0.50f, 1.0f});
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.1f, 0.0f}, YawPitchRoll(0.0f))};
  const core::FootOutput foot =
      Solve(ground, Settings(GetParam()), Character(feet, {0.0f, 0.0f, -0.1f})).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_NEAR(foot.ground_point.y, 0.0f, 1e-5f);
}

TEST_P(GroundSafetyTest, AnOpenCeilingOverAFloorWoundUpsideDownKeepsTheFloor) {
  //   X=======   an open ceiling y = 0.5 (one plane, normal up): a front face, rejected. The rule
  //   |          takes the ray to be inside a solid and skips the next back face, the floor...
  //   a
  //   X-------   floor y = 0 wound upside down, nothing under it: ...which it falls back on when
  //   |          nothing else lies below, rather than leave the foot ungrounded.
  AnalyticGround ground;
  ground.AddPlane(glm::vec3(0.0f), {0.0f, -1.0f, 0.0f});
  ground.AddFloor(0.5f);
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.1f, 0.0f}, YawPitchRoll(0.0f))};
  const core::FootOutput foot =
      Solve(ground, Settings(GetParam()), Character(feet, {0.0f, 0.0f, -0.1f})).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_NEAR(foot.ground_point.y, 0.0f, 1e-5f);
  EXPECT_FLOAT_EQ(foot.position_weight, 1.0f);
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

TEST(GroundSafetyTest, TheCapsuleProbeUnderALowShelfSeesThroughItsUndersideToTheFloor) {
  //   o   o   o   capsule rays start 0.5 above the root
  //   X###X###X   shelf top y = 0.49 (a ceiling: more than step_max_height_m above the root)
  //   ##X###X###  underside y = 0.40 (within step_max_height_m, but met from inside the slab)
  //   X===X===X   floor y = 0: the ground under the capsule
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({-1.0f, 0.40f, -1.0f}, {1.0f, 0.49f, 1.0f});
  for (const uint32_t probes : {1u, 3u, 5u}) {
    SolverSettings settings;
    settings.probe_count = probes;
    const std::vector<core::FootInput> feet;
    const core::CharacterOutput out = Solve(ground, settings, Character(feet));
    ASSERT_TRUE(out.ground.grounded) << probes;
    EXPECT_NEAR(out.ground.ground_height_m, 0.0f, 1e-5f) << probes;
    EXPECT_EQ(out.ground.surface, core::SurfaceClass::kFlat) << probes;
  }
}

}  // namespace
}  // namespace footfall::testing
