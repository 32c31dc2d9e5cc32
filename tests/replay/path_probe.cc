#include "tests/replay/path_probe.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

namespace footfall::replay {

namespace {

// A cheap first pass over every 10th frame: ground under the hips (body layers) and the ankles
// (IK layers), no rise above the step height between samples, no foot over a ledge.
bool QuickCheck(const core::GroundQuery& level, const FootClip& clip, const PathSearch& search,
                const PlacementOptions& options, std::vector<core::GroundRay>* rays,
                std::vector<core::GroundHit>* hits) {
  const PlacedWalk frame = ClipTransform(clip, options);
  rays->clear();
  constexpr size_t kStride = 10;
  for (size_t f = 0; f < clip.frames.size(); f += kStride) {
    const ClipFrame& cf = clip.frames[f];
    for (const glm::vec3& p : {cf.hips_m, cf.feet[kLeft].ankle_m, cf.feet[kRight].ankle_m}) {
      const glm::vec3 w = ClipToWorld(frame, clip, p, 0.0f);
      rays->push_back(
          {.origin = {w.x, options.start_m.y + kFirstProbeAbove_m, w.z},
           .direction = {0.0f, -1.0f, 0.0f},
           .max_distance_m = kFirstProbeAbove_m + 50.0f,
           .layer_mask = p == cf.hips_m ? search.body_layer_mask : search.ik_layer_mask});
    }
  }
  hits->resize(rays->size());
  level.CastRays(*rays, *hits);
  float previous = 0.0f;
  for (size_t i = 0; i < hits->size(); i += 3) {
    for (size_t k = 0; k < 3; ++k) {
      if (!(*hits)[i + k].hit || (*hits)[i + k].normal.y < 0.5f) return false;
    }
    const float root = (*hits)[i].point.y;
    if (i > 0 && std::abs(root - previous) > options.step_max_height_m) return false;
    for (size_t k = 1; k < 3; ++k) {
      if (std::abs((*hits)[i + k].point.y - root) > kMaxFootDrop_m) return false;
    }
    previous = root;
  }
  return true;
}

}  // namespace

std::optional<PathCandidate> EvaluatePath(const core::GroundQuery& level, const FootClip& clip,
                                          const PathSearch& search, float x, float z,
                                          float heading_deg) {
  std::vector<core::GroundRay> rays;
  std::vector<core::GroundHit> hits;
  PlacementOptions options;
  const float top =
      std::isnan(search.probe_from_y_m) ? search.bounds_max_m.y : search.probe_from_y_m;
  options.start_m = {x, top - kFirstProbeAbove_m, z};
  options.heading_deg = heading_deg;
  options.body_layer_mask = search.body_layer_mask;
  if (!QuickCheck(level, clip, search, options, &rays, &hits)) return std::nullopt;
  const PlacedWalk walk = PlaceClip(clip, level, options);
  if (walk.blocked_frames > 0 || walk.airborne_frames > 0 || walk.ungrounded_frames > 0) {
    return std::nullopt;
  }
  rays.clear();
  for (const PlacedFrame& f : walk.frames) {
    for (const ClipFootPose& foot : f.feet) {
      rays.push_back({.origin = {foot.ankle_m.x, f.root_m.y + 1.0f, foot.ankle_m.z},
                      .direction = {0.0f, -1.0f, 0.0f},
                      .max_distance_m = 1.0f + 2.0f * kMaxFootDrop_m,
                      .layer_mask = search.ik_layer_mask});
    }
  }
  hits.resize(rays.size());
  level.CastRays(rays, hits);
  double sum = 0.0;
  for (size_t i = 0; i < hits.size(); ++i) {
    const float root_y = walk.frames[i / kFeet].root_m.y;
    if (!hits[i].hit || std::abs(hits[i].point.y - root_y) > kMaxFootDrop_m) return std::nullopt;
    sum += std::abs(hits[i].point.y - root_y);
  }
  float root_lo = 1e9f, root_hi = -1e9f;
  for (const PlacedFrame& f : walk.frames) {
    root_lo = std::min(root_lo, f.root_m.y);
    root_hi = std::max(root_hi, f.root_m.y);
  }
  PathCandidate c;
  c.start_m = {x, walk.frames.front().root_m.y, z};
  c.heading_deg = heading_deg;
  c.unevenness_m = static_cast<float>(sum / static_cast<double>(hits.size()));
  c.rise_m = root_hi - root_lo;
  return c;
}

std::vector<PathCandidate> FindWalkablePaths(const core::GroundQuery& level, const FootClip& clip,
                                             const PathSearch& search) {
  std::vector<PathCandidate> found;
  const glm::vec3 lo = search.bounds_min_m + glm::vec3(search.margin_m);
  const glm::vec3 hi = search.bounds_max_m - glm::vec3(search.margin_m);
  for (float x = lo.x; x <= hi.x; x += search.grid_step_m) {
    for (float z = lo.z; z <= hi.z; z += search.grid_step_m) {
      for (float heading = 0.0f; heading < 360.0f; heading += search.heading_step_deg) {
        if (auto c = EvaluatePath(level, clip, search, x, z, heading)) found.push_back(*c);
      }
    }
  }
  std::stable_sort(found.begin(), found.end(), [](const PathCandidate& a, const PathCandidate& b) {
    return a.unevenness_m > b.unevenness_m;
  });
  if (found.size() > search.max_results) found.resize(search.max_results);
  return found;
}

std::vector<PathCandidate> FindRandomPaths(const core::GroundQuery& level, const FootClip& clip,
                                           const PathSearch& search, size_t count, uint32_t seed,
                                           size_t max_attempts) {
  std::vector<PathCandidate> found;
  // A small deterministic generator (splitmix32): the same paths on every machine.
  uint32_t state = seed * 0x9E3779B9u + 1u;
  const auto next01 = [&state] {
    uint32_t z = (state += 0x9E3779B9u);
    z = (z ^ (z >> 16)) * 0x85EBCA6Bu;
    z = (z ^ (z >> 13)) * 0xC2B2AE35u;
    z ^= z >> 16;
    return static_cast<float>(z >> 8) / static_cast<float>(1u << 24);
  };
  const glm::vec3 lo = search.bounds_min_m + glm::vec3(search.margin_m);
  const glm::vec3 hi = search.bounds_max_m - glm::vec3(search.margin_m);
  for (size_t attempt = 0; attempt < max_attempts && found.size() < count; ++attempt) {
    const float x = lo.x + (hi.x - lo.x) * next01();
    const float z = lo.z + (hi.z - lo.z) * next01();
    const float heading = std::floor(360.0f * next01());
    bool apart = true;
    for (const PathCandidate& c : found) {
      const float d = std::hypot(c.start_m.x - x, c.start_m.z - z);
      const float turn = std::abs(std::remainder(c.heading_deg - heading, 360.0f));
      apart = apart && (d >= kMinPathSeparation_m || turn >= kMinPathTurn_deg);
    }
    if (!apart) continue;
    if (auto c = EvaluatePath(level, clip, search, x, z, heading)) found.push_back(*c);
  }
  return found;
}

}  // namespace footfall::replay
