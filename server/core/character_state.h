// Per-character solver state carried across the frames of one stream (the stateful step of
// SolveCharacter). Owned by the stream's Session, keyed by character_id; one character's state
// must not be used by two concurrent SolveCharacter calls. A default-constructed state is a first
// frame: nothing is smoothed and nothing is locked yet.
#pragma once

#include <array>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <vector>

namespace footfall::core {

// One foot. All positions world space, meters; rotations unit.
struct FootState {
  bool initialized = false;  // false: the next frame snaps (no history)
  // Foot lock (foot_lock.h).
  bool locked = false;
  glm::vec3 lock_position{0.0f};            // pinned reference-joint target (ankle or toe base)
  glm::quat lock_rotation{1.0f, 0, 0, 0};   // pinned ground rotation (no heel lift)
  glm::vec3 lock_animated_reference{0.0f};  // animated reference joint when the lock was taken
  float release_blend = 0.0f;               // [0, 1] 1 = fully on the released pin
  glm::vec3 release_position{0.0f};         // the pin being blended out of
  glm::quat release_rotation{1.0f, 0, 0, 0};
  bool lock_armed = true;       // a new lock may be taken (re-armed at lift-off)
  bool drift_released = false;  // the last release was by drift, within a stance
  float still_time_s = 0.0f;    // since a drift release: how long the animated foot was still
  // Smoothing (smoothing.h), of the reference joint's target and the ground rotation (the
  // animation's heel lift is composed on after it). The smoothed output is goal + residual; the
  // residual absorbs every jump of the goal that the animation did not make and decays as a
  // critically damped spring.
  glm::vec3 smoothed_position{0.0f};              // last output reference-joint target
  glm::vec3 smoothed_velocity_mps{0.0f};          // rate of the position residual (output - goal)
  glm::quat smoothed_rotation{1.0f, 0, 0, 0};     // last output ground rotation
  glm::vec3 smoothed_angular_velocity_rps{0.0f};  // rate of the rotation residual, rad/s
  glm::vec3 goal_position{0.0f};                  // last unsmoothed goal (pin, blend or live)
  glm::quat goal_rotation{1.0f, 0, 0, 0};
  float smoothed_weight = 0.0f;        // [0, 1] last smoothed ground factor or weight
  float weight_velocity_per_s = 0.0f;  // its rate
  float weight_goal = 0.0f;            // last unsmoothed value it follows
  // Planted where the engine showed it (solver_stages.h PlantWhereSeen), above its goal: it
  // settles down onto the goal at the smoothing's pace, not the planted rate limit's.
  bool settling = false;
  // Animation history (speed for derived contact, vertical speed for plant prediction).
  glm::vec3 previous_ankle{0.0f};              // animated ankle of the last frame
  glm::vec3 previous_reference{0.0f};          // animated reference joint of the last frame
  glm::quat previous_rotation{1.0f, 0, 0, 0};  // animated ankle rotation of the last frame
  bool derived_planted = false;                // derived contact was >= 0.5 (or held through a gap)
  float derived_gap_s = 0.0f;  // how long it has been below 0.5 while planted, seconds
  std::array<glm::vec3, 3> previous_sole{};  // animated sole points of the last frame
                                             // (contact.h ContactPoints: heel, ball, front)
  std::array<glm::vec3, 3> before_sole{};    // and of the frame before it
  float before_dt_s = 0.0f;                  // the step between those two; 0: unknown
  // Moving ground (solver_stages.h RideGround): the part this foot rides (0: none; the lock's
  // part while locked, else the part under it) and where that part stood last frame (world).
  uint32_t ride_part_id = 0;
  glm::vec3 ride_position{0.0f};
  glm::quat ride_rotation{1.0f, 0, 0, 0};
};

// One character. Reset (all feet uninitialized, pelvis zero) when the foot count changes or a
// frame does not follow the last one (continuity.h).
struct CharacterState {
  bool initialized = false;
  double last_time_s = 0.0;            // time_s of the last step, seconds
  glm::vec3 last_root_position{0.0f};  // root of the last step, world, meters (continuity.h)
  std::vector<FootState> feet;         // resized to the input's foot count
  glm::vec3 pelvis_offset{0.0f};       // smoothed, world, meters
  glm::vec3 pelvis_velocity_mps{0.0f};
  float pelvis_goal_m = 0.0f;  // last unsmoothed pelvis offset (Y), meters
};

}  // namespace footfall::core
