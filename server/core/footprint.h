// Footprint probes: where the rays of one foot go, and the ground plane fitted to their hits.
// Pure geometry on hits already cast (the solver casts every ray of a character in one batch).
#pragma once

#include <cstdint>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <span>

#include "server/core/ground_query.h"

namespace footfall::core {

inline constexpr uint32_t kMaxProbesPerFoot = 5;

// Hits whose normal is steeper than this from +Y (y component below ~0.17, about 80 degrees) are
// walls or risers grazed at an edge: they may belong to a support plane but never seed one.
inline constexpr float kMinSupportNormalY = 0.17f;
// Hits closer than this to one plane are always the same surface (float noise, tessellation).
inline constexpr float kMinSameSurfaceTolerance_m = 0.005f;

// The probe pattern of one foot in its ground-projected frame: x along the flattened forward,
// y along the flat lateral axis (the foot's local +X), meters, relative to the ankle whatever the
// algorithm, so that the footprint lies under the sole (the toe base is ~0.12 m ahead of a
// human ankle, the toe tip ~0.18 m: a pattern laid out around the toe base would reach past the
// toes, onto the next tread of a flight of stairs).
//
//                   S+                           H heel   (-heel_offset_m, 0)
//     H ---- A -----+----- R -- B   -> forward   B ball   (+ball_offset_m, 0)
//                   S-                           S sides  (mid-foot, +-side_offset_m)
//     A ankle, R the reference joint (A itself for the ankle algorithm, the toe base for toes)
//
//   1 probe:  the reference ray (the seed exactly).
//   3 probes: heel, ball-left, ball-right (a tripod; no reference ray).
//   5 probes: reference, heel, ball, left, right; the sides at mid-foot, halfway between the heel
//             and ball rays.
// When `has_reference_ray`, index 0 is the ray under the reference joint itself, wherever the
// animation puts it (offsets_m[0] is (0, 0) and not used); every other offset is from the ankle.
struct FootprintLayout {
  uint32_t count = 1;
  bool has_reference_ray = true;
  glm::vec2 offsets_m[kMaxProbesPerFoot] = {};  // (forward, lateral) from the ankle, meters
  uint32_t center_line_mask = ~0u;  // bit i: ray i lies on the sole's center line (no side ray)
};

// `probe_count` in {1, 3, 5} (SolverSettings::Validate). Offsets in meters, >= 0: the heel ray
// behind the ankle, the ball ray ahead of it, the side rays to each side.
FootprintLayout MakeFootprintLayout(uint32_t probe_count, float heel_offset_m, float ball_offset_m,
                                    float side_offset_m);

// The plane a rigid sole rests on, fitted to a foot's (or the capsule's) probe hits.
struct SupportPlane {
  bool found = false;            // at least one usable hit
  glm::vec3 point{0.0f};         // on the plane, vertically under/over the reference point
  glm::vec3 normal{0, 1.0f, 0};  // unit, normal.y > 0 (not tilt-clamped)
  uint32_t layer = 0;            // of the reference hit when it supports, else the seed hit
  uint32_t part_id = 0;          // the movable part of that hit (0: static ground)
  uint32_t support_count = 0;    // hits on the chosen plane
  uint32_t hit_count = 0;        // usable hits in all
  bool other_surfaces = false;   // some usable hit lies off the chosen plane (a step, a riser)
};

// The support rule, robust to step edges, rough ground and ledges:
//  1. Misses (hit == false) are ignored: at a ledge the plane comes from the rays that hit.
//  2. The seed is the highest usable hit (normal not steeper than kMinSupportNormalY) among the
//     rays of `seed_mask` (bit i: hits[i]) when any of them hit, else among all: a step is
//     decided along the sole's center line (reference, heel, ball); a side ray that catches the
//     edge of a step beside the foot tilts the foot on the center line's surface, it does not
//     lift the whole foot onto that step.
//  3. The support set is every hit within `same_surface_tolerance_m` (clamped up to
//     kMinSameSurfaceTolerance_m) of the seed's surface, measured along the mean normal of the
//     walkable hits (one facet's tilt under the seed does not split rough ground in two): a
//     slope is one surface whatever its angle, a step is two.
//       heel on the step, toes over the floor        toes on the step, heel over the floor
//          H  C  B                                          H  C  B
//          |  |  |                                          |  |  |
//       ======+  |  |   <- support: the upper surface        |  +=====
//             |  |  |                                       |  |
//       ------+--x--x--  (C and B rejected, lower)      ----x--+------
//     A rigid sole cannot pass through the higher surface, so it rests on it, flat, on the step
//     edge: it neither sinks into the step nor tilts across the riser. Bumps and gravel lower
//     than the tolerance stay in one set: their tilt is averaged and the sole rests on their tops.
//  4. The plane: least squares (heights against x, z) through the support set when it has three
//     or more points not on one line, lifted along its normal until no support point is above
//     it (a rigid sole rests on the highest points: on a dome the fit passes under its top);
//     through two points: the line between them, with the normal the mean of their normals made
//     perpendicular to it; one point: its own hit normal.
//  5. `point` is the plane's point on the vertical line through `reference` (y ignored).
// `reference_index` is the index of the reference ray in `hits`, or -1 when there is none.
SupportPlane FitSupportPlane(std::span<const GroundHit> hits, const glm::vec3& reference,
                             float same_surface_tolerance_m, int reference_index,
                             uint32_t seed_mask = ~0u);

// Least-squares plane (heights against x, z) through every usable hit, ignoring the support
// rule: the mean incline under a footprint (on stairs, the flight's incline). False when fewer
// than three usable hits or they lie on one line.
bool FitLeastSquaresPlane(std::span<const GroundHit> hits, glm::vec3* point, glm::vec3* normal);

// Height (world Y) of the plane through `point` with unit `normal` (normal.y > 0) at `at`'s x, z.
float PlaneHeightAt(const glm::vec3& point, const glm::vec3& normal, const glm::vec3& at);

}  // namespace footfall::core
