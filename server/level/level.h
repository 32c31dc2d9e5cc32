// Level: one committed Embree scene. Immutable once built and shared as
// std::shared_ptr<const Level>: any number of threads may query it at once, and it lives as long
// as the last frame that uses it (a replace never tears a frame in flight).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "server/core/ground_query.h"
#include "server/core/status.h"
#include "server/level/embree_device.h"
#include "server/level/mesh_data.h"

namespace footfall::level {

struct LevelInfo {
  std::string level_id;
  uint64_t version = 0;
  uint64_t triangle_count = 0;
  uint64_t vertex_count = 0;
  glm::vec3 bounds_min{0.0f};  // world, meters
  glm::vec3 bounds_max{0.0f};
  uint64_t memory_bytes = 0;   // Embree buffers + BVH + our side tables, bytes
  double build_ms = 0.0;       // parse (given to Build) + scene build, milliseconds
  std::vector<uint64_t> layer_triangle_counts;  // 32 entries
};

class Level final : public core::GroundQuery {
 public:
  // Builds the scene. Refuses (INVALID_ARGUMENT, naming `source_name`) an empty mesh, an index
  // out of range, a non-finite vertex. `layers` has one entry per triangle (0..31).
  static core::StatusOr<std::shared_ptr<const Level>> Build(
      const EmbreeDevice& device, const MeshData& mesh, const std::vector<uint8_t>& layers,
      std::string level_id, uint64_t version, const std::string& source_name,
      double parse_ms = 0.0);

  ~Level() override;
  Level(const Level&) = delete;
  Level& operator=(const Level&) = delete;

  const LevelInfo& info() const { return info_; }

  // core::GroundQuery. Packets of 8 where the batch allows; hits face the ray.
  void CastRays(std::span<const core::GroundRay> rays,
                std::span<core::GroundHit> hits) const override;

 private:
  Level() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  LevelInfo info_;
};

}  // namespace footfall::level
