// Finding a walkable straight path for a clip on a real level (nav_test.obj, the jungle), so the
// scenarios' start points and headings are chosen by measurement, not by eye.
//
// Candidates: start points on a grid of `grid_step_m` over the level's bounds (inset by
// `margin_m`), headings every `heading_step_deg`. A candidate is walkable when the capsule
// controller (placement.h) places the whole clip without a wall, a fall or a frame without
// ground, and at every frame the ground under both animated ankles (IK layers) lies within
// kMaxFootDrop_m of the root (no foot over a ledge). Walkable candidates are scored by how uneven
// the ground under the feet is relative to the body (mean |ground under the ankle - root| over
// frames and feet, meters): the path that asks most of foot placement while still walkable.
#pragma once

#include <cmath>
#include <cstdint>
#include <glm/vec3.hpp>
#include <limits>
#include <optional>
#include <vector>

#include "server/core/ground_query.h"
#include "tests/replay/clip.h"
#include "tests/replay/placement.h"

namespace footfall::replay {

inline constexpr float kMaxFootDrop_m = 0.5f;

struct PathCandidate {
  glm::vec3 start_m{0.0f};  // y: the ground under the start
  float heading_deg = 0.0f;
  float unevenness_m = 0.0f;  // the score above
  float rise_m = 0.0f;        // root height range along the path, meters
};

struct PathSearch {
  glm::vec3 bounds_min_m{0.0f};
  glm::vec3 bounds_max_m{0.0f};
  float grid_step_m = 1.0f;
  float margin_m = 1.0f;
  float heading_step_deg = 30.0f;
  // The first ground probe of a candidate starts here (world Y): below roofs and canopies to
  // walk the terrain under them. NaN: above the level's bounds.
  float probe_from_y_m = std::numeric_limits<float>::quiet_NaN();
  uint32_t ik_layer_mask = core::kAllLayers;
  uint32_t body_layer_mask = core::kAllLayers;
  size_t max_results = 10;
};

// One candidate: the clip started with its hips over (x, z) walking toward heading_deg, placed
// by the capsule controller; nullopt when it is not walkable (the rules above).
std::optional<PathCandidate> EvaluatePath(const core::GroundQuery& level, const FootClip& clip,
                                          const PathSearch& search, float x, float z,
                                          float heading_deg);

// Random paths apart from each other (starts at least kMinPathSeparation_m apart, or headings at
// least kMinPathTurn_deg apart).
inline constexpr float kMinPathSeparation_m = 1.0f;
inline constexpr float kMinPathTurn_deg = 30.0f;

// Up to `count` walkable paths drawn at random: starts uniform over the bounds inset by
// margin_m, whole-degree headings uniform over [0, 360), at most `max_attempts` candidates tried
// (grid_step_m, heading_step_deg and max_results are not used). Deterministic for a seed, on
// every machine.
std::vector<PathCandidate> FindRandomPaths(const core::GroundQuery& level, const FootClip& clip,
                                           const PathSearch& search, size_t count, uint32_t seed,
                                           size_t max_attempts = 400);

// Best first. Deterministic (grid order breaks ties).
std::vector<PathCandidate> FindWalkablePaths(const core::GroundQuery& level, const FootClip& clip,
                                             const PathSearch& search);

}  // namespace footfall::replay
