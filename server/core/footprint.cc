#include "server/core/footprint.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>

#include "server/core/conventions.h"

namespace footfall::core {
namespace {

// Least squares y = c.y + a (x - c.x) + b (z - c.z) over the selected points. False when the
// points (projected on the ground) lie on one line or coincide.
bool FitHeightPlane(std::span<const GroundHit> hits, const bool* selected, glm::vec3* point,
                    glm::vec3* normal) {
  glm::vec3 centroid(0.0f);
  uint32_t count = 0;
  for (size_t i = 0; i < hits.size(); ++i) {
    if (!selected[i]) continue;
    centroid += hits[i].point;
    ++count;
  }
  if (count < 3) return false;
  centroid /= static_cast<float>(count);
  float sxx = 0, sxz = 0, szz = 0, sxy = 0, szy = 0;
  for (size_t i = 0; i < hits.size(); ++i) {
    if (!selected[i]) continue;
    const glm::vec3 d = hits[i].point - centroid;
    sxx += d.x * d.x;
    sxz += d.x * d.z;
    szz += d.z * d.z;
    sxy += d.x * d.y;
    szy += d.z * d.y;
  }
  const float det = sxx * szz - sxz * sxz;
  const float scale = (sxx + szz) * (sxx + szz);
  if (!(scale > 0.0f) || det <= 1e-4f * scale) return false;  // collinear in x, z
  const float a = (sxy * szz - szy * sxz) / det;
  const float b = (szy * sxx - sxy * sxz) / det;
  *point = centroid;
  *normal = glm::normalize(glm::vec3(-a, 1.0f, -b));
  return true;
}

// Plane through two hits: contains the segment between them; normal = their mean normal with the
// component along the segment removed.
glm::vec3 TwoPointNormal(const GroundHit& p, const GroundHit& q) {
  glm::vec3 mean = p.normal + q.normal;
  const float mean_length = glm::length(mean);
  mean = mean_length > 1e-6f ? mean / mean_length : kUp;
  const glm::vec3 along = q.point - p.point;
  const float along_length = glm::length(along);
  if (along_length < 1e-6f) return mean;
  const glm::vec3 d = along / along_length;
  const glm::vec3 n = mean - d * glm::dot(mean, d);
  const float n_length = glm::length(n);
  if (n_length < 1e-6f) return mean;
  const glm::vec3 result = n / n_length;
  return result.y >= kMinSupportNormalY ? result : mean;
}

}  // namespace

FootprintLayout MakeFootprintLayout(uint32_t probe_count, float heel_offset_m, float ball_offset_m,
                                    float side_offset_m) {
  FootprintLayout layout;
  const float mid_foot = 0.5f * (ball_offset_m - heel_offset_m);
  switch (probe_count) {
    case 3:
      layout.count = 3;
      layout.has_reference_ray = false;
      layout.offsets_m[0] = {-heel_offset_m, 0.0f};
      layout.offsets_m[1] = {ball_offset_m, side_offset_m};
      layout.offsets_m[2] = {ball_offset_m, -side_offset_m};
      break;
    case 5:
      layout.count = 5;
      layout.offsets_m[0] = {0.0f, 0.0f};
      layout.offsets_m[1] = {-heel_offset_m, 0.0f};
      layout.offsets_m[2] = {ball_offset_m, 0.0f};
      layout.offsets_m[3] = {mid_foot, side_offset_m};
      layout.offsets_m[4] = {mid_foot, -side_offset_m};
      layout.center_line_mask = 0b00111u;  // reference, heel, ball
      break;
    default:  // 1 (validated)
      layout.count = 1;
      layout.offsets_m[0] = {0.0f, 0.0f};
      break;
  }
  return layout;
}

float PlaneHeightAt(const glm::vec3& point, const glm::vec3& normal, const glm::vec3& at) {
  return point.y - (normal.x * (at.x - point.x) + normal.z * (at.z - point.z)) / normal.y;
}

SupportPlane FitSupportPlane(std::span<const GroundHit> hits, const glm::vec3& reference,
                             float same_surface_tolerance_m, int reference_index,
                             uint32_t seed_mask) {
  SupportPlane plane;
  if (hits.size() == 1) {  // one ray (the seed's algorithm): its hit is the plane
    if (!hits[0].hit) return plane;
    plane.found = true;
    plane.hit_count = plane.support_count = 1;
    plane.normal = hits[0].normal.y >= kMinSupportNormalY ? hits[0].normal : kUp;
    plane.point =
        glm::vec3(reference.x, PlaneHeightAt(hits[0].point, plane.normal, reference), reference.z);
    plane.layer = hits[0].layer;
    plane.part_id = hits[0].part_id;
    return plane;
  }
  constexpr size_t kMaxHits = 16;
  const size_t n = std::min(hits.size(), kMaxHits);
  int seed = -1;
  float seed_y = -std::numeric_limits<float>::infinity();
  int steep_seed = -1;
  float steep_seed_y = -std::numeric_limits<float>::infinity();
  glm::vec3 normal_sum(0.0f);  // of the walkable hits
  bool masked_hit = false;     // some ray of seed_mask hit walkable ground
  for (size_t i = 0; i < n; ++i) {
    masked_hit = masked_hit || (hits[i].hit && hits[i].normal.y >= kMinSupportNormalY &&
                                ((seed_mask >> i) & 1u) != 0);
  }
  for (size_t i = 0; i < n; ++i) {
    if (!hits[i].hit) continue;
    ++plane.hit_count;
    const float y = hits[i].point.y;
    if (hits[i].normal.y >= kMinSupportNormalY) {
      normal_sum += hits[i].normal;
      const bool may_seed = !masked_hit || ((seed_mask >> i) & 1u) != 0;
      if (may_seed && y > seed_y) seed_y = y, seed = static_cast<int>(i);
    } else if (y > steep_seed_y) {
      steep_seed_y = y, steep_seed = static_cast<int>(i);
    }
  }
  glm::vec3 seed_normal = kUp;
  // Which hits lie on the seed's surface is measured along the walkable hits' mean normal, not
  // along the seed triangle's own: on rough ground one small facet's tilt, over a foot's length,
  // would put the other end of the sole on "another surface" (and the foot into it).
  glm::vec3 surface_normal = kUp;
  if (seed >= 0) {
    seed_normal = hits[seed].normal;
    surface_normal = glm::normalize(normal_sum);
  } else if (steep_seed >= 0) {
    seed = steep_seed;  // only walls were hit: rest on the highest, flat
  } else {
    return plane;  // nothing hit
  }
  const glm::vec3 seed_point = hits[seed].point;
  const float tolerance = std::max(same_surface_tolerance_m, kMinSameSurfaceTolerance_m);

  bool selected[kMaxHits] = {};
  int first = -1, last = -1;
  for (size_t i = 0; i < n; ++i) {
    if (!hits[i].hit) continue;
    if (std::abs(glm::dot(hits[i].point - seed_point, surface_normal)) <= tolerance) {
      selected[i] = true;
      ++plane.support_count;
      if (first < 0) first = static_cast<int>(i);
      last = static_cast<int>(i);
    } else {
      plane.other_surfaces = true;
    }
  }

  glm::vec3 point = seed_point;
  glm::vec3 normal = seed_normal;
  if (plane.support_count >= 3 && FitHeightPlane(hits.first(n), selected, &point, &normal)) {
    // Least squares, then lifted along its normal onto the highest support hit: a rigid sole
    // rests on the tops of a dome or of gravel, where the fitted plane would pass under them.
    float above = 0.0f;
    for (size_t i = 0; i < n; ++i) {
      if (selected[i]) above = std::max(above, glm::dot(hits[i].point - point, normal));
    }
    point += normal * above;
  } else if (plane.support_count >= 2) {
    // Two points, or more on one line: take the two farthest apart along the ground.
    int p = first, q = last;
    float best = -1.0f;
    for (size_t i = 0; i < n; ++i) {
      for (size_t j = i + 1; j < n; ++j) {
        if (!selected[i] || !selected[j]) continue;
        const glm::vec3 d = hits[j].point - hits[i].point;
        const float d2 = d.x * d.x + d.z * d.z;
        if (d2 > best) best = d2, p = static_cast<int>(i), q = static_cast<int>(j);
      }
    }
    point = hits[p].point;
    normal = TwoPointNormal(hits[p], hits[q]);
  }
  if (normal.y < kMinSupportNormalY) normal = kUp;

  plane.found = true;
  plane.normal = normal;
  plane.point = glm::vec3(reference.x, PlaneHeightAt(point, normal, reference), reference.z);
  const bool reference_supports =
      reference_index >= 0 && static_cast<size_t>(reference_index) < n && selected[reference_index];
  const GroundHit& supporting = reference_supports ? hits[reference_index] : hits[seed];
  plane.layer = supporting.layer;
  plane.part_id = supporting.part_id;
  return plane;
}

bool FitLeastSquaresPlane(std::span<const GroundHit> hits, glm::vec3* point, glm::vec3* normal) {
  constexpr size_t kMaxHits = 16;
  const size_t n = std::min(hits.size(), kMaxHits);
  bool selected[kMaxHits] = {};
  for (size_t i = 0; i < n; ++i) selected[i] = hits[i].hit;
  return FitHeightPlane(hits.first(n), selected, point, normal);
}

}  // namespace footfall::core
