// Reach (issue 10): with the hip joint and the leg length given, no answer puts the ankle beyond
// the leg's reach, and the pelvis comes down by what the lowest planted foot needs.
//
//        hip  o               the hip 0.80 m above the animated ankle: a straight leg
//             |
//   ankle     o  (animated, on the floor at y = 0.30: the animation's floor)
//
//   ground ======== y = 0: 30 cm below, out of the straight leg's reach
#include <gtest/gtest.h>

#include <vector>

#include "server/core/solver.h"
#include "tests/core/analytic_ground.h"
#include "tests/core/solver_test_util.h"

namespace footfall::testing {
namespace {

using core::SolverSettings;

constexpr float kLeg_m = 0.80f;  // thigh + shin

core::FootInput FootWithHip(float x, float floor_y) {
  core::FootInput foot = Foot({x, floor_y + 0.08f, 0.0f}, YawPitchRoll(0.0f), 1.0f);
  foot.hip_position = glm::vec3(x, floor_y + 0.08f + kLeg_m, 0.0f);
  foot.leg_length_m = kLeg_m;
  return foot;
}

// Without the pelvis the hip cannot come down: a target far beyond the leg fades out (the reach
// taper, contact.h) instead of being clamped, which would drag a pinned foot along.
TEST(ReachTest, WithoutThePelvisATargetFarBeyondTheLegFadesOut) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  SolverSettings settings;
  settings.pelvis = false;
  const std::vector<core::FootInput> feet = {FootWithHip(0.0f, 0.3f)};
  const core::CharacterOutput out = Solve(ground, settings, Character(feet, {0, 0.3f, 0}));
  EXPECT_EQ(out.feet[0].position_weight, 0.0f);
  EXPECT_EQ(out.pelvis_offset.y, 0.0f);
}

TEST(ReachTest, ThePelvisComesDownSoThatThePlantedFootReachesTheGround) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  SolverSettings settings;  // pelvis on, at most 0.35 m
  const std::vector<core::FootInput> feet = {FootWithHip(0.0f, 0.3f)};
  const core::CharacterOutput out = Solve(ground, settings, Character(feet, {0, 0.3f, 0}));
  const core::FootOutput& o = out.feet[0];
  EXPECT_NEAR(out.pelvis_offset.y, -0.30f, 0.01f);
  EXPECT_NEAR(o.ik_position.y, 0.08f, 1e-3f);  // the sole on the ground
  EXPECT_LE(glm::distance(o.ik_position, *feet[0].hip_position + out.pelvis_offset),
            kLeg_m + 1e-4f);
}

TEST(ReachTest, APelvisLimitedByItsMaximumStillNeverOverreaches) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  SolverSettings settings;
  settings.pelvis_max_offset_m = 0.1f;
  const std::vector<core::FootInput> feet = {FootWithHip(0.0f, 0.3f)};
  const core::CharacterOutput out = Solve(ground, settings, Character(feet, {0, 0.3f, 0}));
  EXPECT_NEAR(out.pelvis_offset.y, -0.1f, 1e-4f);
  EXPECT_LE(glm::distance(out.feet[0].ik_position, *feet[0].hip_position + out.pelvis_offset),
            kLeg_m + 1e-4f);
}

}  // namespace
}  // namespace footfall::testing
