#include "server/core/foot_rotation.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>

#include "server/core/conventions.h"

namespace footfall::core {
namespace {

// Below this horizontal length a direction is treated as vertical (no usable heading).
constexpr float kMinHorizontalLength = 1e-3f;

}  // namespace

glm::vec3 FlatForward(const glm::quat& rotation, const glm::vec3& fallback_forward) {
  const glm::vec3 forward = rotation * kFootForwardLocal;
  const glm::vec3 forward_flat(forward.x, 0.0f, forward.z);
  const float forward_length = glm::length(forward_flat);
  if (forward_length > kMinHorizontalLength) return forward_flat / forward_length;
  // Toes straight down: the foot's up points where the toes were heading; toes straight up: the
  // foot's up points backward.
  const glm::vec3 up = rotation * kUp;
  const glm::vec3 up_flat = glm::vec3(up.x, 0.0f, up.z) * (forward.y < 0.0f ? 1.0f : -1.0f);
  const float up_length = glm::length(up_flat);
  if (up_length > kMinHorizontalLength) return up_flat / up_length;
  return fallback_forward;
}

glm::vec3 ClampTilt(const glm::vec3& normal, float max_tilt_rad) {
  return ClampTilt(normal, std::cos(max_tilt_rad), std::sin(max_tilt_rad));
}

glm::vec3 ClampTilt(const glm::vec3& normal, float cos_max_tilt, float sin_max_tilt) {
  if (normal.y >= cos_max_tilt) return normal;
  const glm::vec3 horizontal(normal.x, 0.0f, normal.z);
  const float horizontal_length = glm::length(horizontal);
  if (horizontal_length < 1e-6f) return kUp;  // straight down: no direction to keep
  return kUp * cos_max_tilt + (horizontal / horizontal_length) * sin_max_tilt;
}

glm::quat GroundAlignedRotation(const glm::vec3& up, const glm::vec3& flat_forward) {
  // Composed as heading * tilt, each in closed form, with no branch on the heading (a matrix to
  // quaternion conversion branches on its largest component, which random headings mispredict).
  // Heading: the rotation about +Y by psi in (-pi, pi] that takes +Z to flat_forward =
  // (sin psi, 0, cos psi). Its half angle without a trigonometric call: the larger of cos(psi/2)
  // and |sin(psi/2)| from its square root, the other from sin psi = 2 sin(psi/2) cos(psi/2)
  // (the root alone loses digits to cancellation near psi = 0 or pi). cos(psi/2) >= 0.
  const float larger = std::sqrt(0.5f * (1.0f + std::abs(flat_forward.z)));
  const float other = 0.5f * flat_forward.x / larger;
  const bool facing_forward = flat_forward.z >= 0.0f;
  const float cos_half = facing_forward ? larger : std::abs(other);
  const float sin_half = facing_forward ? other : std::copysign(larger, flat_forward.x);
  const glm::quat heading(cos_half, 0.0f, sin_half, 0.0f);
  // `up` in the heading's frame: (a, b, c), b = up.y > 0.
  const float a = flat_forward.z * up.x - flat_forward.x * up.z;
  const float b = up.y;
  const float c = flat_forward.x * up.x + flat_forward.z * up.z;
  // The tilt's basis in that frame (lateral = -X): y = (a, b, c), z = cross(y, -X) / s =
  // (0, -c, b) / s, x = cross(y, z) = (s, -ab / s, -ac / s), with s = |(b, c)| >= b > 0. A tilt
  // below 90 degrees has trace 1 + s + b + b / s > 1, so the w-first conversion is stable.
  const float s = std::sqrt(b * b + c * c);
  if (!(s > 1e-6f)) return heading;  // up horizontal: outside the contract
  const float inv_s = 1.0f / s;
  const float w = 0.5f * std::sqrt(1.0f + s + b + b * inv_s);
  const float inv_4w = 0.25f / w;
  const glm::quat tilt(w, (c + c * inv_s) * inv_4w, a * c * inv_s * inv_4w,
                       -(a + a * b * inv_s) * inv_4w);
  return heading * tilt;  // unit: both factors are, to rounding
}

}  // namespace footfall::core
