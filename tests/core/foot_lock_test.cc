// Foot locking (seed IV-B): a planted foot's target is pinned while the animated foot slides,
// released past the release distance or at lift-off, and blended out without a pop.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "server/core/solver.h"
#include "tests/core/analytic_ground.h"
#include "tests/core/solver_test_util.h"

namespace footfall::testing {
namespace {

using core::SolverSettings;

constexpr double kDt = 1.0 / 60.0;
constexpr float kSlideSpeed = 0.5f;  // m/s, the animated foot sliding along +X (the body slides)

struct Frame {
  core::FootOutput foot;
  core::FootOutput live;  // the stateless answer for the same pose: the unlocked target
  float animated_x = 0.0f;
};

// Runs a stream at 60 Hz on flat ground: the animated foot slides at kSlideSpeed with the given
// contact per frame.
std::vector<Frame> RunStream(
    const SolverSettings& settings, int frames,
    float (*contact_at)(int frame) = [](int) { return 1.0f; }) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  core::CharacterState state;
  std::vector<Frame> result;
  for (int i = 0; i < frames; ++i) {
    const double t = i * kDt;
    const float x = kSlideSpeed * static_cast<float>(t);
    const std::vector<core::FootInput> feet = {
        Foot({x, 0.09f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg), contact_at(i))};
    const core::CharacterInput input = Character(feet, {x - 0.1f, 0.0f, 0.1f}, {}, t);
    Frame frame;
    frame.foot = Solve(ground, settings, input, &state).feet[0];
    frame.live = Solve(ground, settings, input).feet[0];
    frame.animated_x = x;
    result.push_back(frame);
  }
  return result;
}

TEST(FootLockTest, ThePlantedTargetStaysWithinAMillimeterWhileTheAnimatedFootSlides5Cm) {
  // 0.1 s after the lock: 5 cm of slide. The lock is taken on the second frame, the first whose
  // foot speed is measured (a first frame may be a T-pose or a spawn).
  const std::vector<Frame> frames = RunStream(SolverSettings{}, 8);
  ASSERT_NEAR(frames.back().animated_x - frames[1].animated_x, 0.05f, 1e-5f);
  EXPECT_FALSE(frames[0].foot.locked);
  for (size_t i = 1; i < frames.size(); ++i) {
    EXPECT_TRUE(frames[i].foot.locked);
    EXPECT_LT(glm::distance(frames[i].foot.ik_position, frames[1].foot.ik_position), 1e-3f);
  }
  // The live target did move with the animation: the lock is what held the foot.
  EXPECT_GT(glm::distance(frames.back().live.ik_position, frames[1].foot.ik_position), 0.049f);
}

// Releases past lock_release_distance_m (0.15 m of slide, at 0.3 s) and blends out. Returns the
// largest frame-to-frame move of the output after the release, and checks the end state.
float ReleaseAndBlend(const SolverSettings& settings) {
  const std::vector<Frame> frames = RunStream(settings, 60);
  // Locked on frame 1 (the first with a measured speed), then released.
  EXPECT_TRUE(frames[1].foot.locked);
  int released = -1;
  for (size_t i = 2; i < frames.size(); ++i) {
    if (!frames[i].foot.locked) {
      released = static_cast<int>(i);
      break;
    }
  }
  EXPECT_GT(released, 1);
  if (released <= 1) return 1e9f;
  // Released on the first frame the animated ankle is more than 0.15 m from where it locked.
  EXPECT_GT(frames[released].animated_x - frames[1].animated_x, 0.15f);
  EXPECT_LE(frames[released - 1].animated_x - frames[1].animated_x, 0.15f);
  float max_jump = 0.0f;
  for (size_t i = released; i < frames.size(); ++i) {
    EXPECT_FALSE(frames[i].foot.locked)
        << "still sliding (faster than contact_speed_mps): no re-lock";
    max_jump = std::max(max_jump,
                        glm::distance(frames[i].foot.ik_position, frames[i - 1].foot.ik_position));
  }
  // Blended out: back on the live target.
  EXPECT_LT(glm::distance(frames.back().foot.ik_position, frames.back().live.ik_position), 1e-3f);
  return max_jump;
}

TEST(FootLockTest, ReleasesPastTheReleaseDistanceAndBlendsOutWithoutAPop) {
  // Bound: with smoothing on and the foot planted, the output moves each frame by the animation's
  // own travel (0.5 m/s) plus at most planted_max_speed_mps (1 m/s) toward the goal:
  // (0.5 + 1.0) / 60 = 25 mm per frame. A pop would be the whole 150 mm drift in one frame.
  const SolverSettings settings;
  const float bound = (kSlideSpeed + settings.planted_max_speed_mps) * static_cast<float>(kDt);
  const float max_jump = ReleaseAndBlend(settings);
  std::printf("  largest frame-to-frame move after release (smoothed): %.1f mm, bound %.1f mm\n",
              1000.0f * max_jump, 1000.0f * bound);
  EXPECT_LE(max_jump, bound + 1e-4f);
}

TEST(FootLockTest, WithoutSmoothingTheBlendAloneStillHasNoPop) {
  // Bound: the goal is mix(live, pin, smoothstep(b)), b falling by dt / lock_blend_time_s per
  // frame; smoothstep's slope is at most 1.5, and |live - pin| is at most the release distance
  // plus the slide during the blend (0.15 + 0.5 * 0.15 = 0.225 m). Per frame:
  // 0.5 / 60 + 1.5 * 0.225 * (1/60) / 0.15 = 8.3 + 37.5 = 45.8 mm (a pop: 150 mm).
  SolverSettings settings;
  settings.smoothing_hz = 0.0f;
  const float dt = static_cast<float>(kDt);
  const float gap = settings.lock_release_distance_m + kSlideSpeed * settings.lock_blend_time_s;
  const float bound = kSlideSpeed * dt + 1.5f * gap * dt / settings.lock_blend_time_s;
  const float max_jump = ReleaseAndBlend(settings);
  std::printf("  largest frame-to-frame move after release (unsmoothed): %.1f mm, bound %.1f mm\n",
              1000.0f * max_jump, 1000.0f * bound);
  EXPECT_LE(max_jump, bound + 1e-4f);
}

TEST(FootLockTest, ADriftReleasedFootLocksAgainOnceTheAnimatedFootIsStillFor100Ms) {
  // Contact stays 1: the animated foot slides 0.2 m at 0.5 m/s (released past 0.15 m), then
  // stands still. It re-arms after kRelockStillTime_s (0.1 s, 6 frames at 60 Hz) of stillness
  // and is pinned again for the rest of the stance.
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  core::CharacterState state;
  int released = -1, relocked = -1;
  const int stop = 24;  // frame where the slide ends: 24 / 60 s * 0.5 m/s = 0.2 m
  glm::vec3 pinned_at(0.0f);
  for (int i = 0; i < 60; ++i) {
    const double t = i * kDt;
    const float x = kSlideSpeed * static_cast<float>(std::min(i, stop) * kDt);
    const std::vector<core::FootInput> feet = {
        Foot({x, 0.09f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg), 1.0f)};
    const core::FootOutput foot =
        Solve(ground, SolverSettings{}, Character(feet, {x - 0.1f, 0.0f, 0.1f}, {}, t), &state)
            .feet[0];
    if (i == 1) {
      EXPECT_TRUE(foot.locked);  // the first frame with a measured speed
    }
    if (i >= 1 && released < 0 && !foot.locked) released = i;
    if (released >= 0 && relocked < 0 && foot.locked) {
      relocked = i;
      pinned_at = foot.ik_position;
    }
    if (relocked >= 0) {
      EXPECT_TRUE(foot.locked) << i;
      EXPECT_LT(glm::distance(foot.ik_position, pinned_at), 1e-3f) << i;
    }
  }
  ASSERT_GT(released, 0);
  EXPECT_LT(released, stop);
  // Still from frame `stop` on (its speed is measured over the frame before: 0 from stop + 1).
  EXPECT_GE(relocked, stop + 6);
  EXPECT_LE(relocked, stop + 8);
}

TEST(FootLockTest, ReleasesAtLiftOffAndLocksAgainAtTheNextPlant) {
  // Contact 1 for 6 frames, 0.2 (lifted) for 6 frames, then 1 again.
  const std::vector<Frame> frames =
      RunStream(SolverSettings{}, 30, [](int i) { return i < 6 || i >= 12 ? 1.0f : 0.2f; });
  EXPECT_TRUE(frames[5].foot.locked);
  EXPECT_FALSE(frames[6].foot.locked);
  EXPECT_FALSE(frames[11].foot.locked);
  EXPECT_TRUE(frames[12].foot.locked);
  // The new pin is where the foot was at the new plant, not the old pin.
  EXPECT_GT(glm::distance(frames[29].foot.ik_position, frames[0].foot.ik_position), 0.05f);
  // Pinned from frame 12 on: once the smoothing residual of the blend in progress has decayed
  // (four frames), the foot holds still while the animation keeps sliding.
  EXPECT_LT(glm::distance(frames[29].foot.ik_position, frames[16].foot.ik_position), 1e-3f);
}

TEST(FootLockTest, NoLockWhenSwitchedOffOrStateless) {
  SolverSettings settings;
  settings.foot_lock = false;
  for (const Frame& frame : RunStream(settings, 10)) EXPECT_FALSE(frame.foot.locked);
  for (const Frame& frame : RunStream(SolverSettings{}, 3)) EXPECT_FALSE(frame.live.locked);
}

}  // namespace
}  // namespace footfall::testing
