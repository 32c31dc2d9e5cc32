// The foot placement solver: one character at a time, against one GroundQuery.
//
//   SolveCharacter(ground, settings, input, /*state=*/nullptr, &out)   stateless (Correct RPC)
//   SolveCharacter(ground, settings, input, &state, &out)              a stream's step function
//
// Per frame and character it casts every ray it needs in one GroundQuery::CastRays call: the
// footprint rays of every foot (probe_count each, ik_layer_mask) and the capsule probe (body
// rays on body_layer_mask, the same rays on ik_layer_mask when the masks differ, one ray ahead
// along the velocity). A second call is made only when needed: rays that hit a ceiling are
// re-cast from under it, and swinging feet cast their plant prediction ray once their height
// above the ground is known.
//
// Thread-safety: SolveCharacter is reentrant; different characters may be solved on different
// threads at once. A CharacterState belongs to one character and must not be shared between
// concurrent calls.
#pragma once

#include <cstdint>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <optional>
#include <span>
#include <vector>

#include "server/core/character_state.h"
#include "server/core/ground_query.h"
#include "server/core/settings.h"

namespace footfall::core {

// One animated foot (the animation's IK goal), world space.
struct FootInput {
  glm::vec3 ankle_position{0.0f};           // meters
  glm::quat ankle_rotation{1.0f, 0, 0, 0};  // unit; local +Z forward, +Y up
  std::optional<glm::vec3> toe_position;    // meters; the toe-base joint (toes algorithm;
                                            // without it that foot uses the ankle algorithm)
  std::optional<float> contact_weight;      // [0, 1] animation curve; unset = derive
  std::optional<glm::vec3> hip_position;    // meters; the animated hip joint (reach, pelvis)
  std::optional<float> leg_length_m;        // (0, 3] m thigh + shin; unset: settings'
                                            // leg_length_m - foot_height_m
};

struct CharacterInput {
  uint64_t character_id = 0;
  glm::vec3 root_position{0.0f};           // capsule bottom center, world, meters
  glm::quat root_rotation{1.0f, 0, 0, 0};  // unit
  glm::vec3 root_velocity_mps{0.0f};       // world, meters per second
  std::span<const FootInput> feet;         // any number of legs
  double time_s = 0.0;                     // frame clock, seconds (stateful step only)
};

struct FootOutput {
  glm::vec3 ik_position{0.0f};                // world, meters: the ankle IK goal
  glm::quat ik_rotation{1.0f, 0, 0, 0};       // unit
  float position_weight = 0.0f;               // [0, 1]
  float rotation_weight = 0.0f;               // [0, 1] (equal to position_weight)
  bool grounded = false;                      // ground within the ray range on the IK layers
  glm::vec3 ground_point{0.0f};               // world, meters: where the sole meets the ground
                                              // under the reference joint (ankle or toe base);
                                              // not grounded: the animated sole point
  glm::vec3 ground_normal{0.0f, 1.0f, 0.0f};  // world, unit (fitted plane, before tilt clamp)
  uint32_t ground_layer = 0;
  bool locked = false;
  float contact_weight = 0.0f;  // [0, 1] the one used (given or derived)
  bool plant_predicted = false;
  glm::vec3 plant_point{0.0f};               // world, meters: ground under the landing
  glm::vec3 plant_normal{0.0f, 1.0f, 0.0f};  // world, unit
  float plant_time_s = 0.0f;                 // seconds until the predicted plant
  // The movable part the foot stands on (0: static ground, or not grounded) and the ground's
  // velocity at ground_point (the part's v + w x r), world, m/s; zero on static ground.
  uint32_t ground_part_id = 0;
  glm::vec3 ground_velocity_mps{0.0f};
};

enum class SurfaceClass : uint8_t { kNone, kFlat, kSlope, kStairs };

// Below this incline (degrees) the ground under a capsule is flat.
inline constexpr float kFlatMaxSlopeDeg = 5.0f;

// What lies under and ahead of the character's capsule on the body layers (seed II-C).
//   Footprint: one ray at the root (probe_count 1) or the root and four rays at
//   capsule_radius_m ahead, behind and to the sides (probe_count 3 or 5), from
//   max(ray_start_above_m, step_max_height_m + 0.05) above the root down to ray_length_below_m
//   below it. Hits higher than step_max_height_m above the root are ceilings, passed through as
//   foot rays pass through them (see SolveCharacter).
//   surface: kNone without ground; kStairs when the footprint shows risers (hits on two surfaces
//   a step apart) on the body layers or on the foot layers (fake stairs: steps for the feet, a
//   ramp for the body), or a climbable step lies ahead; else kSlope from kFlatMaxSlopeDeg, else
//   kFlat. With one ray, fake stairs show as foot-layer and body-layer normals that disagree by
//   more than kFlatMaxSlopeDeg.
//   Step ahead: one ray at max(capsule_radius_m, horizontal speed * step_look_ahead_s) along the
//   horizontal velocity (none below 0.05 m/s). The rise is measured from the ground plane under
//   the root extended ahead, so walking up a uniform slope is not a step.
struct GroundProbe {
  bool grounded = false;                      // some footprint ray found ground
  float ground_height_m = 0.0f;               // world Y under the capsule center, meters (the
                                              // root ray's hit; else the highest support)
  glm::vec3 ground_normal{0.0f, 1.0f, 0.0f};  // world, unit: least squares over the footprint
                                              // (on stairs, the flight's incline)
  uint32_t ground_layer = 0;
  SurfaceClass surface = SurfaceClass::kNone;
  float slope_deg = 0.0f;       // degrees from horizontal, of ground_normal
  bool step_ahead = false;      // rise > step_min_height_m
  float step_height_m = 0.0f;   // signed rise ahead (negative: a step down),
                                // meters; 0 when the ahead ray found nothing
  bool step_climbable = false;  // step_min_height_m < rise < step_max_height_m
};

struct CharacterOutput {
  glm::vec3 pelvis_offset{0.0f};  // world, meters: add to the hips (Y <= 0)
  std::vector<FootOutput> feet;   // same order as the input
  GroundProbe ground;
};

// Solves one character. `settings` must have passed Validate(); `input` must be finite with unit
// quaternions (the service validates at its boundary). `state == nullptr`: stateless (no lock,
// no smoothing, pelvis offset unsmoothed). Never throws; never allocates when `out->feet`
// already has capacity for the feet and (stateful) the state already has the foot count, except
// for characters with more than 64 rays, whose ray buffers are per-thread and only grow.
//
// Per foot (the reference joint is the ankle, or the toe base for the toes algorithm):
//   * Rays go from ray_start_above_m above the reference joint to ray_length_below_m below it:
//     the reference ray under the reference joint, the rest of the footprint (heel, ball, sides)
//     laid out around the ankle (footprint.h), under the sole whatever the algorithm.
//   * Ceiling rule: a hit higher than step_max_height_m above the animated sole is not ground
//     (no step is that high): the slab of a ceiling or an overhang whose top the ray started
//     above. The ray is re-cast from just under that hit (up to four times, through the slab),
//     so a foot under a table still finds the floor; a foot is never raised onto a surface above
//     it. When the rejected hit was a front face, the re-cast starts inside the slab: a back face
//     under it is the slab's far side (a shelf's underside seen from within), not ground, and
//     the ray goes on down. Should nothing lie below (inverted or mixed winding), that back face
//     is taken after all. A ray's first hit is judged by height alone, never by its face.
//   * Grounded: the reference ray hit ground (1 and 5 probes), or two of the three rays hit
//     (3 probes). Not grounded: weight 0 and the animated pose (a hole or a ledge never pulls a
//     foot into the void).
//   * Target: sole point on the support plane (footprint.h) under the reference joint; foot up =
//     plane normal clamped to max_foot_angle_deg; rotation GroundAlignedRotation. Ankle
//     algorithm: ik = sole + up * foot_height_m. Toes algorithm: toe = sole + up * toe_height_m,
//     ik = toe - (ik_rotation * inverse(animated_rotation)) * (toe_animated - ankle_animated).
//   * Weight = contact * ground factor * reach taper (contact.h), where contact is the given
//     curve or DerivedFootContact: the animated heel, ball and front against the animation's
//     floor (the root; the ground under the capsule while the root is airborne) and their
//     horizontal speed (on a stream; the root's vertical speed without history), held through
//     short dips on a stream. With derived contact a foot the animation (moved by the pelvis)
//     puts into the ground gets weight 1 at once.
//   * Reach: with the foot's hip_position and the pelvis on, no answer lies farther than the leg
//     (leg_length_m of the foot, else settings' leg_length_m - foot_height_m) from the hip moved
//     by the pelvis offset: the target is blended back toward the animation as far as needed.
//     Otherwise the reach taper fades a target beyond the estimated hip's reach.
// Stateful only: foot locking (foot_lock.h); critically damped smoothing of the correction
// (smoothing_hz, frame-rate independent, rate-limited by planted_max_speed_mps while planted);
// the pelvis offset smoothed and rate-limited. The first frame, a frame with time_s equal to the
// last one, or a changed foot count snaps (no smoothing, no history); a discontinuity (time_s
// backwards or more than 1 s on, a root or ankle jump: continuity.h) resets the character.
// Pelvis: lowered by max over feet of weight * max(0, animated ankle Y - goal ankle Y, and for a
// foot with hip_position the drop that brings its goal within the leg's reach), at most
// pelvis_max_offset_m; 0 when settings.pelvis is off.
// Plant prediction (plant_prediction on, a foot unlocked with contact below kSwingContact): the
// ground under the reference joint moved by the horizontal root velocity * t, where t is the
// foot's sole height above its ground divided by its descent speed (stream, when it descends
// faster than 0.05 m/s) or by 0.5 m/s, at most 1 s.
// Moving ground (GroundHit.part_id, GroundQuery::FindPart): a foot that stood on a movable part
// last frame has its state (pin, smoothing, animation history) carried by the part's motion since
// then before anything else (it rides translation and rotation, no sliding relative to the part);
// its speeds, the lock's drift and derived contact are then measured relative to the part. Each
// foot answers ground_part_id and ground_velocity_mps at its ground point.
// The work is done in named stages (solver_stages.h), each with its own tests
// (tests/core/stages_test.cc).
void SolveCharacter(const GroundQuery& ground, const SolverSettings& settings,
                    const CharacterInput& input, CharacterState* state, CharacterOutput* out);

}  // namespace footfall::core
