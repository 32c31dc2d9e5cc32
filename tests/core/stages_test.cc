// Each stage of the solver (server/core/solver_stages.h) on its own, on analytic ground: what
// it must produce given the working set the stages before it leave. The whole solver's behaviour
// is tested in the other core tests; these pin each stage's contract so that one can be changed
// without reading the rest.
#include <gtest/gtest.h>

#include <cmath>
#include <glm/geometric.hpp>
#include <limits>
#include <tuple>
#include <vector>

#include "server/core/continuity.h"
#include "server/core/solver_stages.h"
#include "tests/core/analytic_ground.h"
#include "tests/core/solver_test_util.h"

namespace footfall::testing {
namespace {

using core::CharacterInput;
using core::CharacterOutput;
using core::CharacterState;
using core::FootInput;
using core::FootOutput;
using core::FootState;
using core::GroundHit;
using core::GroundRay;
using core::SolverSettings;
namespace stage = core::stage;

// CharacterInput.feet is a span: a test that keeps an input keeps its feet in a vector beside it.

constexpr float kTol_m = 1e-4f;

// A stream whose last frame was at `time_s` with `foot_count` feet, as the stages leave it.
CharacterState StreamAt(double time_s, size_t foot_count, const glm::vec3& root = glm::vec3(0)) {
  CharacterState state;
  core::ResetCharacterState(foot_count, &state);
  state.initialized = true;
  state.last_time_s = time_s;
  state.last_root_position = root;
  for (FootState& fs : state.feet) fs.initialized = true;
  return state;
}

// The stages up to the foot's goal for one foot on `ground` (no state), as SolveCharacter runs
// them: aim, cast, fit, contact, lock, goal.
struct OneFoot {
  stage::CharacterPlan plan;
  stage::FootWork w;
  FootOutput o;
};
OneFoot SolveToGoal(const AnalyticGround& ground, const SolverSettings& settings,
                    const CharacterInput& input, const stage::FrameClock& clock,
                    FootState* fs = nullptr) {
  OneFoot r;
  r.plan = stage::PlanCharacter(settings, input);
  std::vector<GroundRay> rays(r.plan.capacity);
  std::vector<float> max_y(r.plan.ray_count);
  std::vector<GroundHit> hits(r.plan.capacity);
  stage::AimFootRays(settings, r.plan, input.feet[0], &r.w, std::span(rays).first(r.plan.probes),
                     std::span(max_y).first(r.plan.probes));
  ground.CastRays(std::span(rays).first(r.plan.probes), std::span(hits).first(r.plan.probes));
  stage::FitFootprint(settings, r.plan, input.feet[0], std::span(hits).first(r.plan.probes), &r.w,
                      &r.o);
  stage::ReadFootHistory(clock, input, input.feet[0], fs, &r.w);
  stage::FootContact(settings, clock, input, input.feet[0], input.root_position.y, fs, &r.w);
  stage::LockFoot(settings, clock, fs, &r.w);
  stage::FootGoal(settings, input.feet[0], &r.w);
  return r;
}

TEST(BeginFrameStage, StatelessHasNoHistoryAndAStreamMeasuresItsStep) {
  SolverSettings settings;
  const std::vector<FootInput> feet = {Foot({0, 0.08f, 0}, YawPitchRoll(0))};
  const CharacterInput input = Character(feet, {}, {}, 1.0);
  const stage::FrameClock stateless = stage::BeginFrame(settings, input, nullptr);
  EXPECT_FALSE(stateless.stateful);
  EXPECT_FALSE(stateless.continuous);
  EXPECT_FALSE(stateless.smoothing);
  EXPECT_EQ(stateless.dt_s, 0.0f);

  CharacterState state = StreamAt(1.0 - 1.0 / 60.0, 1);
  const stage::FrameClock next = stage::BeginFrame(settings, input, &state);
  EXPECT_TRUE(next.continuous);
  EXPECT_NEAR(next.dt_s, 1.0f / 60.0f, 1e-6f);
  EXPECT_EQ(next.smoothing, settings.smoothing_hz > 0.0f);
}

TEST(BeginFrameStage, TimeGoingBackwardsOrAChangedFootCountResetsTheCharacter) {
  SolverSettings settings;
  const std::vector<FootInput> feet = {Foot({0, 0.08f, 0}, YawPitchRoll(0))};
  const CharacterInput input = Character(feet, {}, {}, 1.0);
  CharacterState back = StreamAt(2.0, 1);
  back.feet[0].locked = true;
  EXPECT_FALSE(stage::BeginFrame(settings, input, &back).continuous);
  EXPECT_FALSE(back.feet[0].locked);  // the lock went with the reset

  CharacterState two_feet = StreamAt(1.0 - 1.0 / 60.0, 2);
  stage::BeginFrame(settings, input, &two_feet);
  EXPECT_EQ(two_feet.feet.size(), 1u);
  EXPECT_FALSE(two_feet.feet[0].initialized);
}

TEST(PlanCharacterStage, LaysOutFeetBodyAheadPlantAndGatherRays) {
  SolverSettings settings;
  settings.probe_count = 5;
  settings.ik_layer_mask = 0b10;
  settings.body_layer_mask = 0b01;
  const FootInput foot = Foot({0, 0.08f, 0}, YawPitchRoll(0));
  const stage::CharacterPlan moving =
      stage::PlanCharacter(settings, Character({foot, foot}, {}, {1.0f, 0.0f, 0.0f}));
  EXPECT_EQ(moving.probes, 5u);
  EXPECT_EQ(moving.body_rays, 5u);
  EXPECT_TRUE(moving.ik_view);
  EXPECT_TRUE(moving.look_ahead);
  EXPECT_EQ(moving.body_base, 10u);
  EXPECT_EQ(moving.ik_view_base, 15u);
  EXPECT_EQ(moving.ahead_index, 20u);
  EXPECT_EQ(moving.ray_count, 21u);
  EXPECT_EQ(moving.plant_base, 21u);
  EXPECT_EQ(moving.gather_base, 23u);
  EXPECT_EQ(moving.capacity, 44u);

  settings.probe_count = 1;
  settings.ik_layer_mask = settings.body_layer_mask;
  const stage::CharacterPlan standing = stage::PlanCharacter(settings, Character({foot, foot}));
  EXPECT_FALSE(standing.look_ahead);  // no "ahead" without speed
  EXPECT_FALSE(standing.ik_view);
  EXPECT_EQ(standing.ray_count, 3u);  // two feet, one body ray
}

TEST(AimFootRaysStage, CastsDownUnderTheFootprintWithTheCeilingAboveTheSole) {
  SolverSettings settings;
  settings.probe_count = 5;
  settings.algorithm = core::Algorithm::kToes;
  const FootInput foot = Foot({1.0f, 0.5f, 2.0f}, YawPitchRoll(0.5f));
  const stage::CharacterPlan plan = stage::PlanCharacter(settings, Character({foot}));
  std::vector<GroundRay> rays(plan.probes);
  std::vector<float> max_y(plan.probes);
  stage::FootWork w;
  stage::AimFootRays(settings, plan, foot, &w, rays, max_y);
  EXPECT_TRUE(w.toes);
  EXPECT_NEAR(glm::distance(w.reference, *foot.toe_position), 0.0f, kTol_m);
  EXPECT_NEAR(w.animated_sole_y, foot.toe_position->y - settings.toe_height_m, kTol_m);
  // The reference ray straight under the toe base, every ray down from above the joint.
  EXPECT_NEAR(rays[0].origin.x, foot.toe_position->x, kTol_m);
  EXPECT_NEAR(rays[0].origin.z, foot.toe_position->z, kTol_m);
  for (size_t k = 0; k < plan.probes; ++k) {
    EXPECT_EQ(rays[k].direction, glm::vec3(0, -1, 0));
    EXPECT_NEAR(rays[k].origin.y, w.reference.y + settings.ray_start_above_m, kTol_m);
    EXPECT_NEAR(max_y[k], w.animated_sole_y + settings.step_max_height_m, kTol_m);
    EXPECT_EQ(rays[k].layer_mask, settings.ik_layer_mask);
  }
  // The heel ray behind the ankle along the foot's flat forward.
  const glm::vec3 heel_offset = rays[1].origin - foot.ankle_position;
  EXPECT_LT(glm::dot(glm::vec3(heel_offset.x, 0, heel_offset.z), w.flat_forward), 0.0f);
}

TEST(AimBodyRaysStage, TheCapsuleAndTheStepProbeAheadOfTheRootVelocity) {
  SolverSettings settings;
  settings.probe_count = 3;
  const glm::vec3 root(0.0f, 1.0f, 0.0f);
  const std::vector<FootInput> feet = {Foot({0, 0.08f, 0}, YawPitchRoll(0))};
  const CharacterInput input = Character(feet, root, {2, 0, 0});
  const stage::CharacterPlan plan = stage::PlanCharacter(settings, input);
  std::vector<GroundRay> rays(plan.ray_count);
  std::vector<float> max_y(plan.ray_count);
  stage::AimBodyRays(settings, plan, input, rays, max_y);
  EXPECT_NEAR(rays[plan.body_base].origin.x, 0.0f, kTol_m);
  EXPECT_NEAR(max_y[plan.body_base], root.y + settings.step_max_height_m, kTol_m);
  const GroundRay& ahead = rays[plan.ahead_index];
  EXPECT_GT(ahead.origin.x, 0.0f);  // ahead along +X, where the root goes
  EXPECT_NEAR(ahead.origin.z, 0.0f, kTol_m);
  EXPECT_TRUE(std::isinf(max_y[plan.ahead_index]));  // a wall ahead is reported, not passed
}

TEST(AnimationFloorStage, TheRootUnlessItIsAirborneOverTheGround) {
  CharacterInput input = Character({}, {0.0f, 0.02f, 0.0f});
  core::GroundProbe probe;
  probe.grounded = true;
  GroundHit ground;
  ground.hit = true;
  ground.point = glm::vec3(0.0f);
  const std::vector<GroundHit> body = {ground};
  EXPECT_FLOAT_EQ(stage::AnimationFloor(input, probe, body), 0.02f);
  input.root_position.y = 0.5f;  // a jump
  EXPECT_FLOAT_EQ(stage::AnimationFloor(input, probe, body), 0.0f);
  probe.grounded = false;
  EXPECT_FLOAT_EQ(stage::AnimationFloor(input, probe, body), 0.5f);
}

TEST(FitFootprintStage, PutsTheSoleOnATiltedPlaneWithinTheTiltLimit) {
  SolverSettings settings;
  settings.probe_count = 5;
  settings.algorithm = core::Algorithm::kAnkle;
  AnalyticGround ground;
  const float slope = 10.0f * kRadPerDeg;
  ground.AddPlane({0, 0.3f, 0}, {std::sin(slope), std::cos(slope), 0});
  const std::vector<FootInput> feet = {FootAbove(ground, 0.0f, 0.0f, 0.0f, 0.05f)};
  const CharacterInput input = Character(feet);
  const OneFoot r = SolveToGoal(ground, settings, input, stage::FrameClock{});
  EXPECT_TRUE(r.w.grounded);
  EXPECT_TRUE(r.o.grounded);
  EXPECT_NEAR(r.w.sole_height_m, 0.05f, 2e-3f);
  EXPECT_NEAR(AngleDeg(r.w.ground_normal, {std::sin(slope), std::cos(slope), 0}), 0.0f, 0.1f);
  // Ankle algorithm: the live target is the ground point lifted by the ankle's height along the
  // (unclamped: 10 < max_foot_angle_deg) normal.
  const glm::vec3 expected = r.w.ground_point + r.w.ground_normal * settings.foot_height_m;
  EXPECT_NEAR(glm::distance(r.w.live_reference, expected), 0.0f, 1e-3f);
  EXPECT_NEAR(AngleDeg(r.w.live_ground_rotation * glm::vec3(0, 1, 0), r.w.ground_normal), 0.0f,
              0.1f);
}

TEST(FitFootprintStage, NoGroundLeavesTheAnimation) {
  SolverSettings settings;
  AnalyticGround ground;  // nothing
  const FootInput foot = Foot({0, 1.0f, 0}, YawPitchRoll(0.3f, 0.2f));
  const OneFoot r = SolveToGoal(ground, settings, Character({foot}), stage::FrameClock{});
  EXPECT_FALSE(r.w.grounded);
  EXPECT_TRUE(std::isinf(r.w.sole_height_m));
  EXPECT_NEAR(glm::distance(r.w.goal_position, foot.ankle_position), 0.0f, kTol_m);
  EXPECT_NEAR(std::abs(glm::dot(r.w.goal_rotation, foot.ankle_rotation)), 1.0f, 1e-5f);
  EXPECT_EQ(r.w.base_weight, 0.0f);
}

TEST(FootContactStage, AGivenCurveIsClampedAndADerivedOneReadsTheAnimationsFloor) {
  SolverSettings settings;
  AnalyticGround ground;
  ground.AddFloor(-0.2f);  // the level lies 20 cm under the animation's floor (y = 0)
  stage::FrameClock clock;
  FootInput given = Foot({0, 0.08f, 0}, YawPitchRoll(0), 1.7f);
  EXPECT_EQ(SolveToGoal(ground, settings, Character({given}), clock).w.contact, 1.0f);
  EXPECT_TRUE(SolveToGoal(ground, settings, Character({given}), clock).w.contact_given);

  // Derived: a flat foot standing on the animation's floor is in contact even though the level
  // is lower; the same foot 30 cm up is not.
  const FootInput standing = Foot({0, 0.08f, 0}, YawPitchRoll(0), std::nullopt);
  const FootInput lifted = Foot({0, 0.38f, 0}, YawPitchRoll(0), std::nullopt);
  EXPECT_GE(SolveToGoal(ground, settings, Character({standing}), clock).w.contact, 0.9f);
  EXPECT_EQ(SolveToGoal(ground, settings, Character({lifted}), clock).w.contact, 0.0f);
}

TEST(HoldDerivedContactStage, AShortDipStaysPlantedALongOneLifts) {
  FootState fs;
  float contact = 0.8f;
  stage::HoldDerivedContact(1.0f / 120.0f, &fs, &contact);
  EXPECT_EQ(contact, 1.0f);
  contact = 0.2f;
  stage::HoldDerivedContact(1.0f / 120.0f, &fs, &contact);  // 8 ms into the dip
  EXPECT_EQ(contact, 1.0f);
  contact = 0.2f;
  stage::HoldDerivedContact(0.05f, &fs, &contact);  // past kMaxContactGap_s
  EXPECT_EQ(contact, 0.2f);
  EXPECT_FALSE(fs.derived_planted);
}

TEST(PlantWhereSeenStage, ADerivedTouchdownRestartsWhereTheEngineShowedTheFootAtWeightOne) {
  stage::FrameClock clock;
  clock.stateful = clock.continuous = clock.smoothing = true;
  clock.dt_s = 1.0f / 60.0f;
  FootState fs;
  fs.initialized = true;
  fs.previous_reference = {0.10f, 0.05f, 0.0f};  // the animated foot, last frame
  fs.smoothed_position = {0.0f, 0.03f, 0.0f};    // the answer, last frame
  fs.smoothed_weight = 0.25f;                    // swinging: mostly the animation was shown
  stage::FootWork w;
  w.history = true;
  w.contact = 1.0f;  // derived, planted this frame
  const glm::vec3 pelvis(0.0f, -0.02f, 0.0f);
  FootState planted = fs;
  stage::PlantWhereSeen(clock, w, pelvis, &planted);
  // Seen: mix(animated + pelvis, answer, 0.25) = (0.075, 0.03, 0).
  EXPECT_NEAR(glm::distance(planted.smoothed_position, glm::vec3(0.075f, 0.03f, 0.0f)), 0.0f,
              1e-6f);
  EXPECT_EQ(planted.smoothed_weight, 1.0f);
  EXPECT_EQ(planted.weight_goal, 1.0f);
  EXPECT_TRUE(planted.settling);

  // A curve is the engine's word; a foot already at weight 1 or swinging is left alone.
  for (const auto& [given, contact, weight] :
       {std::tuple{true, 1.0f, 0.25f}, std::tuple{false, 0.2f, 0.25f},
        std::tuple{false, 1.0f, 1.0f}}) {
    FootState other = fs;
    other.smoothed_weight = weight;
    w.contact_given = given;
    w.contact = contact;
    stage::PlantWhereSeen(clock, w, pelvis, &other);
    EXPECT_EQ(other.smoothed_position, fs.smoothed_position);
    EXPECT_FALSE(other.settling);
  }
}

TEST(LockFootStage, AStillPlantedFootIsPinnedWhereItStood) {
  SolverSettings settings;
  settings.foot_lock = true;
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  const double dt = 1.0 / 60.0;
  CharacterState state = StreamAt(1.0 - dt, 1);
  const FootInput foot = FootAbove(ground, 0.0f, 0.0f, 0.0f, 0.0f, 1.0f);
  state.feet[0].previous_reference = *foot.toe_position;
  state.feet[0].previous_ankle = foot.ankle_position;
  state.feet[0].previous_rotation = foot.ankle_rotation;
  const std::vector<FootInput> feet = {foot};
  const CharacterInput input = Character(feet, {}, {}, 1.0);
  const stage::FrameClock clock = stage::BeginFrame(settings, input, &state);
  const OneFoot first = SolveToGoal(ground, settings, input, clock, &state.feet[0]);
  ASSERT_TRUE(first.w.locked);
  EXPECT_TRUE(first.w.lock_taken);
  EXPECT_EQ(first.w.pin_fraction, 1.0f);

  // The animation slides the foot 3 cm (less than the release distance): the goal stays put.
  FootInput slid = foot;
  slid.ankle_position.x += 0.03f;
  *slid.toe_position += glm::vec3(0.03f, 0, 0);
  state.feet[0].previous_reference = *foot.toe_position;
  state.last_time_s = 1.0;
  const std::vector<FootInput> next_feet = {slid};
  const CharacterInput next = Character(next_feet, {}, {}, 1.0 + dt);
  const stage::FrameClock clock2 = stage::BeginFrame(settings, next, &state);
  const OneFoot second = SolveToGoal(ground, settings, next, clock2, &state.feet[0]);
  EXPECT_TRUE(second.w.locked);
  EXPECT_NEAR(glm::distance(second.w.goal_reference, first.w.goal_reference), 0.0f, kTol_m);
}

TEST(FootGoalStage, TheToesAlgorithmCarriesTheAnkleByTheAnimatedAnkleToToeVector) {
  SolverSettings settings;
  settings.algorithm = core::Algorithm::kToes;
  AnalyticGround ground;
  ground.AddFloor(0.1f);
  const FootInput foot = FootAbove(ground, 0.0f, 0.0f, 0.7f, 0.04f);
  const OneFoot r = SolveToGoal(ground, settings, Character({foot}), stage::FrameClock{});
  // Flat ground under a flat foot: the correction is a pure lift of 4 cm.
  EXPECT_NEAR(r.w.goal_position.y, foot.ankle_position.y - 0.04f, 1e-3f);
  EXPECT_NEAR(r.w.goal_position.x, foot.ankle_position.x, 1e-3f);
  EXPECT_NEAR(r.w.goal_position.z, foot.ankle_position.z, 1e-3f);
  EXPECT_EQ(r.w.base_weight, 1.0f);  // contact 1 on the ground
}

TEST(PelvisStage, ComesDownForTheLowestPlantedFootOnlyAndIsBounded) {
  SolverSettings settings;
  settings.pelvis = true;
  std::vector<stage::FootWork> work(2);
  std::vector<FootInput> feet = {Foot({0, 0.08f, 0}, YawPitchRoll(0)),
                                 Foot({0.2f, 0.08f, 0}, YawPitchRoll(0))};
  work[0].goal_position = {0, -0.05f, 0};  // 13 cm down, planted
  work[0].base_weight = 1.0f;
  work[1].goal_position = {0.2f, -0.30f, 0};  // lower still, but swinging
  work[1].base_weight = 0.0f;
  EXPECT_NEAR(stage::PelvisTarget(settings, work, feet), -0.13f, 1e-5f);
  settings.pelvis_max_offset_m = 0.1f;
  EXPECT_NEAR(stage::PelvisTarget(settings, work, feet), -0.1f, 1e-6f);
  settings.pelvis = false;
  EXPECT_EQ(stage::PelvisTarget(settings, work, feet), 0.0f);
}

TEST(PelvisStage, SmoothingIsRateLimitedOnAStreamAndSnapsWithoutOne) {
  SolverSettings settings;
  settings.pelvis = true;
  EXPECT_EQ(stage::SmoothPelvis(settings, stage::FrameClock{}, -0.2f, nullptr), -0.2f);
  CharacterState state = StreamAt(0.0, 2);
  stage::FrameClock clock;
  clock.stateful = clock.continuous = true;
  clock.dt_s = 1.0f / 60.0f;
  clock.spring = core::MakeSpringStep(core::SpringOmega(settings.smoothing_hz), clock.dt_s);
  const float y = stage::SmoothPelvis(settings, clock, -0.2f, &state);
  EXPECT_LT(y, 0.0f);
  EXPECT_GT(y, -0.2f);  // on its way
  EXPECT_LE(-y, settings.pelvis_max_speed_mps * clock.dt_s + 1e-6f);
  EXPECT_EQ(state.pelvis_offset.y, y);
  EXPECT_EQ(state.pelvis_goal_m, -0.2f);
}

TEST(SmoothFootStage, AGoalJumpIsChasedNeverFromUnderTheGround) {
  SolverSettings settings;
  settings.algorithm = core::Algorithm::kAnkle;
  stage::FrameClock clock;
  clock.stateful = clock.continuous = clock.smoothing = true;
  clock.dt_s = 1.0f / 60.0f;
  clock.spring = core::MakeSpringStep(core::SpringOmega(settings.smoothing_hz), clock.dt_s);
  const FootInput foot = Foot({0, 0.08f, 0}, YawPitchRoll(0), 0.0f);
  FootState fs;
  fs.initialized = true;
  fs.previous_reference = foot.ankle_position;
  fs.previous_rotation = foot.ankle_rotation;
  fs.goal_position = fs.smoothed_position = {0, 0.08f, 0};

  stage::FootWork w;
  w.history = true;
  w.reference = foot.ankle_position;
  w.flat_forward = {0, 0, 1};
  // The ground rose 10 cm (a step): the answer goes up at once, no lag into the step.
  w.goal_reference = {0, 0.18f, 0};
  w.goal_position = w.goal_reference;
  const stage::FootAnswer up = stage::SmoothFoot(settings, clock, foot, &fs, &w);
  EXPECT_TRUE(up.smoothed);
  EXPECT_GE(up.position.y, 0.18f - 1e-5f);
  // A goal 10 cm to the side is chased: part of the way this frame.
  w.goal_reference = {0.1f, 0.08f, 0};
  w.goal_position = w.goal_reference;
  const stage::FootAnswer side = stage::SmoothFoot(settings, clock, foot, &fs, &w);
  EXPECT_GT(side.position.x, 0.0f);
  EXPECT_LT(side.position.x, 0.1f);
  // Unsmoothed: the goal itself.
  const stage::FootAnswer snap = stage::SmoothFoot(settings, stage::FrameClock{}, foot, &fs, &w);
  EXPECT_FALSE(snap.smoothed);
  EXPECT_EQ(snap.position, w.goal_position);
}

TEST(SmoothFootStage, AFootPlantedWhereSeenSettlesOntoTheGroundPastThePlantedRateLimit) {
  SolverSettings settings;
  settings.algorithm = core::Algorithm::kAnkle;
  stage::FrameClock clock;
  clock.stateful = clock.continuous = clock.smoothing = true;
  clock.dt_s = 1.0f / 120.0f;
  clock.spring = core::MakeSpringStep(core::SpringOmega(settings.smoothing_hz), clock.dt_s);
  const FootInput foot = Foot({0, 0.12f, 0}, YawPitchRoll(0), std::nullopt);
  stage::FootWork w;
  w.history = true;
  w.contact = 1.0f;
  w.pin_fraction = 1.0f;
  w.reference = foot.ankle_position;
  w.flat_forward = {0, 0, 1};
  w.goal_reference = w.goal_position = {0, 0.08f, 0};  // the ground 4 cm under the answer
  FootState fs;
  fs.initialized = true;
  fs.previous_reference = foot.ankle_position;
  fs.previous_rotation = foot.ankle_rotation;
  fs.goal_position = w.goal_reference;
  fs.smoothed_position = {0, 0.12f, 0};
  FootState limited = fs;
  const float limited_y = stage::SmoothFoot(settings, clock, foot, &limited, &w).position.y;
  EXPECT_NEAR(limited_y, 0.12f - settings.planted_max_speed_mps * clock.dt_s, 1e-4f);
  fs.settling = true;
  const float settled_y = stage::SmoothFoot(settings, clock, foot, &fs, &w).position.y;
  EXPECT_LT(settled_y, 0.08f + 0.01f);  // most of the 4 cm in one frame
  EXPECT_GE(settled_y, 0.08f);          // never under the goal
}

TEST(LimitReachStage, WithThePelvisNoAnswerLiesBeyondTheLeg) {
  SolverSettings settings;
  settings.pelvis = true;
  FootInput foot = Foot({0, 0.1f, 0}, YawPitchRoll(0));
  foot.hip_position = glm::vec3(0, 0.9f, 0);
  foot.leg_length_m = 0.85f;
  stage::FootWork w;
  w.ground_factor = 1.0f;
  stage::FootAnswer a;
  a.position = {0, -0.2f, 0};  // 1.1 m below the hip
  a.rotation = foot.ankle_rotation;
  const float factor =
      stage::LimitReach(settings, foot, w, glm::vec3(0), glm::vec3(0, 0.9f, 0), &a);
  EXPECT_EQ(factor, 1.0f);
  EXPECT_LE(glm::distance(a.position, *foot.hip_position), 0.85f + 1e-4f);
  EXPECT_GT(a.position.y, -0.2f);
}

TEST(LimitReachStage, APlantedFootOutOfReachStandsOnItsToesInsteadOfSinkingOrSliding) {
  SolverSettings settings;
  settings.pelvis = true;
  // The hip 0.6 m ahead of and 0.55 m above a flat foot planted on y = 0: 0.81 m from the ankle
  // (which is foot_height_m over the ground), beyond the 0.78 m leg.
  const glm::vec3 hip(0, 0.55f + settings.foot_height_m, 0.6f);
  FootInput foot = Foot({0, settings.foot_height_m, 0}, YawPitchRoll(0));
  foot.hip_position = hip;
  foot.leg_length_m = 0.78f;
  stage::FootWork w;
  w.ground_factor = 1.0f;
  w.has_ground_plane = true;
  stage::FootAnswer a;
  a.position = foot.ankle_position;
  a.rotation = foot.ankle_rotation;
  const auto sole = [&](float forward_m) {  // a sole point this far ahead of the ankle
    return a.position + a.rotation * glm::vec3(0, -settings.foot_height_m, forward_m);
  };
  const glm::vec3 front_before = sole(settings.probe_ball_offset_m);
  stage::LimitReach(settings, foot, w, glm::vec3(0), hip, &a);
  EXPECT_LE(glm::distance(a.position, hip), 0.78f + 1e-4f);
  // The front of the footprint stays where it was planted; the heel rose; nothing is under y = 0.
  EXPECT_NEAR(glm::distance(sole(settings.probe_ball_offset_m), front_before), 0.0f, 1e-4f);
  EXPECT_GT(sole(-settings.probe_heel_offset_m).y, 0.02f);
  EXPECT_GE(sole(0.0f).y, -1e-5f);
}

TEST(LimitReachStage, AFootReachingForwardOutOfReachRollsOntoItsHeel) {
  SolverSettings settings;
  settings.pelvis = true;
  // The hip low and far behind a flat foot (0.83 m from the ankle, leg 0.78 m), as a long stride
  // lands: a heel-up roll about the front of the sole would take the ankle farther, so the foot
  // rolls toes-up about its heel, which stays where it was.
  const glm::vec3 hip(0, 0.3f, -0.8f);
  FootInput foot = Foot({0, settings.foot_height_m, 0}, YawPitchRoll(0));
  foot.hip_position = hip;
  foot.leg_length_m = 0.78f;
  stage::FootWork w;
  w.ground_factor = 1.0f;
  w.has_ground_plane = true;
  stage::FootAnswer a;
  a.position = foot.ankle_position;
  a.rotation = foot.ankle_rotation;
  const auto sole = [&](float forward_m) {  // a sole point this far ahead of the ankle
    return a.position + a.rotation * glm::vec3(0, -settings.foot_height_m, forward_m);
  };
  const glm::vec3 heel_before = sole(-settings.probe_heel_offset_m);
  stage::LimitReach(settings, foot, w, glm::vec3(0), hip, &a);
  EXPECT_LE(glm::distance(a.position, hip), 0.78f + 1e-4f);
  EXPECT_NEAR(glm::distance(sole(-settings.probe_heel_offset_m), heel_before), 0.0f, 1e-4f);
  EXPECT_GT(sole(settings.probe_ball_offset_m).y, 0.02f);  // the toes came up
  EXPECT_GE(sole(0.0f).y, -1e-5f);
}

TEST(WeighFootStage, DerivedContactLiftsAFootTheAnimationPutsIntoTheGroundAtOnce) {
  stage::FootWork w;
  w.contact = 0.0f;  // swinging
  w.ground_factor = 1.0f;
  w.has_ground_plane = true;
  w.ground_point = {0, 0, 0};
  w.ground_normal = {0, 1, 0};
  w.sole_points = {glm::vec3(0, 0.02f, 0), glm::vec3(0, 0.02f, 0.2f), glm::vec3(0, 0.02f, 0.1f)};
  EXPECT_EQ(stage::WeighFoot(stage::FrameClock{}, w, nullptr, false, 1.0f, 0.0f).weight, 0.0f);
  // The pelvis brings it 3 cm down, 1 cm into the ground: weight 1.
  EXPECT_EQ(stage::WeighFoot(stage::FrameClock{}, w, nullptr, false, 1.0f, -0.03f).weight, 1.0f);
  // A given curve is the engine's word.
  w.contact_given = true;
  EXPECT_EQ(stage::WeighFoot(stage::FrameClock{}, w, nullptr, false, 1.0f, -0.03f).weight, 0.0f);
}

TEST(PlantStages, ASwingingFootPredictsItsLandingAheadOfTheRoot) {
  SolverSettings settings;
  settings.plant_prediction = true;
  const std::vector<FootInput> feet = {Foot({0, 0.3f, 0}, YawPitchRoll(0))};
  const CharacterInput input = Character(feet, {}, {1, 0, 0});
  const stage::CharacterPlan plan = stage::PlanCharacter(settings, input);
  stage::FootWork w;
  w.reference = {0, 0.3f, 0};
  w.animated_sole_y = 0.22f;
  w.sole_height_m = 0.22f;
  w.vertical_speed_mps = -1.1f;  // landing at 1.1 m/s: 0.2 s
  FootOutput o;
  o.grounded = true;
  GroundRay ray;
  float max_y = 0.0f;
  ASSERT_TRUE(stage::AimPlantRay(settings, plan, o, core::GroundProbe{}, &w, &ray, &max_y));
  EXPECT_NEAR(w.plant_time_s, 0.2f, 1e-4f);
  EXPECT_NEAR(ray.origin.x, 0.2f, 1e-4f);  // 1 m/s x 0.2 s ahead
  GroundHit hit;
  hit.hit = true;
  hit.point = {0.2f, 0.0f, 0.0f};
  stage::ReadPlantHit(AnalyticGround{}, w, hit, &o);
  EXPECT_TRUE(o.plant_predicted);
  EXPECT_EQ(o.plant_time_s, w.plant_time_s);
  w.contact = 1.0f;  // planted: nothing to predict
  EXPECT_FALSE(stage::AimPlantRay(settings, plan, o, core::GroundProbe{}, &w, &ray, &max_y));
}

TEST(FinishStages, ANonFiniteAnswerIsFoundAndReplacedByTheAnimation) {
  CharacterOutput out;
  out.feet.resize(2);
  EXPECT_TRUE(stage::OutputIsFinite(out));
  out.feet[1].plant_time_s = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(stage::OutputIsFinite(out));
  out.feet[1].plant_time_s = 0.0f;
  out.feet[0].ik_rotation.w = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(stage::OutputIsFinite(out));
  const FootInput foot = Foot({1, 2, 3}, YawPitchRoll(0.4f));
  stage::FallBackToAnimation(foot, &out.feet[0]);
  EXPECT_TRUE(stage::OutputIsFinite(out));
  EXPECT_EQ(out.feet[0].ik_position, foot.ankle_position);
  EXPECT_EQ(out.feet[0].position_weight, 0.0f);
}

}  // namespace
}  // namespace footfall::testing
