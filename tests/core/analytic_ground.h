// An analytic GroundQuery for core tests: planes (optionally bounded, with holes), axis-aligned
// boxes (steps, stairs, ceiling slabs) and spheres (bumps), each on a layer. Exact intersections
// for any ray, no Embree. Follows the GroundQuery contract: the nearest hit within
// max_distance_m on the ray's layers; normals unit and facing the ray; a ray starting inside a
// box or sphere hits the inner face it leaves through (back faces are hit too). Faces: a plane's
// front is the side its normal points to (a plane added with a downward normal is a floor wound
// upside down); boxes and spheres are wound outward (front from outside, back from inside).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "server/core/ground_query.h"

namespace footfall::testing {

// A rectangle in the ground plane: x in [min.x, max.x], z in [min.y, max.y], meters.
struct RectXz {
  glm::vec2 min{-1e9f};
  glm::vec2 max{1e9f};
  bool Contains(const glm::vec3& p) const {
    return p.x >= min.x && p.x <= max.x && p.z >= min.y && p.z <= max.y;
  }
};

class AnalyticGround final : public core::GroundQuery {
 public:
  // Plane through `point` with `normal` (any length), limited to `bounds` (x, z), minus `holes`.
  AnalyticGround& AddPlane(const glm::vec3& point, const glm::vec3& normal, uint32_t layer = 0,
                           RectXz bounds = {}, std::vector<RectXz> holes = {}) {
    planes_.push_back({point, glm::normalize(normal), layer, bounds, std::move(holes)});
    return *this;
  }
  // The horizontal plane y = height.
  AnalyticGround& AddFloor(float height, uint32_t layer = 0, RectXz bounds = {},
                           std::vector<RectXz> holes = {}) {
    return AddPlane({0.0f, height, 0.0f}, {0.0f, 1.0f, 0.0f}, layer, bounds, std::move(holes));
  }
  // Axis-aligned box, world meters.
  AnalyticGround& AddBox(const glm::vec3& min, const glm::vec3& max, uint32_t layer = 0) {
    boxes_.push_back({min, max, layer});
    return *this;
  }
  AnalyticGround& AddSphere(const glm::vec3& center, float radius, uint32_t layer = 0) {
    spheres_.push_back({center, radius, layer});
    return *this;
  }

  void CastRays(std::span<const core::GroundRay> rays,
                std::span<core::GroundHit> hits) const override {
    ++calls_;
    rays_cast_ += rays.size();
    for (size_t i = 0; i < rays.size(); ++i) hits[i] = Cast(rays[i]);
  }

  core::GroundHit Cast(const core::GroundRay& ray) const {
    core::GroundHit best;
    float best_t = ray.max_distance_m;
    const glm::vec3 d = glm::normalize(ray.direction);
    auto consider = [&](float t, const glm::vec3& normal, bool front_face, uint32_t layer) {
      if (!(t >= 0.0f) || t > best_t) return;
      best_t = t;
      best.hit = true;
      best.front_face = front_face;
      best.distance_m = t;
      best.point = ray.origin + d * t;
      best.normal = glm::dot(normal, d) > 0.0f ? -normal : normal;
      best.layer = layer;
    };
    for (const Plane& plane : planes_) {
      if ((ray.layer_mask & (1u << plane.layer)) == 0) continue;
      const float denom = glm::dot(plane.normal, d);
      if (std::abs(denom) < 1e-9f) continue;
      const float t = glm::dot(plane.point - ray.origin, plane.normal) / denom;
      const glm::vec3 p = ray.origin + d * t;
      if (!plane.bounds.Contains(p)) continue;
      bool in_hole = false;
      for (const RectXz& hole : plane.holes) in_hole = in_hole || hole.Contains(p);
      if (!in_hole) consider(t, plane.normal, denom < 0.0f, plane.layer);
    }
    for (const Box& box : boxes_) {
      if ((ray.layer_mask & (1u << box.layer)) == 0) continue;
      float t_enter = -std::numeric_limits<float>::infinity();
      float t_exit = std::numeric_limits<float>::infinity();
      int enter_axis = -1, exit_axis = -1;
      bool missed = false;
      for (int a = 0; a < 3 && !missed; ++a) {
        if (std::abs(d[a]) < 1e-12f) {
          missed = ray.origin[a] < box.min[a] || ray.origin[a] > box.max[a];
          continue;
        }
        float t0 = (box.min[a] - ray.origin[a]) / d[a];
        float t1 = (box.max[a] - ray.origin[a]) / d[a];
        if (t0 > t1) std::swap(t0, t1);
        if (t0 > t_enter) t_enter = t0, enter_axis = a;
        if (t1 < t_exit) t_exit = t1, exit_axis = a;
      }
      if (missed || t_exit < t_enter || t_exit < 0.0f) continue;
      const bool inside = t_enter < 0.0f;
      const int axis = inside ? exit_axis : enter_axis;
      glm::vec3 normal(0.0f);
      normal[axis] = d[axis] > 0.0f ? -1.0f : 1.0f;  // faces the ray either way
      consider(inside ? t_exit : t_enter, normal, /*front_face=*/!inside, box.layer);
    }
    for (const Sphere& sphere : spheres_) {
      if ((ray.layer_mask & (1u << sphere.layer)) == 0) continue;
      const glm::vec3 oc = ray.origin - sphere.center;
      const float b = glm::dot(oc, d);
      const float c = glm::dot(oc, oc) - sphere.radius * sphere.radius;
      const float disc = b * b - c;
      if (disc < 0.0f) continue;
      const float root = std::sqrt(disc);
      const bool outside = (-b - root) >= 0.0f;
      const float t = outside ? -b - root : -b + root;
      const glm::vec3 p = ray.origin + d * t;
      consider(t, (p - sphere.center) / sphere.radius, outside, sphere.layer);
    }
    return best;
  }

  // Height of the highest surface under (x, z) seen from `from_y` downward on `mask`, or NaN.
  float HeightAt(float x, float z, float from_y = 100.0f, uint32_t mask = core::kAllLayers) const {
    core::GroundRay ray;
    ray.origin = {x, from_y, z};
    ray.max_distance_m = 1000.0f;
    ray.layer_mask = mask;
    const core::GroundHit hit = Cast(ray);
    return hit.hit ? hit.point.y : std::numeric_limits<float>::quiet_NaN();
  }

  int calls() const { return calls_; }
  size_t rays_cast() const { return rays_cast_; }
  void ResetCounters() const { calls_ = 0, rays_cast_ = 0; }

 private:
  struct Plane {
    glm::vec3 point;
    glm::vec3 normal;
    uint32_t layer;
    RectXz bounds;
    std::vector<RectXz> holes;
  };
  struct Box {
    glm::vec3 min, max;
    uint32_t layer;
  };
  struct Sphere {
    glm::vec3 center;
    float radius;
    uint32_t layer;
  };
  std::vector<Plane> planes_;
  std::vector<Box> boxes_;
  std::vector<Sphere> spheres_;
  mutable int calls_ = 0;
  mutable size_t rays_cast_ = 0;
};

}  // namespace footfall::testing
