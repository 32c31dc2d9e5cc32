#include "server/core/foot_rotation.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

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
  const glm::vec3 lateral = glm::cross(flat_forward, kUp);  // unit: both inputs unit, orthogonal
  const glm::vec3 z = glm::normalize(glm::cross(up, lateral));
  const glm::vec3 x = glm::cross(up, z);
  return glm::normalize(glm::quat_cast(glm::mat3(x, up, z)));
}

}  // namespace footfall::core
