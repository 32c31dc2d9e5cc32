// Footprint probes: several rays per foot, one support plane fitted to their hits, robust on step
// edges, rough ground and ledges; tilt clamped.
#include "server/core/footprint.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "server/core/solver.h"
#include "tests/core/analytic_ground.h"
#include "tests/core/solver_test_util.h"

namespace footfall::testing {
namespace {

using core::Algorithm;
using core::SolverSettings;

SolverSettings FiveProbeAnkle() {
  SolverSettings settings;
  settings.algorithm = Algorithm::kAnkle;
  settings.probe_count = 5;
  return settings;
}

core::GroundHit Hit(const glm::vec3& point, const glm::vec3& normal = core::kUp) {
  core::GroundHit hit;
  hit.hit = true;
  hit.point = point;
  hit.normal = glm::normalize(normal);
  return hit;
}

TEST(FootprintTest, LayoutsPlaceTheRaysAtHeelBallAndSides) {
  const core::FootprintLayout five = core::MakeFootprintLayout(5, 0.07f, 0.08f, 0.045f);
  EXPECT_EQ(five.count, 5u);
  EXPECT_TRUE(five.has_reference_ray);
  EXPECT_EQ(five.offsets_m[0], glm::vec2(0.0f, 0.0f));
  EXPECT_EQ(five.offsets_m[1], glm::vec2(-0.07f, 0.0f));
  EXPECT_EQ(five.offsets_m[2], glm::vec2(0.08f, 0.0f));
  const core::FootprintLayout three = core::MakeFootprintLayout(3, 0.07f, 0.08f, 0.045f);
  EXPECT_EQ(three.count, 3u);
  EXPECT_FALSE(three.has_reference_ray);
  EXPECT_EQ(three.offsets_m[1], glm::vec2(0.08f, 0.045f));
  EXPECT_EQ(core::MakeFootprintLayout(1, 0.07f, 0.08f, 0.045f).count, 1u);
}

TEST(FootprintTest, LeastSquaresRecoversATiltedPlaneThroughFiveHits) {
  const glm::vec3 n = glm::normalize(glm::vec3(0.3f, 1.0f, -0.2f));
  std::vector<core::GroundHit> hits;
  for (glm::vec2 xz : {glm::vec2(0, 0), glm::vec2(-0.07f, 0), glm::vec2(0.08f, 0),
                       glm::vec2(0, 0.045f), glm::vec2(0, -0.045f)}) {
    const float y = -(n.x * xz.x + n.z * xz.y) / n.y;
    hits.push_back(Hit({xz.x, y, xz.y}, glm::vec3(0, 1, 0)));  // normals deliberately wrong
  }
  const core::SupportPlane plane =
      core::FitSupportPlane(hits, glm::vec3(0.0f, 5.0f, 0.0f), 0.05f, 0);
  ASSERT_TRUE(plane.found);
  EXPECT_EQ(plane.support_count, 5u);
  EXPECT_FALSE(plane.other_surfaces);
  EXPECT_LT(AngleDeg(plane.normal, n), 0.01f);
  EXPECT_NEAR(plane.point.y, 0.0f, 1e-6f);
}

TEST(FootprintTest, HalfTheFootOverAStepDownRestsFlatOnTheStepEdge) {
  //   heel ray on the step, reference, ball and side rays beyond its edge:
  //
  //        H     C  B
  //        |     |  |
  //   =====|==+  |  |     step top y = 0.15, edge at x = 0
  //           |  |  |
  //           |  x  x     floor y = 0 (hits rejected: a step below the support)
  //   --------+--------
  //   A least-squares fit through all five hits would tilt the foot ~45 degrees into the riser;
  //   the support rule keeps it flat on the step top, the sole never below it.
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({-2.0f, -1.0f, -1.0f}, {0.0f, 0.15f, 1.0f});
  const std::vector<core::FootInput> feet = {
      Foot({0.03f, 0.15f + 0.08f + 0.01f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg))};  // faces +X
  const core::FootOutput foot =
      Solve(ground, FiveProbeAnkle(), Character(feet, {-0.2f, 0.15f, 0.0f})).feet[0];
  ASSERT_TRUE(foot.grounded);  // the reference ray hit the floor below
  EXPECT_NEAR(foot.ground_point.y, 0.15f, 1e-4f);
  EXPECT_LT(AngleDeg(FootUp(foot), core::kUp), 0.01f);
  EXPECT_NEAR(AnkleSole(foot).y, 0.15f, 1e-4f);
  EXPECT_FLOAT_EQ(foot.position_weight, 1.0f);
}

TEST(FootprintTest, TheBallOverAStepUpLiftsTheFootOntoTheStepInsteadOfSinkingTheToes) {
  //                 B
  //                 |
  //           +=====|====   step top y = 0.12, edge at x = 0
  //   H    C  |     |
  //   |    |  |
  //   x----x--+----------   floor y = 0
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({0.0f, -1.0f, -1.0f}, {2.0f, 0.12f, 1.0f});
  const std::vector<core::FootInput> feet = {
      Foot({-0.04f, 0.08f + 0.05f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg))};
  const core::FootOutput foot =
      Solve(ground, FiveProbeAnkle(), Character(feet, {-0.3f, 0.0f, 0.0f})).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_NEAR(foot.ground_point.y, 0.12f, 1e-4f);
  EXPECT_LT(AngleDeg(FootUp(foot), core::kUp), 0.01f);
  // The ball of the corrected foot is not inside the step.
  const glm::vec3 ball = AnkleSole(foot) + FootForward(foot) * 0.08f;
  EXPECT_GE(ball.y, 0.12f - 1e-4f);
}

TEST(FootprintTest, RoughGroundIsAveragedNotDecidedByOnePebble) {
  // Pebbles 2 cm under the heel ray and 1 cm under the ball ray (both below step_min_height_m):
  // one surface, fitted by least squares; the foot tilts a little and stays near the mean.
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddSphere({0.0f, -0.03f, -0.07f}, 0.05f);  // crest 0.02 under the heel (foot faces +Z)
  ground.AddSphere({0.0f, -0.04f, 0.08f}, 0.05f);   // crest 0.01 under the ball
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.1f, 0.0f}, YawPitchRoll(0.0f))};
  const core::FootOutput foot =
      Solve(ground, FiveProbeAnkle(), Character(feet, {0.0f, 0.0f, -0.2f})).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_GT(foot.ground_point.y, 0.0f);
  EXPECT_LT(foot.ground_point.y, 0.02f);
  EXPECT_LT(AngleDeg(FootUp(foot), core::kUp), 10.0f);
}

