#include "server/core/foot_lock.h"

#include <algorithm>
#include <glm/geometric.hpp>

#include "server/core/contact.h"

namespace footfall::core {

FootLockResult StepFootLock(const SolverSettings& settings, const FootLockInput& input,
                            FootState* state) {
  if (input.contact < kUnlockContact) {
    state->lock_armed = true;
    state->drift_released = false;
  } else if (state->drift_released && !state->locked) {
    const bool still =
        input.reference_speed_mps >= 0.0f && input.reference_speed_mps < settings.contact_speed_mps;
    state->still_time_s = still ? state->still_time_s + std::max(0.0f, input.dt_s) : 0.0f;
    if (state->still_time_s >= kRelockStillTime_s) {
      state->lock_armed = true;
      state->drift_released = false;
    }
  }

  bool released_now = false;
  if (state->locked) {
    const glm::vec3 drift = input.animated_reference - state->lock_animated_reference;
    const float horizontal_drift = glm::length(glm::vec3(drift.x, 0.0f, drift.z));
    const bool lifted = input.contact < kUnlockContact;
    if (!settings.foot_lock || lifted || horizontal_drift > settings.lock_release_distance_m) {
      state->locked = false;
      state->drift_released = settings.foot_lock && !lifted;
      state->still_time_s = 0.0f;
      state->release_position = state->lock_position;
      state->release_rotation = state->lock_rotation;
      state->release_blend = 1.0f;
      released_now = true;
    }
  }
  // The blend starts at 1 on the release frame itself (goal == pin: continuous) and runs down
  // over lock_blend_time_s from the next frame on.
  if (!released_now && state->release_blend > 0.0f && input.dt_s > 0.0f) {
    state->release_blend =
        settings.lock_blend_time_s > 0.0f
            ? std::max(0.0f, state->release_blend - input.dt_s / settings.lock_blend_time_s)
            : 0.0f;
  }

  FootLockResult result;
  if (state->locked) {
    result.goal_position = state->lock_position;
    result.goal_rotation = state->lock_rotation;
    result.pin_fraction = 1.0f;
  } else if (state->release_blend > 0.0f) {
    const float s = Smoothstep(0.0f, 1.0f, state->release_blend);
    result.goal_position = glm::mix(input.live_position, state->release_position, s);
    result.goal_rotation =
        glm::normalize(glm::slerp(input.live_rotation, state->release_rotation, s));
    result.pin_fraction = s;
  } else {
    result.goal_position = input.live_position;
    result.goal_rotation = input.live_rotation;
  }

  // A lock is taken only on a foot measured still over the last frame: never on a first frame
  // (a T-pose, a spawn), whose next frame may put the animated foot anywhere.
  const bool measured_still =
      input.reference_speed_mps >= 0.0f && input.reference_speed_mps < kMaxLockSpeed_mps;
  if (settings.foot_lock && !state->locked && !released_now && state->lock_armed &&
      input.grounded && input.contact >= kLockContact && measured_still) {
    state->locked = true;
    state->lock_armed = false;
    state->lock_position = result.goal_position;
    state->lock_rotation = result.goal_rotation;
    state->lock_animated_reference = input.animated_reference;
    state->release_blend = 0.0f;
    result.pin_fraction = 1.0f;
    result.taken = true;
  }
  result.locked = state->locked;
  return result;
}

}  // namespace footfall::core
