// Foot locking (seed IV-B, the upgrade the seed could not finish): a planted foot's world target
// is pinned so that the foot stops sliding when the body slides.
#pragma once

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "server/core/character_state.h"
#include "server/core/settings.h"

namespace footfall::core {

// The lock works on the foot's reference joint (the ankle for the ankle algorithm, the toe base
// for toes: the point the foot rests on, which stays put while the heel rises at toe-off) and on
// its ground rotation (the animation's heel lift is added after the lock, solver.cc).
struct FootLockInput {
  bool grounded = false;               // this frame's rays found ground under the foot
  float contact = 0.0f;                // [0, 1] the contact weight used this frame
  glm::vec3 animated_reference{0.0f};  // the animated reference joint, world, meters
  // The animated reference joint's speed over the last frame, m/s; negative: no history.
  float reference_speed_mps = -1.0f;
  glm::vec3 live_position{0.0f};  // world, meters: this frame's unlocked reference target
  glm::quat live_rotation{1.0f, 0, 0, 0};
  float dt_s = 0.0f;  // seconds since the last frame; <= 0 holds the blend
};

// A foot released by drift may lock again once its animated reference joint has been slower than
// contact_speed_mps for this long (a new stance within the old one: the capture shuffled).
inline constexpr float kRelockStillTime_s = 0.1f;
// A foot whose animated reference joint moved faster than this over the last frame is not taken
// as planted by the lock (a pose that jumps less than a discontinuity, continuity.h), m/s.
inline constexpr float kMaxLockSpeed_mps = 2.0f;

struct FootLockResult {
  glm::vec3 goal_position{0.0f};  // world, meters: the reference target to use this frame
  glm::quat goal_rotation{1.0f, 0, 0, 0};
  bool locked = false;
  bool taken = false;         // the lock was taken this frame (the caller may move the pin to
                              // where its smoothed output is: state->lock_position)
  float pin_fraction = 0.0f;  // 1 pinned, (0, 1) blending out of a released pin, 0 live
};

// One frame of the lock state machine of one foot (`state` is that foot's FootState):
//   lock     when settings.foot_lock, the foot is armed, grounded, its contact reaches
//            kLockContact and its speed over the last frame is known and below kMaxLockSpeed_mps
//            (so never on the first frame of a stream or after a reset).
//            The pin is this frame's goal (the live target, or the blend in progress), so taking a
//            lock never moves the foot.
//   release  when the contact falls below kUnlockContact (lift-off), or the animated reference
//            joint drifts horizontally more than lock_release_distance_m from where it was when
//            the lock was taken (the body slid too far from a pinned foot: the leg would stretch or
//            cross), or foot_lock is switched off. Horizontal only: a heel rising at toe-off is not
//            a slide.
//   blend    after a release the goal goes from the pin to the live target over
//            lock_blend_time_s (smoothstep, slerp), so a release never pops; 0 s switches at once.
//   re-arm   after a lift-off (contact below kUnlockContact); a foot released by drift also
//            re-arms once its animated reference joint has been still (slower than
//            contact_speed_mps) for kRelockStillTime_s: the shuffle is over and the rest of the
//            stance is pinned again, where the blend has brought the foot.
FootLockResult StepFootLock(const SolverSettings& settings, const FootLockInput& input,
                            FootState* state);

}  // namespace footfall::core
