// The seed's two algorithms (III-B ankle, III-C toes): the sole, not the ankle, touches the
// ground; the foot's up is the ground normal; its heading is the animation's.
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

// Signed distance of `p` from the plane through the origin with unit normal `n`.
float PlaneDistance(const glm::vec3& n, const glm::vec3& p) { return glm::dot(n, p); }

struct PlaneSweepResult {
  float worst_ankle_sole_mm = 0.0f;
  float worst_toe_sole_mm = 0.0f;
  float worst_up_deg = 0.0f;
  float worst_yaw_deg = 0.0f;
  float worst_weight = 0.0f;
  int cases = 0;
};

// Planes from 0 to 45 degrees (step 5), the foot at every heading (step 30) relative to the
// downhill direction, animated with a 10 degree toes-up pitch and -5 degree roll that the solver
// must flatten away (a toes-down pitch is a heel lift the toes algorithm keeps: HeelLift test),
// hovering 2 cm above the plane; contact curve 0.8.
PlaneSweepResult SweepPlanes(Algorithm algorithm, uint32_t probe_count) {
  PlaneSweepResult result;
  SolverSettings settings;
  settings.algorithm = algorithm;
  settings.probe_count = probe_count;
  for (int slope_deg = 0; slope_deg <= 45; slope_deg += 5) {
    const float slope = static_cast<float>(slope_deg) * kRadPerDeg;
    const glm::vec3 normal(std::sin(slope), std::cos(slope), 0.0f);  // descends toward +X
    AnalyticGround ground;
    ground.AddPlane(glm::vec3(0.0f), normal);
    for (int heading_deg = 0; heading_deg < 360; heading_deg += 30) {
      const float heading = static_cast<float>(heading_deg) * kRadPerDeg;
      const glm::quat animated = YawPitchRoll(heading, -10.0f * kRadPerDeg, -5.0f * kRadPerDeg);
      const float x = 0.1f, z = 0.05f;
      const glm::vec3 ankle(x, ground.HeightAt(x, z) + 0.08f + 0.02f, z);
      const std::vector<core::FootInput> feet = {Foot(ankle, animated, 0.8f)};
      const core::CharacterOutput out =
          Solve(ground, settings, Character(feet, {0.0f, ground.HeightAt(0, 0), 0.0f}));
      const core::FootOutput& foot = out.feet[0];
      EXPECT_TRUE(foot.grounded);
      result.worst_ankle_sole_mm = std::max(
          result.worst_ankle_sole_mm, 1000.0f * std::abs(PlaneDistance(normal, AnkleSole(foot))));
      if (algorithm == Algorithm::kToes) {
        result.worst_toe_sole_mm = std::max(
            result.worst_toe_sole_mm, 1000.0f * std::abs(PlaneDistance(normal, ToeSole(foot))));
      }
      result.worst_up_deg = std::max(result.worst_up_deg, AngleDeg(FootUp(foot), normal));
      result.worst_yaw_deg =
          std::max(result.worst_yaw_deg,
                   AngleDiffDeg(HeadingDeg(FootForward(foot)), static_cast<float>(heading_deg)));
      result.worst_weight = std::max({result.worst_weight, std::abs(foot.position_weight - 0.8f),
                                      std::abs(foot.rotation_weight - 0.8f)});
      ++result.cases;
    }
  }
  return result;
}

class PlaneSweepTest : public ::testing::TestWithParam<std::tuple<Algorithm, uint32_t>> {};

TEST_P(PlaneSweepTest, SoleLiesOnThePlaneUpIsTheNormalYawAndWeightArePreserved) {
  const auto [algorithm, probes] = GetParam();
  const PlaneSweepResult r = SweepPlanes(algorithm, probes);
  EXPECT_EQ(r.cases, 10 * 12);
  EXPECT_LT(r.worst_ankle_sole_mm, 2.0f);
  if (algorithm == Algorithm::kToes) {
    EXPECT_LT(r.worst_toe_sole_mm, 2.0f);
  }
  EXPECT_LT(r.worst_up_deg, 0.5f);
  EXPECT_LT(r.worst_yaw_deg, 0.5f);
  EXPECT_LT(r.worst_weight, 1e-6f);
  RecordProperty("worst_ankle_sole_mm", std::to_string(r.worst_ankle_sole_mm));
  std::printf("  measured: ankle sole %.4f mm, toe sole %.4f mm, up %.4f deg, yaw %.4f deg\n",
              r.worst_ankle_sole_mm, r.worst_toe_sole_mm, r.worst_up_deg, r.worst_yaw_deg);
}

INSTANTIATE_TEST_SUITE_P(BothAlgorithmsOneAndFiveProbes, PlaneSweepTest,
                         ::testing::Combine(::testing::Values(Algorithm::kAnkle, Algorithm::kToes),
                                            ::testing::Values(1u, 5u)));

