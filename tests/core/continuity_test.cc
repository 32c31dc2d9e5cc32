// Continuity of a stream (continuity.h): a time step that jumps or runs backwards, a teleported
// root and an animation cut reset the character, so that no answer is NaN and no lock drags.
#include "server/core/continuity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "server/core/solver.h"
#include "tests/core/analytic_ground.h"
#include "tests/core/solver_test_util.h"

namespace footfall::testing {
namespace {

using core::SolverSettings;

constexpr double kDt = 1.0 / 60.0;

bool Finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

void ExpectFinite(const core::CharacterOutput& out) {
  EXPECT_TRUE(Finite(out.pelvis_offset));
  for (const core::FootOutput& o : out.feet) {
    EXPECT_TRUE(Finite(o.ik_position));
    EXPECT_TRUE(std::isfinite(o.ik_rotation.w) && std::isfinite(o.ik_rotation.x));
    EXPECT_TRUE(std::isfinite(o.position_weight));
    EXPECT_TRUE(std::isfinite(o.rotation_weight));
  }
}

// Two planted feet on a 10 cm high floor, standing at x.
std::vector<core::FootInput> StandingFeet(const AnalyticGround& ground, float x) {
  return {FootAbove(ground, x, 0.1f, 0.0f, 0.01f), FootAbove(ground, x, -0.1f, 0.0f, 0.01f)};
}

struct Stream {
  AnalyticGround ground;
  core::CharacterState state;
  SolverSettings settings;
  Stream() { ground.AddFloor(0.1f); }
  core::CharacterOutput Step(float x, double t) {
    const std::vector<core::FootInput> feet = StandingFeet(ground, x);
    return Solve(ground, settings, Character(feet, {x, 0.1f, 0.0f}, {}, t), &state);
  }
  core::CharacterOutput Stateless(float x) {
    const std::vector<core::FootInput> feet = StandingFeet(ground, x);
    return Solve(ground, settings, Character(feet, {x, 0.1f, 0.0f}, {}, 0.0));
  }
};

void ExpectSameAnswer(const core::CharacterOutput& a, const core::CharacterOutput& b) {
  ASSERT_EQ(a.feet.size(), b.feet.size());
  for (size_t i = 0; i < a.feet.size(); ++i) {
    EXPECT_LT(glm::distance(a.feet[i].ik_position, b.feet[i].ik_position), 1e-5f) << "foot " << i;
    EXPECT_NEAR(a.feet[i].position_weight, b.feet[i].position_weight, 1e-5f) << "foot " << i;
  }
  EXPECT_LT(glm::distance(a.pelvis_offset, b.pelvis_offset), 1e-5f);
}

TEST(ContinuityTest, ATimeJumpTo1e300IsAFreshStartNotNaN) {
  Stream s;
  for (int i = 0; i < 10; ++i) s.Step(0.0f, 1.0 + i * kDt);
  const core::CharacterOutput out = s.Step(0.0f, 1e300);
  ExpectFinite(out);
  for (const core::FootOutput& o : out.feet) EXPECT_FALSE(o.locked);
  ExpectSameAnswer(out, s.Stateless(0.0f));
  // And the stream goes on from there.
  for (int i = 1; i < 5; ++i) ExpectFinite(s.Step(0.0f, 1e300 + i));
}

TEST(ContinuityTest, TimeGoingBackwardsOrPausedForMinutesResetsTheSmoothing) {
  for (const double next : {0.5, 1.0 + 10 * kDt + 120.0}) {
    Stream s;
    for (int i = 0; i < 10; ++i) s.Step(0.0f, 1.0 + i * kDt);
    const core::CharacterOutput out = s.Step(0.0f, next);
    for (const core::FootOutput& o : out.feet) EXPECT_FALSE(o.locked) << next;
    ExpectSameAnswer(out, s.Stateless(0.0f));
  }
}

TEST(ContinuityTest, AResendWithTheSameTimeKeepsTheLocks) {
  Stream s;
  for (int i = 0; i < 10; ++i) s.Step(0.0f, i * kDt);
  const core::CharacterOutput out = s.Step(0.0f, 9 * kDt);
  for (const core::FootOutput& o : out.feet) EXPECT_TRUE(o.locked);
}

TEST(ContinuityTest, NoLockIsTakenOnTheFirstFrame) {
  Stream s;
  const core::CharacterOutput first = s.Step(0.0f, 0.0);
  for (const core::FootOutput& o : first.feet) EXPECT_FALSE(o.locked);
  const core::CharacterOutput second = s.Step(0.0f, kDt);
  for (const core::FootOutput& o : second.feet) EXPECT_TRUE(o.locked);
}

// A teleport of the root by 3 m (and the feet with it) releases the locks at once: the answer is
// where the character now stands, not blended from the old pins.
TEST(ContinuityTest, ATeleportReleasesTheLocksAtOnceWithoutBlending) {
  Stream s;
  for (int i = 0; i < 10; ++i) s.Step(0.0f, i * kDt);
  const core::CharacterOutput out = s.Step(3.0f, 10 * kDt);
  for (const core::FootOutput& o : out.feet) EXPECT_FALSE(o.locked);
  ExpectSameAnswer(out, s.Stateless(3.0f));
  // Locked again where it stands, a frame later.
  const core::CharacterOutput after = s.Step(3.0f, 11 * kDt);
  for (const core::FootOutput& o : after.feet) {
    EXPECT_TRUE(o.locked);
    EXPECT_NEAR(o.ik_position.x, 3.0f, 1e-4f);
  }
}

// An animation cut (a T-pose first frame, then the capture): the feet jump 30 cm in one 120 Hz
// frame while the root stays. The pins of the first pose are never dragged to the second.
TEST(ContinuityTest, AnAnimationCutNeverDragsALock) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  core::CharacterState state;
  const SolverSettings settings;
  const double dt = 1.0 / 120.0;
  const auto step = [&](float foot_x, double t) {
    const std::vector<core::FootInput> feet = {FootAbove(ground, foot_x, 0.1f, 0.0f, 0.0f)};
    return Solve(ground, settings, Character(feet, {0.0f, 0.0f, 0.0f}, {}, t), &state);
  };
  step(0.0f, 0.0);
  step(0.0f, dt);  // locked at x = 0
  const core::CharacterOutput cut = step(0.3f, 2 * dt);
  EXPECT_FALSE(cut.feet[0].locked);
  EXPECT_NEAR(cut.feet[0].ik_position.x, 0.3f, 1e-4f);
  const core::CharacterOutput next = step(0.3f, 3 * dt);
  EXPECT_TRUE(next.feet[0].locked);
  EXPECT_NEAR(next.feet[0].ik_position.x, 0.3f, 1e-4f);
}

TEST(ContinuityTest, CheckContinuityJudgesTheJumpAgainstTheTimeStep) {
  core::CharacterState state;
  state.initialized = true;
  state.last_time_s = 1.0;
  core::CharacterInput input;
  input.time_s = 1.5;  // 0.5 s: 20 m/s * 0.5 s + 0.1 m = 10.1 m of reach
  input.root_position = {10.05f, 0.0f, 0.0f};
  EXPECT_TRUE(core::CheckContinuity(state, input).continuous);
  input.root_position = {10.15f, 0.0f, 0.0f};
  EXPECT_TRUE(core::CheckContinuity(state, input).reset);
  input.root_position = {0.0f, std::nanf(""), 0.0f};
  EXPECT_TRUE(core::CheckContinuity(state, input).reset);
}

}  // namespace
}  // namespace footfall::testing
