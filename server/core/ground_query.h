// The solver's only view of the world: cast a batch of rays, get the nearest hit of each.
// Implemented by server/level/Level (Embree) and, in tests, by analytic planes and steps.
#pragma once

#include <cstdint>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <span>

namespace footfall::core {

inline constexpr uint32_t kAllLayers = 0xFFFFFFFFu;

// A ray in world space.
struct GroundRay {
  glm::vec3 origin{0.0f};               // world space, meters
  glm::vec3 direction{0.0f, -1.0f, 0};  // world space, unit length (callers normalize)
  float max_distance_m = 1.0f;          // [Limit: > 0] along `direction`
  uint32_t layer_mask = kAllLayers;     // bit i: the ray sees triangles on layer i
};

// Where a movable part of the level (an elevator, a platform, a deck) stands this frame and how
// it moves. The part's mesh is in its local frame: world = position + rotation * local.
struct PartMotion {
  uint32_t part_id = 0;                        // >= 1 (0 is the static mesh, never a part)
  glm::vec3 position{0.0f};                    // world, meters: the part's origin
  glm::quat rotation{1.0f, 0.0f, 0.0f, 0.0f};  // world, unit: local -> world
  glm::vec3 velocity_mps{0.0f};                // world, m/s: of the origin
  glm::vec3 angular_velocity_rps{0.0f};        // world, rad/s: about the origin

  // Velocity of the part's material point at `point` (world, meters): v + w x r, world, m/s.
  glm::vec3 PointVelocity(const glm::vec3& point) const {
    return velocity_mps + glm::cross(angular_velocity_rps, point - position);
  }
};

// The nearest hit of a ray, or a miss (`hit == false`, other fields unspecified).
struct GroundHit {
  bool hit = false;
  // The ray hit the side the triangle's geometric normal (its winding) faces: dot(geometric
  // normal, direction) < 0. With consistent outward winding a back-face hit (false) means the
  // ray is inside a solid, leaving it. Inverted or mixed winding makes it meaningless, so the
  // solver never refuses ground for a back face; it uses the flag only to see through a slab it
  // has already rejected as a ceiling. Implementations that cannot tell leave it true.
  // (Next to `hit`: the struct stays 44 bytes with part_id, as the solver copies many.)
  bool front_face = true;
  float distance_m = 0.0f;          // meters from the origin along the unit direction
  glm::vec3 point{0.0f};            // world space, meters
  glm::vec3 normal{0.0f, 1.0f, 0};  // world space, unit, facing the ray (dot(normal, dir) <= 0)
  uint32_t layer = 0;               // 0..31
  uint32_t triangle_index = 0;      // in the level's load order
  // The movable part hit (0 = the static mesh); its transform and velocities this frame are
  // GroundQuery::FindPart(part_id) of the query that answered.
  uint32_t part_id = 0;
};

// Thread-safety: implementations must allow concurrent CastRays calls from any thread (a
// committed Level is immutable). A ray that starts inside a closed mesh reports the first
// surface it crosses (back faces are hit too, with front_face false). Rays of zero length or with
// a zero direction miss.
class GroundQuery {
 public:
  virtual ~GroundQuery() = default;
  // hits.size() must equal rays.size(). Rays of one call may be traced together as packets.
  virtual void CastRays(std::span<const GroundRay> rays, std::span<GroundHit> hits) const = 0;
  // The motion of movable part `part_id` this frame, or null when the ground has no such part
  // (static ground has none). Valid as long as this GroundQuery. The solver asks it for the part
  // of a hit (GroundHit.part_id) and to carry a foot that stood on a part last frame
  // (solver_stages.h ReadGroundMotion, RideGround); never on static ground.
  virtual const PartMotion* FindPart(uint32_t part_id) const {
    (void)part_id;
    return nullptr;
  }
};

}  // namespace footfall::core