TEST(FootAlgorithmsTest, AnkleAlgorithmRaisesTheHitAlongTheNormalByTheFootHeight) {
  // On a 30 degree slope the ankle sits foot_height_m from the ground along the normal, not
  // straight above the hit: the sole, not the ankle, touches the slope.
  const float slope = 30.0f * kRadPerDeg;
  const glm::vec3 normal(std::sin(slope), std::cos(slope), 0.0f);
  AnalyticGround ground;
  ground.AddPlane(glm::vec3(0.0f), normal);
  SolverSettings settings;
  settings.algorithm = Algorithm::kAnkle;
  settings.probe_count = 1;
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.3f, 0.0f}, YawPitchRoll(0.0f))};
  const core::FootOutput foot = Solve(ground, settings, Character(feet)).feet[0];
  EXPECT_NEAR(glm::distance(foot.ground_point, glm::vec3(0.0f)), 0.0f, 1e-5f);  // under the ankle
  const glm::vec3 expected = normal * 0.08f;
  EXPECT_NEAR(glm::distance(foot.ik_position, expected), 0.0f, 1e-5f);
  EXPECT_NEAR(AngleDeg(foot.ground_normal, normal), 0.0f, 0.01f);
}

TEST(FootAlgorithmsTest, ToesWithoutAToePositionFallsBackToTheAnkleAlgorithm) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  SolverSettings settings;
  settings.algorithm = Algorithm::kToes;
  const std::vector<core::FootInput> feet = {
      Foot({0.0f, 0.2f, 0.0f}, YawPitchRoll(0.0f), 1.0f, /*with_toe=*/false)};
  const core::FootOutput foot = Solve(ground, settings, Character(feet)).feet[0];
  EXPECT_TRUE(foot.grounded);
  EXPECT_NEAR(foot.ik_position.y, 0.08f, 1e-5f);
  EXPECT_NEAR(foot.ground_point.x, 0.0f, 1e-6f);  // cast under the ankle
}

TEST(FootAlgorithmsTest, AFootPointingStraightDownKeepsTheHeadingItsUpShows) {
  // Toes straight down (pitch +90): the forward has no horizontal part; the foot's up points
  // where the toes were heading (yaw 60 degrees).
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  SolverSettings settings;
  settings.algorithm = Algorithm::kAnkle;
  const std::vector<core::FootInput> feet = {
      Foot({0.0f, 0.1f, 0.0f}, YawPitchRoll(60.0f * kRadPerDeg, 90.0f * kRadPerDeg), 1.0f)};
  const core::FootOutput foot = Solve(ground, settings, Character(feet)).feet[0];
  EXPECT_LT(AngleDiffDeg(HeadingDeg(FootForward(foot)), 60.0f), 0.5f);
  EXPECT_LT(AngleDeg(FootUp(foot), core::kUp), 0.01f);
}

TEST(FootAlgorithmsTest, ToesKeepsTheAnimatedHeelLiftAndRollsOverTheSoleFront) {
  // Toe-off: the animation lifts the heel 25 degrees, its toe base's sole 1 cm over the floor.
  // The toes algorithm keeps the lift; the rigid sole rolls over its front end (the ball probe,
  // 0.13 m ahead of the ankle, here under the toe base), which stays on the floor where the
  // flat foot would put it. The ankle algorithm, pivoting about the ankle, flattens the foot.
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  const glm::quat animated = YawPitchRoll(30.0f * kRadPerDeg, 25.0f * kRadPerDeg);
  const glm::vec3 toe(0.2f, 0.03f + 0.01f, 0.1f);
  const glm::vec3 ankle = toe - animated * kToeLocal;
  const std::vector<core::FootInput> feet = {Foot(ankle, animated, 1.0f)};
  SolverSettings settings;
  settings.algorithm = Algorithm::kToes;
  const core::FootOutput toes = Solve(ground, settings, Character(feet)).feet[0];
  EXPECT_LT(AngleDeg(FootUp(toes), animated * core::kUp), 0.1f);
  EXPECT_LT(AngleDeg(FootForward(toes), animated * core::kFootForwardLocal), 0.1f);
  const glm::vec3 front =
      toes.ik_position + toes.ik_rotation * glm::vec3(0.0f, -0.08f, settings.probe_ball_offset_m);
  EXPECT_NEAR(glm::distance(front, glm::vec3(toe.x, 0.0f, toe.z)), 0.0f, 1e-4f);
  const glm::vec3 heel = toes.ik_position + toes.ik_rotation * glm::vec3(0.0f, -0.08f, -0.05f);
  EXPECT_GT(heel.y, 0.05f);  // the heel stays up

  settings.algorithm = Algorithm::kAnkle;
  const core::FootOutput flat = Solve(ground, settings, Character(feet)).feet[0];
  EXPECT_LT(AngleDeg(FootUp(flat), core::kUp), 0.01f);
}

// The seed's observation (III-B, III-C), measured: the ankle algorithm fixes the heel and lets
// the middle of the foot pass into or float over curved ground; the toes algorithm keeps the
// middle of the sole on the ground. The measure is the mid-foot gap: the corrected toe-base
// sole point's height above (+) or inside (-) the ground under it.
float MidFootGapMm(const AnalyticGround& ground, const core::FootOutput& foot) {
  const glm::vec3 sole = ToeSole(foot);
  return 1000.0f * (sole.y - ground.HeightAt(sole.x, sole.z));
}

