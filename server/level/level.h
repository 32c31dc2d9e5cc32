// Level: one committed Embree scene. Immutable once built and shared as
// std::shared_ptr<const Level>: any number of threads may query it at once, and it lives as long
// as the last frame that uses it (a replace never tears a frame in flight).
#pragma once

#include <cstdint>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <memory>
#include <span>
#include <string>
#include <vector>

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
  // Axis-aligned bounds of the vertices the triangles use; world space, meters.
  glm::vec3 bounds_min{0.0f};
  glm::vec3 bounds_max{0.0f};
  // Measured, not estimated: the bytes Embree allocated for this scene (vertex and index buffers,
  // BVH; EmbreeDevice::MeasureBuild) plus our side tables (primitive -> triangle index).
  uint64_t memory_bytes = 0;
  double build_ms = 0.0;  // parse (given to Build) + validation and scene build, milliseconds
  // Triangles per layer, 32 entries (index = layer). Degenerate triangles count on their layer
  // although they are kept out of the scene (no ray can hit them).
  std::vector<uint64_t> layer_triangle_counts;
  // Movable parts, ids increasing (empty: a static level). Their triangles count in the totals
  // above (at identity: bounds are of the mesh as loaded).
  std::vector<uint32_t> part_ids;
};

class Level final : public core::GroundQuery {
 public:
  // Builds the scene: one Embree triangle geometry per non-empty layer, geometry mask 1 << layer.
  // `layers` has one entry per triangle (0..31). Refuses with INVALID_ARGUMENT, the message
  // starting with `source_name`: an empty mesh, coordinate or index arrays not a multiple of 3,
  // an index out of range ("<source>: triangle 12 index 912 is beyond 880 vertices"), a
  // non-finite vertex, a layer count that differs from the triangle count, a layer above 31.
  // Degenerate (zero-area) triangles are accepted and kept out of the scene. INTERNAL when Embree
  // fails (out of memory). Never leaves anything half-built behind.
  // Movable parts: `mesh.part_ids` (one per triangle, or empty: all static) puts the triangles of
  // each non-zero id into a scene of their own (own BVH, built once, in the part's local frame:
  // the positions as given), attached as an RTC_GEOMETRY_TYPE_INSTANCE beside the static scene in
  // a top-level scene. Only PosedLevel moves them; this Level's own CastRays sees them at
  // identity. A size that differs from the triangle count is INVALID_ARGUMENT.
  static core::StatusOr<std::shared_ptr<const Level>> Build(const EmbreeDevice& device,
                                                            const MeshData& mesh,
                                                            const std::vector<uint8_t>& layers,
                                                            std::string level_id, uint64_t version,
                                                            const std::string& source_name,
                                                            double parse_ms = 0.0);

  ~Level() override;
  Level(const Level&) = delete;
  Level& operator=(const Level&) = delete;

  const LevelInfo& info() const { return info_; }

  // core::GroundQuery. Directions are normalized here (distances are meters whatever the input
  // length); a zero or non-finite direction, a non-finite origin or max_distance_m <= 0 is a
  // miss. Traced as packets of 8 on the stack (no heap allocation, any batch size). Hits face the
  // ray; a ray starting inside a closed mesh hits the inner face. Thread-safe: the scene is
  // committed once and never modified.
  void CastRays(std::span<const core::GroundRay> rays,
                std::span<core::GroundHit> hits) const override;

  // The triangles the scene holds (degenerate ones are not), read back from Embree's buffers for
  // the live viewer: `positions` x y z per vertex (world, meters; every vertex of the level),
  // `indices` three per triangle, `layers` one per triangle, grouped by layer. Allocates.
  // Parts are exported at identity (where they were loaded), after the static triangles.
  void ExportMesh(std::vector<float>* positions, std::vector<uint32_t>* indices,
                  std::vector<uint8_t>* layers) const;

  // At identity (GroundQuery): the part with this id, or null.
  const core::PartMotion* FindPart(uint32_t part_id) const override;
  bool has_parts() const { return !info_.part_ids.empty(); }
  // Index of `part_id` in info().part_ids, or -1.
  int PartIndex(uint32_t part_id) const;

 private:
  friend class PosedLevel;
  Level();
  struct Impl;  // the Embree scenes and the (geomID, primID) -> triangle tables
  std::unique_ptr<Impl> impl_;
  LevelInfo info_;
};

// A Level with its movable parts posed: one stream's (or one call's) view. Owns a top-level
// Embree scene of instances (the static scene at identity, one per part); SetParts sets the
// instance transforms of the parts that moved and recommits only that top level (the parts' and
// the static BVHs are the Level's, built once). Not thread-safe to SetParts while rays are cast;
// CastRays itself is thread-safe. Holds the Level alive. For a level without parts it casts on
// the level directly.
class PosedLevel final : public core::GroundQuery {
 public:
  // Every part at identity, velocities zero.
  explicit PosedLevel(std::shared_ptr<const Level> level);
  ~PosedLevel() override;
  PosedLevel(const PosedLevel&) = delete;
  PosedLevel& operator=(const PosedLevel&) = delete;

  const std::shared_ptr<const Level>& level() const { return level_; }

  // Sets the given parts (others keep theirs); recommits the top level once when a transform
  // changed. A part_id that is not a part of the level refuses the whole call with
  // INVALID_ARGUMENT "<prefix>[i].part_id 7 is not a part of level 'x'" and changes nothing; so
  // does a non-finite value. Rotations are normalized here.
  core::Status SetParts(std::span<const core::PartMotion> parts, const std::string& prefix);

  // Where every part stands now, in info().part_ids order.
  std::span<const core::PartMotion> parts() const { return motions_; }

  void CastRays(std::span<const core::GroundRay> rays,
                std::span<core::GroundHit> hits) const override;
  const core::PartMotion* FindPart(uint32_t part_id) const override;

 private:
  std::shared_ptr<const Level> level_;
  std::vector<core::PartMotion> motions_;
  RTCScene top_ = nullptr;              // null for a level without parts
  std::vector<RTCGeometry> instances_;  // one per part, in part order
};

}  // namespace footfall::level
