// Foot locking (seed IV-B, the upgrade the seed could not finish): a planted foot's world target
// is pinned so that the foot stops sliding when the body slides.
#pragma once

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "server/core/character_state.h"
#include "server/core/settings.h"

namespace footfall::core {

struct FootLockInput {
  bool grounded = false;           // this frame's rays found ground under the foot
  float contact = 0.0f;            // [0, 1] the contact weight used this frame
  glm::vec3 animated_ankle{0.0f};  // world, meters
  glm::vec3 live_position{0.0f};   // world, meters: this frame's unlocked ik target
  glm::quat live_rotation{1.0f, 0, 0, 0};
  float dt_s = 0.0f;  // seconds since the last frame; <= 0 holds the blend
};

struct FootLockResult {
  glm::vec3 goal_position{0.0f};  // world, meters: the target to use this frame
  glm::quat goal_rotation{1.0f, 0, 0, 0};
  bool locked = false;
  float pin_fraction = 0.0f;  // 1 pinned, (0, 1) blending out of a released pin, 0 live
};

// One frame of the lock state machine of one foot (`state` is that foot's FootState):
//   lock     when settings.foot_lock, the foot is armed, grounded and its contact reaches
//            kLockContact. The pin is this frame's goal (the live target, or the blend in
//            progress), so taking a lock never moves the foot.
//   release  when the contact falls below kUnlockContact (lift-off), or the animated ankle drifts
//            horizontally more than lock_release_distance_m from where it was when the lock was
//            taken (the body slid too far from a pinned foot: the leg would stretch or cross), or
//            foot_lock is switched off. Horizontal only: a heel rising at toe-off is not a slide.
//   blend    after a release the goal goes from the pin to the live target over
//            lock_blend_time_s (smoothstep, slerp), so a release never pops; 0 s switches at once.
//   re-arm   a foot released by drift locks again only after it lifted off (contact below
//            kUnlockContact): no lock-slide-lock stutter within one stance.
FootLockResult StepFootLock(const SolverSettings& settings, const FootLockInput& input,
                            FootState* state);

}  // namespace footfall::core
