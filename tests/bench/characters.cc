#include "tests/bench/characters.h"

#include <random>

namespace footfall::bench {

std::vector<BenchCharacter> PlaceCharacters(const core::GroundQuery& ground,
                                            const glm::vec3& bounds_min,
                                            const glm::vec3& bounds_max, size_t count,
                                            uint32_t seed, size_t max_rays) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<BenchCharacter> out;
  out.reserve(count);
  constexpr size_t kBatch = 4096;
  std::vector<core::GroundRay> rays(kBatch);
  std::vector<core::GroundHit> hits(kBatch);
  for (size_t cast = 0; out.size() < count && cast < max_rays; cast += kBatch) {
    for (core::GroundRay& ray : rays) {
      ray.origin = {bounds_min.x + unit(random) * (bounds_max.x - bounds_min.x),
                    bounds_max.y + 1.0f,
                    bounds_min.z + unit(random) * (bounds_max.z - bounds_min.z)};
      ray.direction = {0.0f, -1.0f, 0.0f};
      ray.max_distance_m = bounds_max.y - bounds_min.y + 2.0f;
    }
    ground.CastRays(rays, hits);
    for (size_t i = 0; i < kBatch && out.size() < count; ++i) {
      if (!hits[i].hit || hits[i].normal.y < 0.7f) continue;
      const float yaw_rad = unit(random) * 6.2831853f;
      const glm::quat rotation = glm::angleAxis(yaw_rad, glm::vec3(0.0f, 1.0f, 0.0f));
      BenchCharacter c;
      c.character_id = out.size() + 1;
      c.root_position = hits[i].point;
      c.root_rotation = rotation;
      c.root_velocity_mps = rotation * glm::vec3(0.0f, 0.0f, 1.2f);
      const float sides_m[2] = {-0.1f, 0.1f};
      for (size_t f = 0; f < 2; ++f) {
        BenchFoot& foot = c.feet[f];
        foot.ankle_position = hits[i].point + rotation * glm::vec3(sides_m[f], 0.1f, 0.0f);
        foot.ankle_rotation = rotation;
        foot.toe_position = foot.ankle_position + rotation * glm::vec3(0.0f, -0.05f, 0.12f);
        foot.contact_weight = 1.0f;
      }
      out.push_back(c);
    }
  }
  return out;
}

std::vector<BenchCharacter> Cycle(std::span<const BenchCharacter> pool, size_t count,
                                  size_t offset) {
  std::vector<BenchCharacter> out;
  out.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    out.push_back(pool[(offset + i) % pool.size()]);
    out.back().character_id = i + 1;
  }
  return out;
}

CoreCharacters ToCore(std::span<const BenchCharacter> characters) {
  CoreCharacters out;
  out.feet.reserve(characters.size() * 2);
  for (const BenchCharacter& c : characters) {
    for (const BenchFoot& f : c.feet) {
      core::FootInput foot;
      foot.ankle_position = f.ankle_position;
      foot.ankle_rotation = f.ankle_rotation;
      foot.toe_position = f.toe_position;
      foot.contact_weight = f.contact_weight;
      out.feet.push_back(foot);
    }
  }
  out.characters.reserve(characters.size());
  for (size_t i = 0; i < characters.size(); ++i) {
    const BenchCharacter& c = characters[i];
    core::CharacterInput input;
    input.character_id = c.character_id;
    input.root_position = c.root_position;
    input.root_rotation = c.root_rotation;
    input.root_velocity_mps = c.root_velocity_mps;
    input.feet = std::span<const core::FootInput>(out.feet.data() + 2 * i, 2);
    out.characters.push_back(input);
  }
  return out;
}

}  // namespace footfall::bench
