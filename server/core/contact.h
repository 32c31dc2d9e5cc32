// Contact and blend weights (seed III-D): how much of the ground correction a foot gets.
#pragma once

#include <array>
#include <cstddef>
#include <glm/vec3.hpp>
#include <optional>

#include "server/core/settings.h"

namespace footfall::core {

// Contact thresholds, on the contact weight (given or derived), 0..1.
inline constexpr float kLockContact = 0.9f;     // a foot whose contact reaches this plants (locks)
inline constexpr float kUnlockContact = 0.5f;   // below this it has lifted off (lock released)
inline constexpr float kPlantedContact = 0.5f;  // at or above: planted (smoothing rate-limited)
inline constexpr float kSwingContact = 0.5f;    // below this, unlocked: swinging (plant predicted)
// Reach taper, in fractions of leg_length_m past the fully stretched leg: up to the first the
// overreach is left to the IK (the hip is only estimated, and a stretched leg simply stops a
// little short), then the weight fades to 0 at the second (0.095 m and 0.19 m by default).
inline constexpr float kReachSlackFraction = 0.1f;
inline constexpr float kReachFadeFraction = 0.2f;

// Hermite smoothstep: 0 at or below edge0, 1 at or above edge1 (edge1 > edge0), C1 between.
float Smoothstep(float edge0, float edge1, float x);

// The contact of one animated sole point when the request carries no curve (UE5-style plant
// detection): 1 while it is at most contact_height_m above its floor and moves at most
// contact_speed_mps; 0 from contact_release_height_m or contact_release_speed_mps on; smoothstep
// between, the two factors multiplied. DerivedFootContact takes the most planted point's.
//   `sole_height_m`: the point above the animation's floor, meters (negative: the animation
//                    sinks under it, full contact).
//   `speed_mps`:     its horizontal speed, m/s; unset uses the height alone.
float DerivedContactWeight(float sole_height_m, std::optional<float> speed_mps,
                           const SolverSettings& settings);

// The animated sole points derived contact watches, world, meters: the heel (probe_heel_offset_m
// behind the ankle), the ball (under the toe base; under the ankle without one) and the front
// (probe_ball_offset_m ahead of the ankle), each foot_height_m (ball: toe_height_m) under its
// joint along the foot's up.
inline constexpr size_t kContactPoints = 3;
using ContactPoints = std::array<glm::vec3, kContactPoints>;

// A foot's derived contact: the largest DerivedContactWeight over its sole points, each with its
// height above `floor_y_m` (the animation's floor, world Y: SolveCharacter takes the root's height,
// or the ground under the capsule while the root is more than kAirborneHeight_m above it) and its
// horizontal speed since `previous` (nullptr or dt_s <= 0: `fallback_speed_mps`, which the solver
// sets to the root's vertical speed: a falling character's feet fall with it). A foot is in
// contact where one of its points is low and still: a heel strike, a flat stance and a toe-off
// alike; a swing foot brushing low over the floor moves too fast.
//
// The speed of a point is its second-order backward difference when two earlier frames are known
// (`before`, `dt_before_s`: the frame before `previous` and its step): as good an estimate of the
// speed at this frame as a central difference, without the half-frame lag of a first-order one.
float DerivedFootContact(const ContactPoints& points, const ContactPoints* previous, float dt_s,
                         const ContactPoints* before, float dt_before_s, float fallback_speed_mps,
                         float floor_y_m, const SolverSettings& settings);

// Derived contact holds through a dip below 0.5 shorter than this: a heel strike's rebound or a
// capture's jitter splits no stance, so no lock is taken twice, seconds.
inline constexpr float kMaxContactGap_s = 0.02f;

// A root this far above the ground under its capsule is airborne: its feet are measured against
// that ground, not against the root, meters.
inline constexpr float kAirborneHeight_m = 0.1f;

// Reach taper: 1 while the leg can reach `target_ankle` (within the slack above), falling
// smoothly to 0 at kReachFadeFraction * leg_length_m past the reach, so a target the leg cannot
// reach fades out instead of over-stretching the leg.
//   hip:           estimated hip joint, world (the solver uses root + up * leg_length_m + pelvis
//                  offset: the hip of a straight leg standing on the root's ground; the real
//                  hip's sideways offset changes the distance by millimeters).
//   target_ankle:  where the engine will put the ankle: the IK goal blended with its weight
//                  (the pelvis offset is weighted the same way, so the two agree).
//   reach:         max(leg_length_m - foot_height_m, |hip - animated_ankle|): the animated
//                  ankle's own distance counts as reachable, so an error in the hip estimate
//                  never fades a foot where the animation itself puts it.
float ReachWeight(const glm::vec3& hip, const glm::vec3& target_ankle,
                  const glm::vec3& animated_ankle, const SolverSettings& settings);

}  // namespace footfall::core
