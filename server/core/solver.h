// The foot placement solver: one character at a time, against one GroundQuery.
//
//   SolveCharacter(ground, settings, input, /*state=*/nullptr, &out)   stateless (Correct RPC)
//   SolveCharacter(ground, settings, input, &state, &out)              a stream's step function
//
// Thread-safety: SolveCharacter is reentrant; different characters may be solved on different
// threads at once. A CharacterState belongs to one character and must not be shared between
// concurrent calls.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "server/core/ground_query.h"
#include "server/core/settings.h"

namespace footfall::core {

// One animated foot (the animation's IK goal), world space.
struct FootInput {
  glm::vec3 ankle_position{0.0f};              // meters
  glm::quat ankle_rotation{1.0f, 0, 0, 0};     // unit; local +Z forward, +Y up
  std::optional<glm::vec3> toe_position;       // meters; the toe-base joint
  std::optional<float> contact_weight;         // [0, 1] animation curve; unset = derive
};

struct CharacterInput {
  uint64_t character_id = 0;
  glm::vec3 root_position{0.0f};               // capsule bottom center, world, meters
  glm::quat root_rotation{1.0f, 0, 0, 0};      // unit
  glm::vec3 root_velocity_mps{0.0f};           // world, meters per second
  std::span<const FootInput> feet;             // any number of legs
  double time_s = 0.0;                         // frame clock, seconds (stateful step only)
};

struct FootOutput {
  glm::vec3 ik_position{0.0f};                 // world, meters: the ankle IK goal
  glm::quat ik_rotation{1.0f, 0, 0, 0};        // unit
  float position_weight = 0.0f;                // [0, 1]
  float rotation_weight = 0.0f;                // [0, 1]
  bool grounded = false;                       // ground within the ray range on the IK layers
  glm::vec3 ground_point{0.0f};                // world, meters: where the sole meets the ground
  glm::vec3 ground_normal{0.0f, 1.0f, 0.0f};   // world, unit (fitted plane)
  uint32_t ground_layer = 0;
  bool locked = false;
  float contact_weight = 0.0f;                 // [0, 1] the one used (given or derived)
  bool plant_predicted = false;
  glm::vec3 plant_point{0.0f};                 // world, meters
  glm::vec3 plant_normal{0.0f, 1.0f, 0.0f};    // world, unit
  float plant_time_s = 0.0f;                   // seconds until the predicted plant
};

enum class SurfaceClass : uint8_t { kNone, kFlat, kSlope, kStairs };

// What lies under and ahead of the character's capsule on the body layers (seed II-C).
struct GroundProbe {
  bool grounded = false;
  float ground_height_m = 0.0f;                // world Y under the capsule center, meters
  glm::vec3 ground_normal{0.0f, 1.0f, 0.0f};   // world, unit
  uint32_t ground_layer = 0;
  SurfaceClass surface = SurfaceClass::kNone;
  float slope_deg = 0.0f;                      // degrees from horizontal
  bool step_ahead = false;
  float step_height_m = 0.0f;                  // rise ahead above the current ground, meters
  bool step_climbable = false;                 // step_min_height_m < rise < step_max_height_m
};

struct CharacterOutput {
  glm::vec3 pelvis_offset{0.0f};               // world, meters: add to the hips
  std::vector<FootOutput> feet;                // same order as the input
  GroundProbe ground;
};

// Per-foot state carried across frames of one stream.
struct FootState {
  bool initialized = false;
  bool locked = false;
  glm::vec3 lock_position{0.0f};               // world, meters: pinned ik target
  glm::quat lock_rotation{1.0f, 0, 0, 0};
  glm::vec3 lock_animated_ankle{0.0f};         // animated ankle when the lock was taken
  float release_blend = 0.0f;                  // [0, 1] 1 = fully on the released pin
  glm::vec3 release_position{0.0f};            // the pin being blended out of
  glm::quat release_rotation{1.0f, 0, 0, 0};
  glm::vec3 smoothed_position{0.0f};           // critically damped state, world, meters
  glm::vec3 smoothed_velocity_mps{0.0f};
  glm::quat smoothed_rotation{1.0f, 0, 0, 0};
  glm::vec3 previous_ankle{0.0f};              // animated ankle of the last frame, meters
  float smoothed_weight = 0.0f;
};

// Per-character state carried across frames of one stream (keyed by character_id).
struct CharacterState {
  bool initialized = false;
  double last_time_s = 0.0;                    // time_s of the last step
  std::vector<FootState> feet;                 // resized to the input's foot count
  glm::vec3 pelvis_offset{0.0f};               // smoothed, world, meters
  glm::vec3 pelvis_velocity_mps{0.0f};
};

// Solves one character. `settings` must have passed Validate(); `input` must be finite with unit
// quaternions (the service validates at its boundary). `state == nullptr`: stateless (no lock,
// no smoothing). Never throws, never allocates when `out` already has capacity for the feet.
void SolveCharacter(const GroundQuery& ground, const SolverSettings& settings,
                    const CharacterInput& input, CharacterState* state, CharacterOutput* out);

}  // namespace footfall::core
