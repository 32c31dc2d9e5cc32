// SolverSettings: every tunable of the foot placement solver, with unit, range and a default
// that works for a 1.8 m human. Mirrors footfall.v1.SolverSettings field for field (the service
// ring applies a proto's set fields on top of a base: defaults < stream < character).
// Ranges: [a, b] closed, (a, b] open below; Validate() enforces every one (NaN fails all).
#pragma once

#include <cstdint>

#include "server/core/ground_query.h"
#include "server/core/status.h"

namespace footfall::core {

enum class Algorithm : uint8_t {
  kAnkle,  // seed III-B: ray under the ankle
  kToes,   // seed III-C: ray under the toe base, ankle reconstructed from the toe target; a foot
           // sent without a toe position uses kAnkle
};

struct SolverSettings {
  Algorithm algorithm = Algorithm::kToes;
  float foot_height_m = 0.08f;            // [0, 0.5] ankle joint above the sole
  float toe_height_m = 0.03f;             // [0, 0.5] toe-base joint above the sole
  float ray_start_above_m = 0.5f;         // (0, 5] foot rays start this far above the joint
  float ray_length_below_m = 0.6f;        // (0, 5] and reach this far below it
  uint32_t ik_layer_mask = kAllLayers;    // layers the foot rays see
  bool foot_lock = true;                  // pin planted feet (stateful step only)
  uint32_t body_layer_mask = kAllLayers;  // layers the root / step probe sees
  // {1, 3, 5} rays per foot: 1 the seed's single ray, 3 heel + two ball rays, 5 reference +
  // heel + ball + two sides. Also sets the capsule footprint: 1 ray at the root for 1, the root
  // and four rays at capsule_radius_m for 3 and 5.
  uint32_t probe_count = 5;
  // Footprint in the foot's flattened frame, relative to the ankle whatever the algorithm, so
  // that every ray lies under the sole; meters [0, 0.5]. The reference ray stays under the
  // reference joint (the ankle, or the toe base for the toes algorithm). Defaults for a 1.8 m
  // human, whose heel ends ~6 cm behind the ankle, toe base ~12 cm and toe tip ~18 cm ahead.
  float probe_heel_offset_m = 0.05f;   // heel ray this far behind the ankle
  float probe_ball_offset_m = 0.13f;   // ball ray this far ahead of the ankle (about the toe base)
  float probe_side_offset_m = 0.045f;  // side rays this far to each side, at mid-foot (halfway
                                       // between the heel and ball rays)
  float max_foot_angle_deg = 45.0f;    // [0, 89] largest foot tilt from +Y
  // [0, 1000] Hz, natural frequency of the critically damped smoothing of foot targets, weights
  // and pelvis on a stream (omega = 2 pi f; 20 Hz settles a step in ~46 ms); 0 = off.
  float smoothing_hz = 20.0f;
  // (0, 2] m: a locked foot is released when the animated reference joint (the ankle, or the toe
  // base for the toes algorithm) drifts this far horizontally from where it was when the lock
  // was taken.
  float lock_release_distance_m = 0.15f;
  float lock_blend_time_s = 0.15f;    // [0, 2] blend from a released pin to the live target
  bool pelvis = true;                 // compute a pelvis offset
  float pelvis_max_offset_m = 0.35f;  // [0, 1] m, largest lowering of the pelvis
  float pelvis_max_speed_mps = 1.5f;  // (0, 20] m/s, largest pelvis speed on a stream
  // [0, 2] m. The seed's yo-yo guard: a rise ahead below it is not a step. Also the height
  // difference below which footprint hits count as one surface (rough ground is averaged;
  // above it, a step: the foot rests on the higher one).
  float step_min_height_m = 0.05f;
  // (step_min_height_m, 2] m. The tallest climbable step. Also the ceiling rule: a foot ray hit
  // higher than this above the animated sole (a capsule ray hit this far above the root) is a
  // ceiling or an overhang, not ground, and the ray is re-cast from under it.
  float step_max_height_m = 0.45f;
  bool plant_prediction = true;  // predict where swinging feet land
  // Derived contact (contact.h): a sole point (heel, ball, front) is down while it is at most
  // contact_height_m above the animation's floor and moves horizontally at most
  // contact_speed_mps, not down from the release values on, smoothstep between; the foot's
  // contact is its most planted point's.
  float contact_height_m = 0.03f;          // [0, 1] m, full derived contact up to this sole height
  float contact_release_height_m = 0.05f;  // (contact_height_m, 2] m, none from this one on
  float contact_speed_mps = 0.2f;  // [0, 20] m/s, full derived contact up to this point speed
  float contact_release_speed_mps = 0.4f;  // (contact_speed_mps, 50] m/s, none from this one on
  float capsule_radius_m = 0.3f;           // (0, 2] m, the capsule footprint and least look-ahead
  float step_look_ahead_s = 0.25f;         // [0, 2] s of travel at the current speed
  // (0, 3] m hip to sole, fully stretched: the hip is estimated at root + up * leg_length_m,
  // and targets the leg cannot reach fade out (contact.h ReachWeight).
  float leg_length_m = 0.95f;
  // (0, 20] m/s. While a foot is planted (contact >= 0.5) on a stream with smoothing on, its
  // smoothed correction moves toward a new ground target no faster than this, so the target
  // jumping a riser under a sliding planted foot on stairs glides instead of jittering. Never
  // upward out of the ground: a correction that lifts a sole out of it is immediate.
  float planted_max_speed_mps = 1.0f;

  // Checks every range above. The message names the field and the value, e.g.
  // "foot_height_m is 7 (must be within [0, 0.5])". `prefix` is prepended to the field name
  // ("settings." or "characters[3].settings.").
  Status Validate(const char* prefix = "") const;
};

}  // namespace footfall::core