TEST(FootAlgorithmsTest, OnAConvexBumpToesKeepsTheMidFootOnTheGroundWhereAnklePlantsTheHeel) {
  //          toe base over the crest
  //             v
  //          .-'''-.            sphere r = 0.4, crest 0.1 above the floor at x = 0.13
  //   ______/   |   \______
  //        ^ankle on the flank: the ankle algorithm's sole is the tangent there, above the crest
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddSphere({0.13f, -0.3f, 0.0f}, 0.4f);
  const std::vector<core::FootInput> feet = {
      Foot({0.0f, 0.3f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg))};  // faces +X
  SolverSettings settings;
  settings.probe_count = 1;
  settings.algorithm = Algorithm::kAnkle;
  const float ankle_gap = MidFootGapMm(ground, Solve(ground, settings, Character(feet)).feet[0]);
  settings.algorithm = Algorithm::kToes;
  const float toes_gap = MidFootGapMm(ground, Solve(ground, settings, Character(feet)).feet[0]);
  std::printf("  mid-foot gap on the bump: ankle %.1f mm, toes %.2f mm\n", ankle_gap, toes_gap);
  EXPECT_LT(std::abs(toes_gap), 2.0f);
  // The sole tangent at the ankle (on the flank) lies above a convex bump: the mid-foot floats.
  EXPECT_GT(ankle_gap, 10.0f);
}

TEST(FootAlgorithmsTest, OnAStepEdgeToesPutsTheMidFootOnTheStepWhereAnkleSinksIntoIt) {
  //                 toe base
  //                    v
  //              +============   step top y = 0.15, edge at x = 0.06
  //   ankle      |
  //     v        |
  //   ===========+               floor y = 0
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({0.06f, -1.0f, -1.0f}, {2.0f, 0.15f, 1.0f});
  const std::vector<core::FootInput> feet = {
      Foot({0.0f, 0.3f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg))};  // faces +X
  SolverSettings settings;
  settings.probe_count = 1;
  settings.algorithm = Algorithm::kAnkle;
  const float ankle_gap = MidFootGapMm(ground, Solve(ground, settings, Character(feet)).feet[0]);
  settings.algorithm = Algorithm::kToes;
  const float toes_gap = MidFootGapMm(ground, Solve(ground, settings, Character(feet)).feet[0]);
  std::printf("  mid-foot gap on the step edge: ankle %.1f mm, toes %.2f mm\n", ankle_gap,
              toes_gap);
  EXPECT_LT(std::abs(toes_gap), 2.0f);
  EXPECT_NEAR(ankle_gap, -150.0f, 2.0f);  // the mid-foot is a whole riser inside the step
}

TEST(FootAlgorithmsTest, AllRaysOfACharacterAreCastInOneCall) {
  // Two feet x 5 probes + 5 capsule rays + 1 ray ahead: one CastRays call.
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  SolverSettings settings;
  settings.plant_prediction = false;
  const std::vector<core::FootInput> feet = {FootAbove(ground, 0.1f, 0, 0, 0.0f),
                                             FootAbove(ground, -0.1f, 0, 0, 0.0f)};
  ground.ResetCounters();
  Solve(ground, settings, Character(feet, glm::vec3(0.0f), {1.0f, 0.0f, 0.0f}));
  EXPECT_EQ(ground.calls(), 1);
  EXPECT_EQ(ground.rays_cast(), 2u * 5u + 5u + 1u);
}

TEST(FootAlgorithmsTest, AQuadrupedsFourFeetAreAllSolved) {
  // Four legs on a 25 degree slope, each with its own contact weight.
  const float slope = 25.0f * kRadPerDeg;
  const glm::vec3 normal(0.0f, std::cos(slope), std::sin(slope));
  AnalyticGround ground;
  ground.AddPlane(glm::vec3(0.0f), normal);
  const float contacts[4] = {1.0f, 0.9f, 0.6f, 0.3f};
  std::vector<core::FootInput> feet;
  for (int i = 0; i < 4; ++i) {
    const float x = i % 2 ? 0.15f : -0.15f;
    const float z = i < 2 ? 0.4f : -0.4f;  // front and hind legs
    feet.push_back(FootAbove(ground, x, z, 0.2f, 0.01f, contacts[i]));
  }
  SolverSettings settings;
  const core::CharacterOutput out = Solve(ground, settings, Character(feet));
  ASSERT_EQ(out.feet.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const core::FootOutput& foot = out.feet[i];
    EXPECT_TRUE(foot.grounded) << i;
    EXPECT_LT(std::abs(PlaneDistance(normal, AnkleSole(foot))), 2e-3f) << i;
    EXPECT_LT(AngleDeg(FootUp(foot), normal), 0.5f) << i;
    EXPECT_FLOAT_EQ(foot.position_weight, contacts[i]) << i;
  }
}

}  // namespace
}  // namespace footfall::testing
