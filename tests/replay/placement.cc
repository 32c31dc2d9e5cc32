#include "tests/replay/placement.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>

namespace footfall::replay {

namespace {

constexpr float kNoGround = -std::numeric_limits<float>::infinity();

struct Probe {
  glm::vec2 offset_m;   // (along heading, across), meters from the capsule axis
  float weight_drop_m;  // how far the capsule bottom sits below a hit at this offset
};

std::vector<Probe> MakeProbes(const PlacementOptions& options) {
  std::vector<Probe> probes;
  const float r = options.capsule_radius_m;
  const bool capsule = options.controller == Controller::kCapsule;
  const float disc = capsule ? r : 0.5f * r;
  const int n = static_cast<int>(std::floor(disc / kProbeSpacing_m));
  for (int i = -n; i <= n; ++i) {
    for (int j = -n; j <= n; ++j) {
      const glm::vec2 o(static_cast<float>(i) * kProbeSpacing_m,
                        static_cast<float>(j) * kProbeSpacing_m);
      const float d = glm::length(o);
      if (d > disc + 1e-6f) continue;
      // Across the walk a coarser grid is enough (every other sample).
      if (j % 2 != 0) continue;
      const float drop = capsule ? r - std::sqrt(std::max(0.0f, r * r - d * d)) : 0.0f;
      probes.push_back({o, drop});
    }
  }
  return probes;
}

}  // namespace

glm::vec3 ClipToWorld(const PlacedWalk& walk, const FootClip& clip, const glm::vec3& p_m,
                      float root_y_m) {
  const glm::vec3 h =
      walk.yaw * glm::vec3(p_m.x - walk.clip_origin_m.x, 0.0f, p_m.z - walk.clip_origin_m.z);
  return {walk.start_m.x + h.x, p_m.y - clip.floor_y_m + root_y_m, walk.start_m.z + h.z};
}

PlacedWalk ClipTransform(const FootClip& clip, const PlacementOptions& options) {
  PlacedWalk walk;
  const glm::vec3 first = clip.frames.front().hips_m;
  const glm::vec3 last = clip.frames.back().hips_m;
  glm::vec3 travel(last.x - first.x, 0.0f, last.z - first.z);
  walk.length_m = glm::length(travel);
  travel = walk.length_m > 1e-4f ? travel / walk.length_m : glm::vec3(0, 0, 1);
  const float heading_rad = glm::radians(options.heading_deg);
  walk.heading = {std::cos(heading_rad), 0.0f, std::sin(heading_rad)};
  // Yaw about +Y taking `travel` onto `heading`: a rotation by b about +Y adds b to a horizontal
  // direction's atan2(x, z).
  walk.yaw =
      glm::angleAxis(std::atan2(walk.heading.x, walk.heading.z) - std::atan2(travel.x, travel.z),
                     glm::vec3(0, 1, 0));
  walk.clip_origin_m = {first.x, 0.0f, first.z};
  walk.start_m = {options.start_m.x, 0.0f, options.start_m.z};
  return walk;
}

PlacedWalk PlaceClip(const FootClip& clip, const core::GroundQuery& level,
                     const PlacementOptions& options) {
  PlacedWalk walk = ClipTransform(clip, options);
  const size_t n = clip.frames.size();

  const std::vector<Probe> probes = MakeProbes(options);
  std::vector<core::GroundRay> rays(probes.size());
  std::vector<core::GroundHit> hits(probes.size());
  const glm::vec3 across = glm::cross(walk.heading, glm::vec3(0, 1, 0));  // the walker's right

  float root_y = 0.0f;
  float fall_speed_mps = 0.0f;
  bool have_root = false;
  const auto dt = static_cast<float>(clip.frame_time_s);
  walk.frames.resize(n);
  for (size_t f = 0; f < n; ++f) {
    const ClipFrame& cf = clip.frames[f];
    const glm::vec3 axis = ClipToWorld(walk, clip, cf.hips_m, 0.0f);
    // Rays from above the step height over the current root (the first frame: from above the
    // start point) down to 3 m below it.
    const float top = have_root ? root_y + options.step_max_height_m + 0.05f
                                : options.start_m.y + kFirstProbeAbove_m;
    const float depth = have_root ? options.step_max_height_m + 3.05f : kFirstProbeAbove_m + 50.0f;
    for (size_t i = 0; i < probes.size(); ++i) {
      const glm::vec3 p = glm::vec3(axis.x, 0.0f, axis.z) + walk.heading * probes[i].offset_m.x +
                          across * probes[i].offset_m.y;
      rays[i] = {.origin = {p.x, top, p.z},
                 .direction = {0.0f, -1.0f, 0.0f},
                 .max_distance_m = depth,
                 .layer_mask = options.body_layer_mask};
    }
    level.CastRays(rays, hits);
    float support = kNoGround;
    for (size_t i = 0; i < probes.size(); ++i) {
      if (!hits[i].hit || hits[i].normal.y < 0.0f) continue;
      support = std::max(support, hits[i].point.y - probes[i].weight_drop_m);
    }
    PlacedFrame& out = walk.frames[f];
    if (support == kNoGround) {
      ++walk.ungrounded_frames;
      out.grounded = false;
      if (!have_root) root_y = options.start_m.y;
      have_root = true;
    } else if (!have_root) {
      root_y = support;
      have_root = true;
    } else if (support > root_y) {
      if (support - root_y <= options.step_max_height_m) {
        root_y = support;  // ground following, or a step taken (the seed's step rule)
        fall_speed_mps = 0.0f;
      } else {
        ++walk.blocked_frames;
      }
    } else if (root_y - support <= options.step_min_height_m && fall_speed_mps == 0.0f) {
      root_y = support;  // ground snapping
    } else {
      fall_speed_mps += kGravity_mps2 * dt;
      root_y = std::max(support, root_y - fall_speed_mps * dt);
      if (root_y == support) {
        fall_speed_mps = 0.0f;
      } else {
        ++walk.airborne_frames;
        out.grounded = false;
      }
    }

    out.time_s = clip.frame_time_s * static_cast<double>(f);
    out.root_m = {axis.x, root_y, axis.z};
    out.hips_m = ClipToWorld(walk, clip, cf.hips_m, root_y);
    glm::vec3 forward = walk.yaw * (cf.hips_rotation * glm::vec3(0, 0, 1));
    forward.y = 0.0f;
    forward = glm::length(forward) > 1e-4f ? glm::normalize(forward) : walk.heading;
    out.root_rotation = glm::angleAxis(std::atan2(forward.x, forward.z), glm::vec3(0, 1, 0));
    for (size_t foot = 0; foot < kFeet; ++foot) {
      const ClipFootPose& p = cf.feet[foot];
      out.feet[foot].hip_m = ClipToWorld(walk, clip, p.hip_m, root_y);
      out.feet[foot].ankle_m = ClipToWorld(walk, clip, p.ankle_m, root_y);
      out.feet[foot].toe_m = ClipToWorld(walk, clip, p.toe_m, root_y);
      out.feet[foot].tip_m = ClipToWorld(walk, clip, p.tip_m, root_y);
      out.feet[foot].rotation = glm::normalize(walk.yaw * p.rotation);
    }
  }
  for (size_t f = 0; f < n; ++f) {
    const size_t a = f == 0 ? 0 : f - 1;
    const size_t b = std::min(n - 1, f + 1);
    if (b == a) continue;
    walk.frames[f].root_velocity_mps =
        (walk.frames[b].root_m - walk.frames[a].root_m) / (dt * static_cast<float>(b - a));
  }
  return walk;
}

}  // namespace footfall::replay
