#include "server/core/contact.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>

namespace footfall::core {

float Smoothstep(float edge0, float edge1, float x) {
  if (!(edge1 > edge0)) return x >= edge1 ? 1.0f : 0.0f;
  const float t = std::clamp((x - edge0) / (edge1 - edge0), 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}

float DerivedContactWeight(float sole_height_m, std::optional<float> speed_mps,
                           const SolverSettings& settings) {
  const float by_height = 1.0f - Smoothstep(settings.contact_height_m,
                                            settings.contact_release_height_m, sole_height_m);
  if (!speed_mps.has_value()) return by_height;
  const float by_speed =
      1.0f - Smoothstep(settings.contact_speed_mps, settings.contact_release_speed_mps, *speed_mps);
  return by_height * by_speed;
}

float DerivedFootContact(const ContactPoints& points, const ContactPoints* previous, float dt_s,
                         const ContactPoints* before, float dt_before_s, float fallback_speed_mps,
                         float floor_y_m, const SolverSettings& settings) {
  float contact = 0.0f;
  for (size_t k = 0; k < kContactPoints; ++k) {
    float speed = fallback_speed_mps;
    if (previous != nullptr && dt_s > 0.0f) {
      glm::vec3 v = (points[k] - (*previous)[k]) / dt_s;
      if (before != nullptr && dt_before_s > 0.0f) {
        // The slope at this frame of the parabola through the three samples.
        const glm::vec3 v_before = ((*previous)[k] - (*before)[k]) / dt_before_s;
        v += (v - v_before) * (dt_s / (dt_s + dt_before_s));
      }
      speed = std::sqrt(v.x * v.x + v.z * v.z);
    }
    contact = std::max(contact, DerivedContactWeight(points[k].y - floor_y_m, speed, settings));
  }
  return contact;
}

float ReachWeight(const glm::vec3& hip, const glm::vec3& target_ankle,
                  const glm::vec3& animated_ankle, const SolverSettings& settings) {
  const float reach =
      std::max(settings.leg_length_m - settings.foot_height_m, glm::distance(hip, animated_ankle));
  const float overreach = glm::distance(hip, target_ankle) - reach;
  return 1.0f - Smoothstep(kReachSlackFraction * settings.leg_length_m,
                           kReachFadeFraction * settings.leg_length_m, overreach);
}

}  // namespace footfall::core
