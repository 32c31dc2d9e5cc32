// Correct end to end on the embedded demo level (real Embree scene, real server): feet on the
// slopes match the analytic profile, the ground probe classifies flat, slopes and both stair
// flights, fake stairs put feet on the steps and the body on the ramp, the gap and the shelf are
// never taken for ground.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "server/level/demo_level.h"
#include "tests/service/test_server.h"

namespace footfall::testing {
namespace {

constexpr float kDegrees = 180.0f / 3.14159265f;
constexpr uint32_t kFeetMask = (1u << level::kGroundLayer) | (1u << level::kStepsLayer);
constexpr uint32_t kBodyMask = (1u << level::kGroundLayer) | (1u << level::kRampLayer);

void Set(pb::Vec3* v, float x, float y, float z) {
  v->set_x(x);
  v->set_y(y);
  v->set_z(z);
}

// A character walking +X at 1.4 m/s whose root stands on `ground_y_m` at (x, z); two planted
// feet beside it, ankles `foot_height` above that ground, toes 12 cm ahead.
pb::CharacterPose Walker(float x, float z, float ground_y_m) {
  pb::CharacterPose c;
  c.set_character_id(1);
  Set(c.mutable_root_position(), x, ground_y_m, z);
  // Facing +X: a quarter turn about +Y takes the foot's +Z forward to world +X.
  c.mutable_root_rotation()->set_y(std::sqrt(0.5f));
  c.mutable_root_rotation()->set_w(std::sqrt(0.5f));
  Set(c.mutable_root_velocity(), 1.4f, 0, 0);
  for (float side : {-0.1f, 0.1f}) {
    pb::FootPose* foot = c.add_feet();
    Set(foot->mutable_ankle_position(), x, ground_y_m + 0.1f, z + side);
    *foot->mutable_ankle_rotation() = c.root_rotation();
    Set(foot->mutable_toe_position(), x + 0.12f, ground_y_m + 0.05f, z + side);
    foot->set_contact_weight(1.0f);
  }
  return c;
}

class DemoLevelCorrectTest : public ServerTest {
 protected:
  pb::CharacterCorrection Solve(const pb::CharacterPose& character,
                                const pb::SolverSettings& settings = {}) {
    pb::PoseFrame frame;
    frame.set_level_id("demo");
    *frame.mutable_settings() = settings;
    *frame.add_characters() = character;
    pb::CorrectionFrame answer;
    grpc::Status status = Correct(frame, &answer);
    EXPECT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(answer.characters_size(), 1);
    return answer.characters_size() == 1 ? answer.characters(0) : pb::CharacterCorrection();
  }
  const level::DemoLevelLayout& layout_ = level::DemoLayout();
};

TEST_F(DemoLevelCorrectTest, FeetOnBothSlopesMeetTheAnalyticSurface) {
  for (const level::DemoSlope* slope : {&layout_.slope10, &layout_.slope25}) {
    const float x = 0.5f * (slope->up_begin_x_m + slope->up_end_x_m);
    for (pb::Algorithm algorithm : {pb::ALGORITHM_ANKLE, pb::ALGORITHM_TOES}) {
      pb::SolverSettings settings;
      settings.set_algorithm(algorithm);
      pb::CharacterCorrection c =
          Solve(Walker(x, slope->lane.z_center_m, slope->HeightAt(x)), settings);
      ASSERT_EQ(c.feet_size(), 2);
      for (const pb::FootCorrection& foot : c.feet()) {
        ASSERT_TRUE(foot.grounded());
        EXPECT_NEAR(foot.ground_point().y(), slope->HeightAt(foot.ground_point().x()), 2e-3);
        EXPECT_NEAR(std::acos(foot.ground_normal().y()) * kDegrees, slope->angle_deg, 0.5);
        // The foot's up (its local +Y) is the ground normal.
        const pb::Quat& q = foot.ik_rotation();
        const float up_y = 1.0f - 2.0f * (q.x() * q.x() + q.z() * q.z());
        EXPECT_NEAR(std::acos(std::clamp(up_y, -1.0f, 1.0f)) * kDegrees, slope->angle_deg, 0.5);
      }
    }
  }
}

TEST_F(DemoLevelCorrectTest, TheGroundProbeTellsFlatFromEachSlope) {
  pb::CharacterCorrection flat = Solve(Walker(8.0f, layout_.flat.z_center_m, 0.0f));
  EXPECT_TRUE(flat.ground().grounded());
  EXPECT_EQ(flat.ground().surface(), pb::SURFACE_CLASS_FLAT);
  EXPECT_NEAR(flat.ground().slope_deg(), 0.0f, 0.5f);
  EXPECT_FALSE(flat.ground().step_ahead());
  for (const level::DemoSlope* slope : {&layout_.slope10, &layout_.slope25}) {
    const float x = 0.5f * (slope->up_begin_x_m + slope->up_end_x_m);
    pb::CharacterCorrection c = Solve(Walker(x, slope->lane.z_center_m, slope->HeightAt(x)));
    EXPECT_EQ(c.ground().surface(), pb::SURFACE_CLASS_SLOPE) << slope->angle_deg;
    EXPECT_NEAR(c.ground().slope_deg(), slope->angle_deg, 1.0f);
    EXPECT_NEAR(c.ground().ground_height_m(), slope->HeightAt(x), 0.01f);
    EXPECT_FALSE(c.ground().step_climbable());  // walking up a slope is not a step
  }
}

TEST_F(DemoLevelCorrectTest, StepStairsAheadAreAClimbableStepAndStairs) {
  const level::DemoStairs& stairs = layout_.step_stairs;
  // Just before the first riser, walking at it.
  pb::CharacterCorrection c =
      Solve(Walker(stairs.first_riser_x_m - 0.15f, stairs.lane.z_center_m, 0.0f));
  EXPECT_TRUE(c.ground().step_ahead());
  EXPECT_TRUE(c.ground().step_climbable());
  EXPECT_NEAR(c.ground().step_height_m(), stairs.rise_m, 0.03f);
  EXPECT_EQ(c.ground().surface(), pb::SURFACE_CLASS_STAIRS);
  // In the middle of the flight, on a tread.
  const float x = stairs.first_riser_x_m + 4.5f * stairs.run_m;
  pb::CharacterCorrection mid = Solve(Walker(x, stairs.lane.z_center_m, stairs.TreadHeightAt(x)));
  EXPECT_EQ(mid.ground().surface(), pb::SURFACE_CLASS_STAIRS);
  for (const pb::FootCorrection& foot : mid.feet()) {
    EXPECT_TRUE(foot.grounded());
    EXPECT_GE(foot.ground_point().y(), stairs.TreadHeightAt(x) - 1e-3f);
  }
}

TEST_F(DemoLevelCorrectTest, FakeStairsPutTheFeetOnTheStepsAndTheBodyOnTheRamp) {
  const level::DemoStairs& stairs = layout_.fake_stairs;
  pb::SolverSettings settings;
  settings.set_ik_layer_mask(kFeetMask);
  settings.set_body_layer_mask(kBodyMask);
  const float x = stairs.first_riser_x_m + 4.4f * stairs.run_m;  // on a tread, mid-flight
  pb::CharacterCorrection c =
      Solve(Walker(x, stairs.lane.z_center_m, stairs.RampHeightAt(x)), settings);
  ASSERT_EQ(c.feet_size(), 2);
  for (const pb::FootCorrection& foot : c.feet()) {
    ASSERT_TRUE(foot.grounded());
    EXPECT_EQ(foot.ground_layer(), level::kStepsLayer);
    EXPECT_NEAR(foot.ground_point().y(), stairs.TreadHeightAt(foot.ground_point().x()), 2e-3);
  }
  EXPECT_EQ(c.ground().ground_layer(), level::kRampLayer);
  EXPECT_NEAR(c.ground().ground_height_m(), stairs.RampHeightAt(x), 0.01f);
  EXPECT_EQ(c.ground().surface(), pb::SURFACE_CLASS_STAIRS);
}

TEST_F(DemoLevelCorrectTest, AFootOverTheGapIsNotPulledIntoIt) {
  const level::DemoGap& gap = layout_.gap;
  const float x = 0.5f * (gap.gap_begin_x_m + gap.gap_end_x_m);
  pb::CharacterCorrection c = Solve(Walker(x, gap.lane.z_center_m, 0.0f));
  for (const pb::FootCorrection& foot : c.feet()) {
    EXPECT_FALSE(foot.grounded());
    EXPECT_EQ(foot.position_weight(), 0.0f);
  }
}

TEST_F(DemoLevelCorrectTest, AFootUnderTheShelfStandsOnTheFloorNotOnTheShelf) {
  const level::DemoSlab& shelf = layout_.ceiling.shelf;
  const float x = 0.5f * (shelf.begin_x_m + shelf.end_x_m);
  const float z = 0.5f * (shelf.min_z_m + shelf.max_z_m);
  pb::CharacterCorrection c = Solve(Walker(x, z, 0.0f));
  for (const pb::FootCorrection& foot : c.feet()) {
    ASSERT_TRUE(foot.grounded());
    EXPECT_NEAR(foot.ground_point().y(), 0.0f, 1e-3f);
    EXPECT_LT(foot.ik_position().y(), shelf.underside_y_m);
  }
}

}  // namespace
}  // namespace footfall::testing
