// The root / step probe (seed II-C) and layers (seed IV-A): ground under the capsule, the surface
// class, and the climbable step ahead with the seed's yo-yo guard.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "server/core/solver.h"
#include "tests/core/analytic_ground.h"
#include "tests/core/solver_test_util.h"

namespace footfall::testing {
namespace {

using core::SolverSettings;
using core::SurfaceClass;

// Stairs rising toward +X: riser 0.18 m, tread 0.28 m; floor y = 0 before x = 0; step k covers
// x in [0.28 k, 0.28 (k + 1)) with its tread at 0.18 (k + 1).
constexpr float kRiser = 0.18f;
constexpr float kTread = 0.28f;
constexpr uint32_t kStepsLayer = 1;
constexpr uint32_t kRampLayer = 2;

float TreadHeight(float x) { return x < 0.0f ? 0.0f : kRiser * (std::floor(x / kTread) + 1.0f); }
// The fake-stairs ramp runs along the nosings: y = 0.18 + (0.18 / 0.28) x.
float RampHeight(float x) { return kRiser + (kRiser / kTread) * x; }

void AddSteps(AnalyticGround& ground, uint32_t layer) {
  ground.AddFloor(0.0f, layer);
  for (int k = 0; k < 12; ++k) {
    ground.AddBox({kTread * static_cast<float>(k), -1.0f, -3.0f},
                  {20.0f, kRiser * static_cast<float>(k + 1), 3.0f}, layer);
  }
}

//   Fake stairs (seed IV-A): the steps on one layer for the feet, a ramp through their nosings
//   on another for the body.
//                  _/
//               _/|
//            _/|__|      ramp (body layer)
//         _/|__|         steps (foot layer)
//      _/|__|
AnalyticGround FakeStairs() {
  AnalyticGround ground;
  AddSteps(ground, kStepsLayer);
  const float angle = std::atan(kRiser / kTread);
  ground.AddPlane({0.0f, kRiser, 0.0f}, {-std::sin(angle), std::cos(angle), 0.0f}, kRampLayer,
                  RectXz{{-kTread, -3.0f}, {20.0f, 3.0f}});
  ground.AddFloor(0.0f, kRampLayer, RectXz{{-5.0f, -3.0f}, {-kTread, 3.0f}});
  return ground;
}

SolverSettings FakeStairsSettings(uint32_t probes) {
  SolverSettings settings;
  settings.ik_layer_mask = 1u << kStepsLayer;
  settings.body_layer_mask = 1u << kRampLayer;
  settings.probe_count = probes;
  return settings;
}

core::CharacterOutput ProbeAt(const AnalyticGround& ground, const SolverSettings& settings,
                              const glm::vec3& root, const glm::vec3& velocity,
                              const std::vector<core::FootInput>& feet = {}) {
  core::CharacterInput input = Character(feet, root, velocity);
  input.root_rotation = YawPitchRoll(90.0f * kRadPerDeg);  // facing +X
  return Solve(ground, settings, input);
}

class ProbeCountTest : public ::testing::TestWithParam<uint32_t> {
 protected:
  SolverSettings Settings() const {
    SolverSettings settings;
    settings.probe_count = GetParam();
    return settings;
  }
};

TEST_P(ProbeCountTest, AFlatFloorIsFlat) {
  AnalyticGround ground;
  ground.AddFloor(0.25f, 3);
  const core::GroundProbe probe =
      ProbeAt(ground, Settings(), {1.0f, 0.25f, 2.0f}, {1.0f, 0.0f, 0.0f}).ground;
  EXPECT_TRUE(probe.grounded);
  EXPECT_NEAR(probe.ground_height_m, 0.25f, 1e-5f);
  EXPECT_EQ(probe.ground_layer, 3u);
  EXPECT_EQ(probe.surface, SurfaceClass::kFlat);
  EXPECT_NEAR(probe.slope_deg, 0.0f, 0.01f);
  EXPECT_FALSE(probe.step_ahead);
}

TEST_P(ProbeCountTest, SlopesAreSlopesWithTheirAngleAndWalkingUpThemIsNoStep) {
  for (float slope_deg : {6.0f, 10.0f, 30.0f, 40.0f}) {
    const float slope = slope_deg * kRadPerDeg;
    AnalyticGround ground;
    ground.AddPlane(glm::vec3(0.0f), {-std::sin(slope), std::cos(slope), 0.0f});  // up to +X
    const core::GroundProbe probe =
        ProbeAt(ground, Settings(), glm::vec3(0.0f), {1.4f, 0.0f, 0.0f}).ground;
    EXPECT_TRUE(probe.grounded);
    EXPECT_EQ(probe.surface, SurfaceClass::kSlope) << slope_deg;
    EXPECT_NEAR(probe.slope_deg, slope_deg, 0.05f);
    EXPECT_FALSE(probe.step_ahead) << slope_deg;  // rise measured from the slope's own plane
    EXPECT_NEAR(probe.step_height_m, 0.0f, 1e-4f);
  }
}

TEST_P(ProbeCountTest, AStepAheadIsClimbableBetweenTheMinAndMaxHeights) {
  //   capsule -> v = 1.4 m/s, looks max(0.3, 1.4 * 0.25) = 0.35 m ahead
  //      |      +=====  rise (the rays start 0.5 m above the root: taller walls are not seen)
  //   ===o======+
  for (const auto& [rise, step_ahead, climbable] :
       std::vector<std::tuple<float, bool, bool>>{{0.03f, false, false},  // yo-yo guard
                                                  {0.20f, true, true},
                                                  {0.44f, true, true},
                                                  {0.48f, true, false}}) {  // a wall
    AnalyticGround ground;
    ground.AddFloor(0.0f);
    ground.AddBox({0.2f, -1.0f, -2.0f}, {3.0f, rise, 2.0f});
    const core::GroundProbe probe =
        ProbeAt(ground, Settings(), glm::vec3(0.0f), {1.4f, 0.0f, 0.0f}).ground;
    EXPECT_EQ(probe.step_ahead, step_ahead) << rise;
    EXPECT_EQ(probe.step_climbable, climbable) << rise;
    EXPECT_NEAR(probe.step_height_m, rise, 1e-4f);
    if (climbable) {
      EXPECT_EQ(probe.surface, SurfaceClass::kStairs);
    }
  }
}

TEST_P(ProbeCountTest, TheLookAheadGrowsWithSpeedAndStandingStillHasNone) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({0.8f, -1.0f, -2.0f}, {3.0f, 0.2f, 2.0f});  // a step 0.8 m ahead
  EXPECT_FALSE(ProbeAt(ground, Settings(), glm::vec3(0.0f), {0.5f, 0, 0}).ground.step_ahead);
  EXPECT_TRUE(ProbeAt(ground, Settings(), glm::vec3(0.0f), {4.0f, 0, 0}).ground.step_ahead);
  EXPECT_FALSE(ProbeAt(ground, Settings(), glm::vec3(0.0f), glm::vec3(0.0f)).ground.step_ahead);
}

TEST_P(ProbeCountTest, RealStairsOnOneLayerAreStairsWithAClimbableRiserAhead) {
  AnalyticGround ground;
  AddSteps(ground, 0);
  const glm::vec3 root(0.7f, TreadHeight(0.7f), 0.0f);
  const core::GroundProbe up = ProbeAt(ground, Settings(), root, {1.4f, 0.0f, 0.0f}).ground;
  EXPECT_EQ(up.surface, SurfaceClass::kStairs);
  EXPECT_NEAR(up.ground_height_m, TreadHeight(0.7f), 1e-5f);
  EXPECT_TRUE(up.step_climbable);
  EXPECT_NEAR(up.step_height_m, kRiser, 1e-4f);
  const core::GroundProbe down = ProbeAt(ground, Settings(), root, {-1.4f, 0.0f, 0.0f}).ground;
  EXPECT_FALSE(down.step_ahead);
  EXPECT_NEAR(down.step_height_m, -kRiser, 1e-4f);
  if (GetParam() > 1) {
    // Five rays across the flight see the treads at three heights: risers, and the incline.
    EXPECT_EQ(down.surface, SurfaceClass::kStairs);
    EXPECT_GT(up.slope_deg, 20.0f);
  }
}

TEST_P(ProbeCountTest, FakeStairsPutTheBodyOnTheRampAndTheFeetOnTheSteps) {
  const AnalyticGround ground = FakeStairs();
  const SolverSettings settings = FakeStairsSettings(GetParam());
  const float x = 0.7f;  // on step 2 (tread 0.54), the ramp 0.63 above
  const glm::vec3 root(x, RampHeight(x), 0.0f);
  // The animation rides on the capsule: its feet are at the ramp's height. Their toe bases (the
  // toes algorithm's reference) are at the middle of treads 2 and 3; the heel rays (around the
  // ankle) reach back over the tread below, which the support rule leaves out (it is lower).
  const float toe = kToeLocal.z;
  const std::vector<core::FootInput> feet = {
      Foot({0.70f - toe, RampHeight(0.70f - toe) + 0.08f, 0.1f}, YawPitchRoll(90.0f * kRadPerDeg)),
      Foot({0.98f - toe, RampHeight(0.98f - toe) + 0.08f, -0.1f},
           YawPitchRoll(90.0f * kRadPerDeg))};
  const core::CharacterOutput out = ProbeAt(ground, settings, root, {1.4f, 0.0f, 0.0f}, feet);
  // Body: the ramp, smooth, no step ahead.
  EXPECT_NEAR(out.ground.ground_height_m, RampHeight(x), 1e-4f);
  EXPECT_EQ(out.ground.ground_layer, kRampLayer);
  EXPECT_NEAR(out.ground.slope_deg, std::atan(kRiser / kTread) / kRadPerDeg, 0.05f);
  EXPECT_FALSE(out.ground.step_ahead);
  // Still recognized as stairs: the foot layers show what the body layers do not.
  EXPECT_EQ(out.ground.surface, SurfaceClass::kStairs);
  // Feet: on the treads.
  for (const core::FootOutput& foot : out.feet) {
    ASSERT_TRUE(foot.grounded);
    EXPECT_EQ(foot.ground_layer, kStepsLayer);
    EXPECT_NEAR(foot.ground_point.y, TreadHeight(foot.ground_point.x), 1e-4f);
    EXPECT_LT(AngleDeg(foot.ground_normal, core::kUp), 0.01f);
  }
}

INSTANTIATE_TEST_SUITE_P(OneThreeAndFiveProbes, ProbeCountTest, ::testing::Values(1u, 3u, 5u));

TEST(GroundProbeTest, WithoutGroundTheSurfaceIsNone) {
  AnalyticGround ground;
  ground.AddFloor(-5.0f);  // out of range
  const core::GroundProbe probe =
      ProbeAt(ground, SolverSettings{}, glm::vec3(0.0f), glm::vec3(1.0f, 0, 0)).ground;
  EXPECT_FALSE(probe.grounded);
  EXPECT_EQ(probe.surface, SurfaceClass::kNone);
}

TEST(GroundProbeTest, TheSameStairsSeenOnlyThroughTheRampLayerAreASlope) {
  // Both masks on the ramp: nothing shows the steps, so it is a slope (the layers matter).
  const AnalyticGround ground = FakeStairs();
  SolverSettings settings = FakeStairsSettings(5);
  settings.ik_layer_mask = settings.body_layer_mask;
  const core::GroundProbe probe =
      ProbeAt(ground, settings, {0.7f, RampHeight(0.7f), 0.0f}, {1.4f, 0, 0}).ground;
  EXPECT_EQ(probe.surface, SurfaceClass::kSlope);
}

}  // namespace
}  // namespace footfall::testing
