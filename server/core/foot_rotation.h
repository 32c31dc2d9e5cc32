// Foot orientation from the ground (seed III-B "Rotation"), in the canonical frame of
// conventions.h: a foot's local +Z is its forward, local +Y its up.
#pragma once

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

namespace footfall::core {

// The seed's zFlat: the animated foot's forward (rotation * local +Z) projected onto the world
// horizontal plane, unit. When the foot points straight up or down (no horizontal forward), the
// foot's up stands in for it (a foot pitched toes-down has its up pointing forward); when that is
// vertical too, `fallback_forward` (horizontal, unit) is returned.
glm::vec3 FlatForward(const glm::quat& rotation, const glm::vec3& fallback_forward);

// `normal` (unit) tilted back toward +Y so that it is at most `max_tilt_rad` from +Y, keeping its
// downhill direction; unchanged when already within. Result unit. 0 gives +Y.
glm::vec3 ClampTilt(const glm::vec3& normal, float max_tilt_rad);
// The same with cos and sin of the limit computed once by the caller.
glm::vec3 ClampTilt(const glm::vec3& normal, float cos_max_tilt, float sin_max_tilt);

// The foot IK rotation: local +Y = `up` exactly, local +Z = `flat_forward` carried onto the plane
// perpendicular to `up` along the vertical, so the foot's heading (yaw, the horizontal direction
// of its forward) is exactly that of `flat_forward`. Built with cross products as the seed's
// LookRotation(z, y) does:
//   lateral = cross(flat_forward, +Y)   horizontal, perpendicular to the heading
//   z       = cross(up, lateral)        on the ground plane, in the vertical plane of the heading
//   x       = cross(up, z)
// (The naive x = cross(zFlat, n), z = cross(n, x) projects zFlat along n instead, which turns the
// heading by up to ~18 degrees on a 45 degree slope walked diagonally.)
// `up` unit with up.y > 0; `flat_forward` horizontal unit.
glm::quat GroundAlignedRotation(const glm::vec3& up, const glm::vec3& flat_forward);

}  // namespace footfall::core
