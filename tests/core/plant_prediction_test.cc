// Plant prediction (seed IV-B, target matching): where a swinging foot will land.
#include <gtest/gtest.h>

#include <cmath>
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
  return settings;
}

// A swinging foot (contact 0.1) with its sole 0.1 m above flat ground at x = 0, the root moving
// +X at 1.4 m/s. One shot: t = 0.1 m / 0.5 m/s = 0.2 s, so the landing is 0.28 m ahead.
constexpr float kSpeed = 1.4f;

TEST(PlantPredictionTest, LandsOnTheSlopeAhead) {
  //                      _/  plant point on the slope
  //   foot ~~>         _/
  //   ===============+/      slope 20 degrees from x = 0.1
  const float slope = 20.0f * kRadPerDeg;
  AnalyticGround ground;
  ground.AddFloor(0.0f, 0, RectXz{{-5.0f, -5.0f}, {0.1f, 5.0f}});
  const glm::vec3 normal(-std::sin(slope), std::cos(slope), 0.0f);
  ground.AddPlane({0.1f, 0.0f, 0.0f}, normal, 0, RectXz{{0.1f, -5.0f}, {5.0f, 5.0f}});
  const std::vector<core::FootInput> feet = {
      Foot({0.0f, 0.18f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg), 0.1f)};
  const core::FootOutput foot =
      Solve(ground, Settings(), Character(feet, {-0.2f, 0.0f, 0.0f}, {kSpeed, 0.0f, 0.0f})).feet[0];
  ASSERT_TRUE(foot.plant_predicted);
  EXPECT_NEAR(foot.plant_time_s, 0.2f, 1e-5f);
  EXPECT_NEAR(foot.plant_point.x, kSpeed * 0.2f, 1e-5f);
  EXPECT_NEAR(foot.plant_point.y, ground.HeightAt(foot.plant_point.x, 0.0f), 1e-5f);
  EXPECT_GT(foot.plant_point.y, 0.05f);  // on the slope, above the floor level
  EXPECT_LT(AngleDeg(foot.plant_normal, normal), 0.01f);
}

TEST(PlantPredictionTest, LandsOnTheStepAhead) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({0.2f, -1.0f, -1.0f}, {2.0f, 0.15f, 1.0f});
  const std::vector<core::FootInput> feet = {
      Foot({0.0f, 0.18f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg), 0.1f)};
  const core::FootOutput foot =
      Solve(ground, Settings(), Character(feet, {-0.2f, 0.0f, 0.0f}, {kSpeed, 0.0f, 0.0f})).feet[0];
  ASSERT_TRUE(foot.plant_predicted);
  EXPECT_NEAR(foot.plant_point.y, 0.15f, 1e-5f);
  EXPECT_NEAR(foot.plant_point.x, 0.28f, 1e-5f);
}

TEST(PlantPredictionTest, OnAStreamTheFootsDescentSpeedSetsTheTime) {
  // The foot descends at 1 m/s: 0.1 m above the ground it lands in 0.1 s.
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  core::CharacterState state;
  const float dt = 1.0f / 60.0f;
  core::FootOutput foot;
  for (int frame = 0; frame < 2; ++frame) {
    const float y = 0.18f + (1 - frame) * dt * 1.0f;  // 0.1 m sole height on the second frame
    const std::vector<core::FootInput> feet = {
        Foot({0.0f, y, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg), 0.1f)};
    foot = Solve(ground, Settings(),
                 Character(feet, {-0.2f, 0.0f, 0.0f}, {kSpeed, 0.0f, 0.0f}, frame * dt), &state)
               .feet[0];
  }
  ASSERT_TRUE(foot.plant_predicted);
  EXPECT_NEAR(foot.plant_time_s, 0.1f, 1e-3f);
  EXPECT_NEAR(foot.plant_point.x, kSpeed * 0.1f, 2e-3f);
}

TEST(PlantPredictionTest, PlantedFeetAndTheSwitchPredictNothingAndCostNoSecondCall) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  const std::vector<core::FootInput> planted = {
      Foot({0.0f, 0.08f, 0.0f}, YawPitchRoll(0.0f), 1.0f)};
  ground.ResetCounters();
  EXPECT_FALSE(
      Solve(ground, Settings(), Character(planted, {}, {kSpeed, 0, 0})).feet[0].plant_predicted);
  EXPECT_EQ(ground.calls(), 1);

  SolverSettings off = Settings();
  off.plant_prediction = false;
  const std::vector<core::FootInput> swinging = {
      Foot({0.0f, 0.18f, 0.0f}, YawPitchRoll(0.0f), 0.1f)};
  EXPECT_FALSE(Solve(ground, off, Character(swinging, {}, {kSpeed, 0, 0})).feet[0].plant_predicted);

  ground.ResetCounters();
  EXPECT_TRUE(
      Solve(ground, Settings(), Character(swinging, {}, {kSpeed, 0, 0})).feet[0].plant_predicted);
  EXPECT_EQ(ground.calls(), 2);  // the plant rays need the feet's heights: a second batch
}

}  // namespace
}  // namespace footfall::testing
