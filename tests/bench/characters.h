// Standing characters for the benchmark and load tools: two planted feet each, placed wherever a
// ray from above finds walkable ground on a level, with random headings. The same poses feed the
// in-process solver (as core inputs) and the network paths (as nested or packed PoseFrames), so
// every figure of one run is measured on the same feet.
#pragma once

#include <array>
#include <cstdint>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <span>
#include <vector>

#include "server/core/ground_query.h"
#include "server/core/solver.h"

namespace footfall::bench {

struct BenchFoot {
  glm::vec3 ankle_position{0.0f};           // world, meters
  glm::quat ankle_rotation{1.0f, 0, 0, 0};  // unit
  glm::vec3 toe_position{0.0f};             // world, meters (toe base)
  float contact_weight = 1.0f;              // [0, 1]
};

struct BenchCharacter {
  uint64_t character_id = 0;
  glm::vec3 root_position{0.0f};           // world, meters (capsule bottom)
  glm::quat root_rotation{1.0f, 0, 0, 0};  // unit
  glm::vec3 root_velocity_mps{0.0f};       // world, meters per second
  std::array<BenchFoot, 2> feet;
};

// Up to `count` characters on ground whose normal is within ~45 degrees of +Y, inside the XZ
// bounds, ids 1..n. Casts batches of random rays from above bounds_max.y through `ground` until
// `count` are found or `max_rays` have been cast (a level with little walkable ground yields
// fewer; an empty result means none was found).
std::vector<BenchCharacter> PlaceCharacters(const core::GroundQuery& ground,
                                            const glm::vec3& bounds_min,
                                            const glm::vec3& bounds_max, size_t count,
                                            uint32_t seed = 7, size_t max_rays = 1'000'000);

// `count` characters taken cyclically from `pool` (non-empty), renumbered 1..count.
std::vector<BenchCharacter> Cycle(std::span<const BenchCharacter> pool, size_t count,
                                  size_t offset = 0);

// The characters as solver inputs. CharacterInput::feet points into `feet` (keep the object
// alive and do not copy it; moving keeps the pointers valid).
struct CoreCharacters {
  std::vector<core::FootInput> feet;
  std::vector<core::CharacterInput> characters;
  size_t foot_count() const { return feet.size(); }
};
CoreCharacters ToCore(std::span<const BenchCharacter> characters);

}  // namespace footfall::bench
