// Weights (seed III-D): the contact curve when given; derived from the animated foot's height and
// speed when not; tapered when the leg cannot reach.
#include <gtest/gtest.h>

#include <vector>

#include "server/core/contact.h"
#include "server/core/solver.h"
#include "tests/core/analytic_ground.h"
#include "tests/core/solver_test_util.h"

namespace footfall::testing {
namespace {

using core::SolverSettings;

SolverSettings AnkleSettings() {
  SolverSettings settings;
  settings.algorithm = core::Algorithm::kAnkle;
  settings.probe_count = 1;
  return settings;
}

TEST(WeightsTest, TheGivenContactCurveIsTheWeight) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  for (float contact : {0.0f, 0.3f, 1.0f}) {
    const std::vector<core::FootInput> feet = {FootAbove(ground, 0.1f, 0, 0, 0.0f, contact)};
    const core::FootOutput foot = Solve(ground, AnkleSettings(), Character(feet)).feet[0];
    EXPECT_FLOAT_EQ(foot.position_weight, contact);
    EXPECT_FLOAT_EQ(foot.rotation_weight, contact);
    EXPECT_FLOAT_EQ(foot.contact_weight, contact);
  }
}

TEST(WeightsTest, WithoutACurveContactFollowsTheSoleHeightSmoothly) {
  // Full contact up to contact_height_m (0.03), none from contact_release_height_m (0.05),
  // smoothstep between: 0.5 in the middle. (The flat foot's heel, ball and front hover alike.)
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  for (const auto& [hover, expected] : std::vector<std::pair<float, float>>{{-0.05f, 1.0f},
                                                                            {0.02f, 1.0f},
                                                                            {0.03f, 1.0f},
                                                                            {0.04f, 0.5f},
                                                                            {0.05f, 0.0f},
                                                                            {0.3f, 0.0f}}) {
    const std::vector<core::FootInput> feet = {
        FootAbove(ground, 0.1f, 0, 0, hover, /*contact=*/std::nullopt)};
    const core::FootOutput foot = Solve(ground, AnkleSettings(), Character(feet)).feet[0];
    EXPECT_NEAR(foot.contact_weight, expected, 1e-5f) << hover;
    EXPECT_NEAR(foot.position_weight, expected, 1e-5f) << hover;
  }
}

TEST(WeightsTest, OnAStreamContactAlsoFollowsTheAnimatedFootSpeed) {
  // A foot on the ground moving at a steady speed (second frame: speed known). Full contact up
  // to contact_speed_mps (0.2), none from contact_release_speed_mps (0.4).
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  SolverSettings settings = AnkleSettings();
  settings.smoothing_hz = 0.0f;  // read the contact itself
  settings.foot_lock = false;
  for (const auto& [speed, expected] : std::vector<std::pair<float, float>>{
           {0.0f, 1.0f}, {0.15f, 1.0f}, {0.3f, 0.5f}, {0.4f, 0.0f}, {3.0f, 0.0f}}) {
    core::CharacterState state;
    const float dt = 1.0f / 60.0f;
    // The first frame has no speed (contact by height: planted); a planted foot's contact is
    // held through a dip shorter than kMaxContactGap_s (one 60 Hz frame), so the speed's verdict
    // shows from the third frame on.
    for (int frame = 0; frame < 3; ++frame) {
      const float x = speed * dt * static_cast<float>(frame);
      const std::vector<core::FootInput> feet = {
          FootAbove(ground, x, 0, 0, 0.0f, /*contact=*/std::nullopt)};
      const core::FootOutput foot =
          Solve(ground, settings, Character(feet, {}, {}, frame * dt), &state).feet[0];
      if (frame == 2) {
        EXPECT_NEAR(foot.contact_weight, expected, 1e-3f) << speed;
      }
    }
  }
}

TEST(WeightsTest, ContactCountsTheAnimationsFloorAndTheRootsClimb) {
  // The root stands on a 0.3 m platform that ends at x = 0; the foot, ahead of it over the floor
  // 0.3 m below, is where the animation puts it: on its own floor, the root's height. Derived
  // contact is full (the foot is brought down onto the lower ground) ...
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({-2.0f, -1.0f, -1.0f}, {0.0f, 0.3f, 1.0f});
  SolverSettings settings = AnkleSettings();
  const std::vector<core::FootInput> over_tread = {
      Foot({0.4f, 0.3f + 0.08f, 0.0f}, YawPitchRoll(0.0f), std::nullopt)};
  const core::FootOutput down =
      Solve(ground, settings, Character(over_tread, {-0.3f, 0.3f, 0.0f})).feet[0];
  EXPECT_EQ(down.contact_weight, 1.0f);
  EXPECT_NEAR(down.ik_position.y, 0.08f, 1e-4f);
  // ... but not when the root itself is 0.3 m over the ground under it (a jump).
  const core::FootOutput jump =
      Solve(ground, settings, Character(over_tread, {0.3f, 0.3f, 0.0f})).feet[0];
  EXPECT_EQ(jump.contact_weight, 0.0f);

  // On a stream, a planted foot the character controller carries up at the root's 1 m/s (a
  // climb) stays in contact: the speed is measured against the root's vertical velocity.
  ground = AnalyticGround();
  ground.AddFloor(0.0f);
  settings.smoothing_hz = 0.0f;
  settings.foot_lock = false;
  core::CharacterState state;
  const float dt = 1.0f / 60.0f;
  for (int frame = 0; frame < 2; ++frame) {
    const float rise = 1.0f * dt * static_cast<float>(frame);
    const std::vector<core::FootInput> feet = {
        FootAbove(ground, 0.1f, 0, 0, rise, /*contact=*/std::nullopt)};
    const core::FootOutput foot =
        Solve(ground, settings, Character(feet, {0.0f, rise, 0.0f}, {0.0f, 1.0f, 0.0f}, frame * dt),
              &state)
            .feet[0];
    // (The first frame has no history: the root's vertical speed stands in, test below.)
    if (frame == 1) {
      EXPECT_EQ(foot.contact_weight, 1.0f);
    }
  }
}

TEST(WeightsTest, OneShotTheRootsVerticalSpeedStandsInForTheFootSpeed) {
  // No history: a character falling at 3 m/s gets no derived contact even with its feet 2 cm
  // above the ground; one walking at 1.4 m/s keeps full contact (its planted foot is still).
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  const std::vector<core::FootInput> feet = {
      FootAbove(ground, 0.1f, 0, 0, 0.02f, /*contact=*/std::nullopt)};
  EXPECT_EQ(Solve(ground, AnkleSettings(), Character(feet, {}, {0.0f, -3.0f, 0.0f}))
                .feet[0]
                .contact_weight,
            0.0f);
  EXPECT_EQ(Solve(ground, AnkleSettings(), Character(feet, {}, {1.4f, 0.0f, 0.0f}))
                .feet[0]
                .contact_weight,
            1.0f);
}

TEST(WeightsTest, ATargetTheLegCannotReachFadesOutInsteadOfOverStretching) {
  //   root (hip estimated 0.95 above it)
  //   o
  //   ====+      floor y = 0 ends at x = 0.1
  //       |  a   foot over a pit of depth D: 0.05 is reachable (within the slack),
  //       |      0.3 is not without the pelvis (weight 0), and is with it (offset 0.3 < 0.35)
  //       +===   y = -D
  for (const auto& [depth, pelvis, expected] : std::vector<std::tuple<float, bool, float>>{
           {0.05f, false, 1.0f}, {0.3f, false, 0.0f}, {0.3f, true, 1.0f}}) {
    AnalyticGround ground;
    ground.AddFloor(0.0f, 0, RectXz{{-5.0f, -5.0f}, {0.1f, 5.0f}});
    ground.AddFloor(-depth);
    SolverSettings settings = AnkleSettings();
    settings.pelvis = pelvis;
    const std::vector<core::FootInput> feet = {Foot({0.15f, 0.08f, 0.0f}, YawPitchRoll(0.0f))};
    const core::CharacterOutput out = Solve(ground, settings, Character(feet));
    ASSERT_TRUE(out.feet[0].grounded);
    EXPECT_NEAR(out.feet[0].position_weight, expected, 1e-4f) << depth << " " << pelvis;
  }
}

TEST(WeightsTest, TheReachTaperIsSmooth) {
  SolverSettings settings;
  const glm::vec3 hip(0.0f, 0.95f, 0.0f);
  const glm::vec3 animated(0.0f, 0.08f, 0.0f);
  float previous = 1.0f;
  for (int mm = 0; mm <= 400; mm += 5) {
    const float w =
        core::ReachWeight(hip, animated - glm::vec3(0, mm * 1e-3f, 0), animated, settings);
    EXPECT_LE(w, previous + 1e-6f);
    EXPECT_LE(previous - w, 0.1f) << mm;  // no step larger than 0.1 per 5 mm
    previous = w;
  }
  EXPECT_EQ(previous, 0.0f);
}

}  // namespace
}  // namespace footfall::testing
