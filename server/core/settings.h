// SolverSettings: every tunable of the foot placement solver, with unit, range and a default
// that works for a 1.8 m human. Mirrors footfall.v1.SolverSettings field for field (the service
// ring applies a proto's set fields on top of a base: defaults < stream < character).
#pragma once

#include <cstdint>

#include "server/core/ground_query.h"
#include "server/core/status.h"

namespace footfall::core {

enum class Algorithm : uint8_t {
  kAnkle,  // seed III-B: ray under the ankle
  kToes,   // seed III-C: ray under the toe base, ankle reconstructed from the toe target
};

struct SolverSettings {
  Algorithm algorithm = Algorithm::kToes;
  float foot_height_m = 0.08f;          // [0, 0.5] ankle joint above the sole
  float toe_height_m = 0.03f;           // [0, 0.5] toe-base joint above the sole
  float ray_start_above_m = 0.5f;       // (0, 5] foot rays start this far above the joint
  float ray_length_below_m = 0.6f;      // (0, 5] and reach this far below it
  uint32_t ik_layer_mask = kAllLayers;  // layers the foot rays see
  bool foot_lock = true;                // pin planted feet (stateful step only)
  uint32_t body_layer_mask = kAllLayers;  // layers the root / step probe sees
  uint32_t probe_count = 5;             // {1, 3, 5} rays per foot
  float probe_heel_offset_m = 0.07f;    // [0, 0.5] heel ray behind the reference point
  float probe_ball_offset_m = 0.08f;    // [0, 0.5] ball ray ahead of it
  float probe_side_offset_m = 0.045f;   // [0, 0.5] side rays to each side
  float max_foot_angle_deg = 45.0f;     // [0, 89] largest foot tilt from +Y
  float smoothing_hz = 20.0f;           // [0, 1000] critically damped; 0 = off
  float lock_release_distance_m = 0.15f;  // (0, 2] animated drift that releases a lock
  float lock_blend_time_s = 0.15f;      // [0, 2] blend from a released pin to the live target
  bool pelvis = true;                   // compute a pelvis offset
  float pelvis_max_offset_m = 0.35f;    // [0, 1]
  float pelvis_max_speed_mps = 1.5f;    // (0, 20]
  float step_min_height_m = 0.05f;      // [0, 2] the seed's yo-yo guard
  float step_max_height_m = 0.45f;      // (min, 2]
  bool plant_prediction = true;
  float contact_height_m = 0.04f;       // [0, 1] full derived contact below this sole height
  float contact_release_height_m = 0.12f;  // (contact_height_m, 2] none above it
  float contact_speed_mps = 0.35f;      // [0, 20] full derived contact below this foot speed
  float contact_release_speed_mps = 1.2f;  // (contact_speed_mps, 50] none above it
  float capsule_radius_m = 0.3f;        // (0, 2]
  float step_look_ahead_s = 0.25f;      // [0, 2]
  float leg_length_m = 0.95f;           // (0, 3] hip to sole, fully stretched

  // Checks every range above. The message names the field and the value, e.g.
  // "foot_height_m is 7 (must be within [0, 0.5])". `prefix` is prepended to the field name
  // ("settings." or "characters[3].settings.").
  Status Validate(const char* prefix = "") const;
};

}  // namespace footfall::core