TEST(FootprintTest, AtALedgeTheRaysThatHitCarryTheFoot) {
  //   H  C  B
  //   |  |  |
  //   ======+    ledge y = 0 ends at x = 0.05; beyond it nothing within range
  //         |  B misses
  AnalyticGround ground;
  ground.AddFloor(0.0f, 0, RectXz{{-5.0f, -5.0f}, {0.05f, 5.0f}});
  const std::vector<core::FootInput> feet = {
      Foot({0.0f, 0.09f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg))};
  const core::FootOutput foot =
      Solve(ground, FiveProbeAnkle(), Character(feet, {-0.2f, 0.0f, 0.0f})).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_NEAR(foot.ground_point.y, 0.0f, 1e-5f);
  EXPECT_LT(AngleDeg(FootUp(foot), core::kUp), 0.01f);
}

TEST(FootprintTest, ThreeProbesFitATripod) {
  const float slope = 20.0f * kRadPerDeg;
  const glm::vec3 normal(0.0f, std::cos(slope), std::sin(slope));
  AnalyticGround ground;
  ground.AddPlane(glm::vec3(0.0f), normal);
  SolverSettings settings = FiveProbeAnkle();
  settings.probe_count = 3;
  const std::vector<core::FootInput> feet = {
      Foot({0.0f, 0.15f, 0.0f}, YawPitchRoll(30.0f * kRadPerDeg))};
  const core::FootOutput foot = Solve(ground, settings, Character(feet)).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_LT(AngleDeg(FootUp(foot), normal), 0.05f);
  EXPECT_LT(std::abs(glm::dot(AnkleSole(foot), normal)), 1e-4f);
}

TEST(FootprintTest, TiltIsClampedToTheMaxFootAngleWhileTheGroundNormalIsReported) {
  const float slope = 60.0f * kRadPerDeg;
  const glm::vec3 normal(std::sin(slope), std::cos(slope), 0.0f);
  AnalyticGround ground;
  ground.AddPlane(glm::vec3(0.0f), normal);
  SolverSettings settings = FiveProbeAnkle();
  settings.max_foot_angle_deg = 45.0f;
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.2f, 0.0f}, YawPitchRoll(0.0f))};
  const core::FootOutput foot = Solve(ground, settings, Character(feet)).feet[0];
  EXPECT_NEAR(AngleDeg(FootUp(foot), core::kUp), 45.0f, 0.01f);
  EXPECT_NEAR(AngleDeg(foot.ground_normal, normal), 0.0f, 0.05f);
  // Tilted toward the same downhill direction.
  EXPECT_GT(FootUp(foot).x, 0.0f);
  EXPECT_NEAR(FootUp(foot).z, 0.0f, 1e-5f);
}

}  // namespace
}  // namespace footfall::testing
