#include "server/level/level.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <glm/geometric.hpp>
#include <limits>
#include <map>
#include <utility>

#include "server/level/quote_input.h"

namespace footfall::level {

namespace {

constexpr uint32_t kLayerCount = 32;

// Measured on a 1M triangle grid (2 shared cores): compact leaves keep triangle indices and read
// the vertex buffer Embree keeps anyway, 55 instead of 79 bytes per triangle, but every hit test
// then gathers its vertices: footfall-bench measured compact | robust packets at ~0.65x the
// rays/s of a default scene, robust alone at ~0.78x (thread CPU time, nav_test.obj). Rays are
// paid every frame and 79 B/triangle is within the 120 B/triangle budget (docs/PERFORMANCE.md),
// so the scene is not compact. Robust: without it 45 of 3375 rays aimed exactly at shared
// vertices and edges slipped through the grid (level_raycast_test), with it none; it costs no
// memory or build time. Medium quality: high gave the same memory and no clear speedup here,
// and every build delays a hot replace.
constexpr int kSceneFlags = int{RTC_SCENE_FLAG_ROBUST};
constexpr RTCBuildQuality kBuildQuality = RTC_BUILD_QUALITY_MEDIUM;

// Rays per packet, and the largest batch remainder traced ray by ray instead of as a partly
// empty packet: one ray alone costs ~210 ns as rtcIntersect1 and ~260-310 ns as a packet of 8
// with one lane; at two they are even, from three on the packet wins (same grid).
constexpr size_t kPacketSize = 8;
constexpr size_t kMaxSingleRays = 2;

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

bool IsFinite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

glm::vec3 Vertex(const MeshData& mesh, uint32_t index) {
  const float* p = &mesh.positions[size_t{3} * index];
  return {p[0], p[1], p[2]};
}

// A triangle no ray can hit: two equal indices or exactly collinear corners.
bool IsDegenerate(const MeshData& mesh, size_t triangle) {
  const uint32_t* t = &mesh.indices[3 * triangle];
  if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return true;
  const glm::vec3 a = Vertex(mesh, t[0]);
  const glm::vec3 n = glm::cross(Vertex(mesh, t[1]) - a, Vertex(mesh, t[2]) - a);
  return n.x == 0.0f && n.y == 0.0f && n.z == 0.0f;
}

core::Status Invalid(const std::string& source_name, const std::string& what) {
  return core::InvalidArgument(source_name + ": " + what);
}

// Checks everything Build's contract refuses, cheapest first; the first failure wins.
core::Status Validate(const MeshData& mesh, const std::vector<uint8_t>& layers,
                      const std::string& source_name) {
  if (mesh.positions.size() % 3 != 0) {
    return Invalid(source_name, std::to_string(mesh.positions.size()) +
                                    " vertex coordinates are not a multiple of 3");
  }
  if (mesh.indices.size() % 3 != 0) {
    return Invalid(source_name,
                   std::to_string(mesh.indices.size()) + " indices are not a multiple of 3");
  }
  const size_t triangle_count = mesh.triangle_count();
  const size_t vertex_count = mesh.vertex_count();
  if (triangle_count == 0) return Invalid(source_name, "no triangles");
  if (triangle_count > std::numeric_limits<uint32_t>::max() ||
      vertex_count > std::numeric_limits<uint32_t>::max()) {
    return core::ResourceExhausted(source_name + ": " + std::to_string(triangle_count) +
                                   " triangles / " + std::to_string(vertex_count) +
                                   " vertices is beyond the 2^32 Embree limit");
  }
  if (layers.size() != triangle_count) {
    return Invalid(source_name, std::to_string(layers.size()) + " layers for " +
                                    std::to_string(triangle_count) + " triangles");
  }
  for (size_t t = 0; t < triangle_count; ++t) {
    if (layers[t] >= kLayerCount) {
      return Invalid(source_name, "triangle " + std::to_string(t) + " layer " +
                                      std::to_string(layers[t]) + " is beyond 31");
    }
  }
  for (size_t v = 0; v < vertex_count; ++v) {
    const glm::vec3 p = Vertex(mesh, static_cast<uint32_t>(v));
    if (!IsFinite(p)) {
      char coordinates[96];
      std::snprintf(coordinates, sizeof(coordinates), "(%g, %g, %g)", p.x, p.y, p.z);
      return Invalid(source_name, "vertex " + std::to_string(v) + " is not finite " + coordinates);
    }
  }
  for (size_t i = 0; i < mesh.indices.size(); ++i) {
    if (mesh.indices[i] >= vertex_count) {
      return Invalid(source_name, "triangle " + std::to_string(i / 3) + " index " +
                                      std::to_string(mesh.indices[i]) + " is beyond " +
                                      std::to_string(vertex_count) + " vertices");
    }
  }
  return core::Status::Ok();
}

core::Status ValidateParts(const MeshData& mesh, const std::string& source_name) {
  if (!mesh.part_ids.empty() && mesh.part_ids.size() != mesh.triangle_count()) {
    return Invalid(source_name, std::to_string(mesh.part_ids.size()) + " part ids for " +
                                    std::to_string(mesh.triangle_count()) + " triangles");
  }
  return core::Status::Ok();
}

}  // namespace

// One Embree scene of triangles and its (geomID, primID) -> (layer, level triangle index) tables:
// one geometry per non-empty layer, its primitives in load order minus degenerate triangles.
struct TriangleScene {
  struct Geometry {
    uint32_t layer = 0;
    // Level triangle index of each primID. Empty when the geometry's triangles are the
    // contiguous run starting at `first_triangle` (the common single-layer case: no table).
    std::vector<uint32_t> triangle_index;
    uint32_t first_triangle = 0;
    uint32_t prim_count = 0;  // triangles of this geometry (0: an unused geomID)

    uint32_t TriangleIndex(uint32_t prim_id) const {
      return triangle_index.empty() ? first_triangle + prim_id : triangle_index[prim_id];
    }
  };

  // One hit from Embree's answer: `t` is in meters (the direction was normalized, transforms are
  // rigid) and `ng` the unnormalized geometric normal in world space.
  core::GroundHit MakeHit(const glm::vec3& origin, const glm::vec3& unit_direction, float t,
                          const glm::vec3& ng, uint32_t geom_id, uint32_t prim_id) const {
    core::GroundHit hit;
    hit.hit = true;
    hit.distance_m = t;
    hit.point = origin + unit_direction * t;
    hit.front_face = glm::dot(ng, unit_direction) < 0.0f;  // before the normal faces the ray
    const float length = glm::length(ng);
    glm::vec3 normal = length > 0.0f && std::isfinite(length) ? ng / length : -unit_direction;
    if (glm::dot(normal, unit_direction) > 0.0f) normal = -normal;  // face the ray
    hit.normal = normal;
    const Geometry& geometry = geometries[geom_id];
    hit.layer = geometry.layer;
    hit.triangle_index = geometry.TriangleIndex(prim_id);
    return hit;
  }

  size_t TableBytes() const {
    size_t bytes = geometries.capacity() * sizeof(Geometry);
    for (const Geometry& g : geometries) bytes += g.triangle_index.capacity() * sizeof(uint32_t);
    return bytes;
  }

  EmbreeScene scene;                 // committed once, never modified
  std::vector<Geometry> geometries;  // indexed by Embree geomID
  uint32_t mask = 0;                 // the layers it holds (bit i = layer i)
  uint32_t vertex_count = 0;         // of its vertex buffer
};

// Instance ids in a top-level scene: the static scene is geomID 0, part i is geomID i + 1.
constexpr uint32_t kStaticInstance = 0;

struct Level::Impl {
  TriangleScene static_scene;          // the whole level when it has no parts
  std::vector<TriangleScene> parts;    // in info.part_ids order
  std::vector<core::PartMotion> rest;  // every part at identity (this Level's own CastRays)
  RTCDevice device = nullptr;          // retained: PosedLevel makes its top scenes on it
  RTCScene rest_top = nullptr;         // the top level at identity (levels with parts)

  ~Impl() {
    if (rest_top != nullptr) rtcReleaseScene(rest_top);
    if (device != nullptr) rtcReleaseDevice(device);
  }

  size_t SideTableBytes() const {
    size_t bytes = sizeof(Level) + sizeof(Impl) + static_scene.TableBytes() +
                   parts.capacity() * sizeof(TriangleScene) +
                   rest.capacity() * sizeof(core::PartMotion);
    for (const TriangleScene& p : parts) bytes += p.TableBytes();
    return bytes;
  }
};

namespace {

// The triangles of one scene: a mesh (the level's, or one part's compacted), its layers, which
// triangles go in (non-degenerate) and, for a compacted mesh, each triangle's level index.
struct SceneMesh {
  const MeshData* mesh = nullptr;
  const std::vector<uint8_t>* layers = nullptr;
  const std::vector<uint8_t>* kept = nullptr;
  const std::vector<uint32_t>* level_index = nullptr;  // null: the triangle's own index
};

// Builds `out` (inside MeasureBuild). False when Embree fails.
bool BuildTriangleScene(const EmbreeDevice& device, const SceneMesh& in, TriangleScene* out) {
  RTCDevice rtc_device = device.get();
  const MeshData& mesh = *in.mesh;
  const std::vector<uint8_t>& layers = *in.layers;
  const std::vector<uint8_t>& kept = *in.kept;
  const size_t triangle_count = mesh.triangle_count();
  const size_t vertex_count = mesh.vertex_count();
  std::array<uint32_t, kLayerCount> kept_counts{};
  for (size_t t = 0; t < triangle_count; ++t) kept_counts[layers[t]] += kept[t];

  out->scene = device.NewScene(kSceneFlags);
  if (!out->scene) return false;
  rtcSetSceneBuildQuality(out->scene.get(), kBuildQuality);
  out->vertex_count = static_cast<uint32_t>(vertex_count);

  // One vertex buffer shared by every layer's geometry, owned by Embree (no copy of ours
  // survives the build). Float3 vertex buffers need one float of padding at the end: Embree
  // reads them with 16-byte loads.
  RTCBuffer vertices = rtcNewBuffer(rtc_device, (3 * vertex_count + 1) * sizeof(float));
  if (vertices == nullptr) return false;
  auto* vertex_data = static_cast<float*>(rtcGetBufferData(vertices));
  std::memcpy(vertex_data, mesh.positions.data(), 3 * vertex_count * sizeof(float));
  vertex_data[3 * vertex_count] = 0.0f;

  bool failed = false;
  for (uint32_t layer = 0; layer < kLayerCount && !failed; ++layer) {
    if (kept_counts[layer] == 0) continue;
    RTCGeometry geometry = rtcNewGeometry(rtc_device, RTC_GEOMETRY_TYPE_TRIANGLE);
    if (geometry == nullptr) {
      failed = true;
      break;
    }
    rtcSetGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices, 0,
                         3 * sizeof(float), vertex_count);
    auto* index_data = static_cast<uint32_t*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(uint32_t), kept_counts[layer]));
    if (index_data == nullptr) {
      rtcReleaseGeometry(geometry);
      failed = true;
      break;
    }
    auto level_index = [&](size_t t) {
      return in.level_index != nullptr ? (*in.level_index)[t] : static_cast<uint32_t>(t);
    };
    TriangleScene::Geometry table;
    table.layer = layer;
    bool contiguous = true;
    uint32_t prim = 0;
    for (size_t t = 0; t < triangle_count; ++t) {
      if (layers[t] != layer || kept[t] == 0) continue;
      if (prim == 0) table.first_triangle = level_index(t);
      contiguous = contiguous && level_index(t) == table.first_triangle + prim;
      std::memcpy(index_data + 3 * size_t{prim}, &mesh.indices[3 * t], 3 * sizeof(uint32_t));
      ++prim;
    }
    table.prim_count = prim;
    if (!contiguous) {
      table.triangle_index.reserve(prim);
      for (size_t t = 0; t < triangle_count; ++t) {
        if (layers[t] == layer && kept[t] != 0) table.triangle_index.push_back(level_index(t));
      }
    }
    // Debian's Embree is built with ray masks: a ray sees this geometry iff
    // (ray.mask & (1 << layer)) != 0, which is how layer_mask hides layers without filters.
    rtcSetGeometryMask(geometry, 1u << layer);
    out->mask |= 1u << layer;
    rtcCommitGeometry(geometry);
    const uint32_t geom_id = rtcAttachGeometry(out->scene.get(), geometry);
    rtcReleaseGeometry(geometry);  // the scene holds it now
    if (geom_id >= out->geometries.size()) out->geometries.resize(geom_id + 1);
    out->geometries[geom_id] = std::move(table);
  }
  rtcReleaseBuffer(vertices);  // the geometries hold it now
  if (failed) return false;
  rtcCommitScene(out->scene.get());
  out->geometries.shrink_to_fit();
  return rtcGetDeviceError(rtc_device) == RTC_ERROR_NONE;
}

// The triangles of part `part_id` (0: the static mesh), compacted: only the vertices they use.
struct PartMesh {
  MeshData mesh;
  std::vector<uint8_t> layers;
  std::vector<uint8_t> kept;
  std::vector<uint32_t> level_index;
};

PartMesh ExtractPart(const MeshData& mesh, const std::vector<uint8_t>& layers,
                     const std::vector<uint8_t>& kept, uint32_t part_id) {
  PartMesh out;
  std::vector<uint32_t> remap(mesh.vertex_count(), std::numeric_limits<uint32_t>::max());
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    if (mesh.part_ids[t] != part_id) continue;
    for (int corner = 0; corner < 3; ++corner) {
      const uint32_t v = mesh.indices[3 * t + static_cast<size_t>(corner)];
      if (remap[v] == std::numeric_limits<uint32_t>::max()) {
        remap[v] = static_cast<uint32_t>(out.mesh.positions.size() / 3);
        out.mesh.positions.insert(out.mesh.positions.end(), &mesh.positions[3 * size_t{v}],
                                  &mesh.positions[3 * size_t{v}] + 3);
      }
      out.mesh.indices.push_back(remap[v]);
    }
    out.layers.push_back(layers[t]);
    out.kept.push_back(kept[t]);
    out.level_index.push_back(static_cast<uint32_t>(t));
  }
  return out;
}

// Embree's column-major 3x4 affine transform of `motion` (local -> world).
std::array<float, 12> InstanceTransform(const core::PartMotion& motion) {
  const glm::mat3 r = glm::mat3_cast(motion.rotation);
  return {r[0][0], r[0][1], r[0][2], r[1][0],           r[1][1],           r[1][2],
          r[2][0], r[2][1], r[2][2], motion.position.x, motion.position.y, motion.position.z};
}

// A top-level scene: the static scene at identity (geomID 0, when it has triangles) and one
// instance per part (geomID i + 1) at `motions[i]`. `instances` receives the parts' instance
// geometries (held by the scene). Null when Embree fails.
RTCScene NewTopScene(RTCDevice device, const TriangleScene& static_scene,
                     const std::vector<TriangleScene>& parts,
                     std::span<const core::PartMotion> motions,
                     std::vector<RTCGeometry>* instances) {
  RTCScene top = rtcNewScene(device);
  if (top == nullptr) return nullptr;
  // Recommitted whenever a part moves: a quick build of a few instances, robust like the rest.
  rtcSetSceneFlags(top, RTCSceneFlags(RTC_SCENE_FLAG_DYNAMIC | RTC_SCENE_FLAG_ROBUST));
  rtcSetSceneBuildQuality(top, RTC_BUILD_QUALITY_LOW);
  auto attach = [&](const TriangleScene& scene, const core::PartMotion* motion, uint32_t id) {
    RTCGeometry instance = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    if (instance == nullptr) return static_cast<RTCGeometry>(nullptr);
    rtcSetGeometryInstancedScene(instance, scene.scene.get());
    const std::array<float, 12> m = InstanceTransform(motion ? *motion : core::PartMotion{});
    rtcSetGeometryTransform(instance, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m.data());
    rtcSetGeometryMask(instance, scene.mask);
    rtcCommitGeometry(instance);
    rtcAttachGeometryByID(top, instance, id);
    rtcReleaseGeometry(instance);  // the scene holds it
    return instance;
  };
  if (static_scene.mask != 0) attach(static_scene, nullptr, kStaticInstance);
  instances->clear();
  for (size_t i = 0; i < parts.size(); ++i) {
    RTCGeometry instance = attach(parts[i], &motions[i], static_cast<uint32_t>(i + 1));
    if (instance == nullptr) {
      rtcReleaseScene(top);
      return nullptr;
    }
    instances->push_back(instance);
  }
  rtcCommitScene(top);
  return top;
}

}  // namespace

Level::Level() = default;
Level::~Level() = default;

core::StatusOr<std::shared_ptr<const Level>> Level::Build(
    const EmbreeDevice& device, const MeshData& mesh, const std::vector<uint8_t>& layers,
    std::string level_id, uint64_t version, const std::string& source_name, double parse_ms) {
  const Clock::time_point start = Clock::now();
  if (core::Status status = Validate(mesh, layers, source_name); !status.ok()) return status;
  if (core::Status status = ValidateParts(mesh, source_name); !status.ok()) return status;

  const size_t triangle_count = mesh.triangle_count();
  const size_t vertex_count = mesh.vertex_count();

  // Per layer: triangle counts (all); the triangles that go into the scene (non-degenerate).
  std::array<uint64_t, kLayerCount> layer_counts{};
  std::vector<uint8_t> kept(triangle_count, 0);
  glm::vec3 bounds_min(std::numeric_limits<float>::infinity());
  glm::vec3 bounds_max(-std::numeric_limits<float>::infinity());
  size_t degenerate_count = 0;
  std::map<uint32_t, size_t> part_triangles;  // movable part id -> triangles
  for (size_t t = 0; t < triangle_count; ++t) {
    ++layer_counts[layers[t]];
    for (int corner = 0; corner < 3; ++corner) {
      const glm::vec3 p = Vertex(mesh, mesh.indices[3 * t + static_cast<size_t>(corner)]);
      bounds_min = glm::min(bounds_min, p);
      bounds_max = glm::max(bounds_max, p);
    }
    if (IsDegenerate(mesh, t)) {
      ++degenerate_count;
    } else {
      kept[t] = 1;
    }
    if (!mesh.part_ids.empty() && mesh.part_ids[t] != 0) ++part_triangles[mesh.part_ids[t]];
  }

  std::shared_ptr<Level> level(new Level());
  level->impl_ = std::make_unique<Impl>();
  Impl& impl = *level->impl_;
  RTCDevice rtc_device = device.get();
  bool embree_failed = false;

  const int64_t embree_bytes = device.MeasureBuild([&] {
    rtcGetDeviceError(rtc_device);  // clears this thread's stale error code
    if (part_triangles.empty()) {
      embree_failed =
          !BuildTriangleScene(device, {&mesh, &layers, &kept, nullptr}, &impl.static_scene);
      return;
    }
    // Static mesh and each part: its own compacted scene (own BVH, its local frame).
    PartMesh static_mesh = ExtractPart(mesh, layers, kept, 0);
    if (!static_mesh.layers.empty()) {
      embree_failed = !BuildTriangleScene(
          device,
          {&static_mesh.mesh, &static_mesh.layers, &static_mesh.kept, &static_mesh.level_index},
          &impl.static_scene);
    }
    impl.parts.reserve(part_triangles.size());
    for (const auto& [part_id, count] : part_triangles) {
      if (embree_failed) return;
      (void)count;
      PartMesh part = ExtractPart(mesh, layers, kept, part_id);
      impl.parts.emplace_back();
      embree_failed = !BuildTriangleScene(
          device, {&part.mesh, &part.layers, &part.kept, &part.level_index}, &impl.parts.back());
      core::PartMotion rest;
      rest.part_id = part_id;
      impl.rest.push_back(rest);
    }
    if (embree_failed) return;
    std::vector<RTCGeometry> instances;
    impl.rest_top = NewTopScene(rtc_device, impl.static_scene, impl.parts, impl.rest, &instances);
    embree_failed = impl.rest_top == nullptr || rtcGetDeviceError(rtc_device) != RTC_ERROR_NONE;
  });
  if (embree_failed) {
    return core::Internal(source_name + ": Embree could not build the scene (see the log)");
  }
  rtcRetainDevice(rtc_device);
  impl.device = rtc_device;

  LevelInfo& info = level->info_;
  info.level_id = std::move(level_id);
  info.version = version;
  info.triangle_count = triangle_count;
  info.vertex_count = vertex_count;
  info.bounds_min = bounds_min;
  info.bounds_max = bounds_max;
  info.memory_bytes =
      static_cast<uint64_t>(std::max<int64_t>(embree_bytes, 0)) + impl.SideTableBytes();
  info.layer_triangle_counts.assign(layer_counts.begin(), layer_counts.end());
  for (const auto& [part_id, count] : part_triangles) info.part_ids.push_back(part_id);
  const double build_only_ms = MillisecondsSince(start);
  info.build_ms = parse_ms + build_only_ms;
  spdlog::debug(
      "level {} v{} ({}): {} triangles ({} degenerate, not in the scene), {} movable parts, {} "
      "bytes, built in {:.1f} ms",
      QuoteInput(info.level_id), info.version, source_name, triangle_count, degenerate_count,
      info.part_ids.size(), info.memory_bytes, build_only_ms);
  return std::shared_ptr<const Level>(std::move(level));
}

int Level::PartIndex(uint32_t part_id) const {
  const auto found = std::lower_bound(info_.part_ids.begin(), info_.part_ids.end(), part_id);
  if (part_id == 0 || found == info_.part_ids.end() || *found != part_id) return -1;
  return static_cast<int>(found - info_.part_ids.begin());
}

const core::PartMotion* Level::FindPart(uint32_t part_id) const {
  const int index = PartIndex(part_id);
  return index < 0 ? nullptr : &impl_->rest[static_cast<size_t>(index)];
}

namespace {

core::GroundHit Miss() { return core::GroundHit{}; }

// The unit direction of `ray`, or false when the ray is a miss by contract (zero or non-finite
// direction, non-finite origin, max_distance_m <= 0 or NaN).
bool Prepare(const core::GroundRay& ray, glm::vec3* unit_direction) {
  if (!(ray.max_distance_m > 0.0f) || !IsFinite(ray.origin) || !IsFinite(ray.direction)) {
    return false;
  }
  const float length2 = glm::dot(ray.direction, ray.direction);
  if (length2 == 1.0f) {  // already unit (the solver's straight-down rays): no root, no divide
    *unit_direction = ray.direction;
    return true;
  }
  const float length = std::sqrt(length2);
  if (!(length > 0.0f) || !std::isfinite(length)) return false;
  *unit_direction = ray.direction / length;
  return true;
}

// What Embree answered for one ray, before it is a GroundHit.
struct RawHit {
  float t = 0.0f;
  glm::vec3 ng{0.0f};  // object space of the scene hit (world for the static scene)
  uint32_t geom_id = RTC_INVALID_GEOMETRY_ID;
  uint32_t prim_id = 0;
  uint32_t inst_id = RTC_INVALID_GEOMETRY_ID;
};

// Traces `rays` on `scene` as packets of 8 (single rays for small remainders) and turns each hit
// into a GroundHit with `make(ray, unit_direction, raw)`.
template <typename MakeHit>
void Trace(RTCScene scene, std::span<const core::GroundRay> rays, std::span<core::GroundHit> hits,
           const MakeHit& make) {
  const size_t count = std::min(rays.size(), hits.size());
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);  // incoherent: feet of many characters point anywhere

  size_t begin = 0;
  while (count - begin > kMaxSingleRays) {
    const size_t lanes = std::min(kPacketSize, count - begin);
    RTCRayHit8 packet;  // RTC_ALIGN(32): on the stack, no allocation
    alignas(32) int valid[kPacketSize];
    std::array<glm::vec3, kPacketSize> directions;
    for (size_t lane = 0; lane < kPacketSize; ++lane) {
      const bool active = lane < lanes && Prepare(rays[begin + lane], &directions[lane]);
      valid[lane] = active ? -1 : 0;
      const glm::vec3 origin = active ? rays[begin + lane].origin : glm::vec3(0.0f);
      const glm::vec3 direction = active ? directions[lane] : glm::vec3(0.0f, -1.0f, 0.0f);
      packet.ray.org_x[lane] = origin.x;
      packet.ray.org_y[lane] = origin.y;
      packet.ray.org_z[lane] = origin.z;
      packet.ray.dir_x[lane] = direction.x;
      packet.ray.dir_y[lane] = direction.y;
      packet.ray.dir_z[lane] = direction.z;
      packet.ray.tnear[lane] = 0.0f;
      packet.ray.tfar[lane] = active ? rays[begin + lane].max_distance_m : -1.0f;
      packet.ray.time[lane] = 0.0f;
      packet.ray.mask[lane] = active ? rays[begin + lane].layer_mask : 0u;
      packet.ray.id[lane] = static_cast<unsigned>(lane);
      packet.ray.flags[lane] = 0;
      packet.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect8(valid, scene, &context, &packet);
    for (size_t lane = 0; lane < lanes; ++lane) {
      const uint32_t geom_id = packet.hit.geomID[lane];
      if (valid[lane] == 0 || geom_id == RTC_INVALID_GEOMETRY_ID) {
        hits[begin + lane] = Miss();
        continue;
      }
      const RawHit raw{packet.ray.tfar[lane],
                       {packet.hit.Ng_x[lane], packet.hit.Ng_y[lane], packet.hit.Ng_z[lane]},
                       geom_id,
                       packet.hit.primID[lane],
                       packet.hit.instID[0][lane]};
      hits[begin + lane] = make(rays[begin + lane], directions[lane], raw);
    }
    begin += lanes;
  }
  for (; begin < count; ++begin) {
    const core::GroundRay& ray = rays[begin];
    glm::vec3 direction;
    if (!Prepare(ray, &direction)) {
      hits[begin] = Miss();
      continue;
    }
    RTCRayHit single;
    single.ray.org_x = ray.origin.x;
    single.ray.org_y = ray.origin.y;
    single.ray.org_z = ray.origin.z;
    single.ray.dir_x = direction.x;
    single.ray.dir_y = direction.y;
    single.ray.dir_z = direction.z;
    single.ray.tnear = 0.0f;
    single.ray.tfar = ray.max_distance_m;
    single.ray.time = 0.0f;
    single.ray.mask = ray.layer_mask;
    single.ray.id = 0;
    single.ray.flags = 0;
    single.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    single.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &context, &single);
    if (single.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
      hits[begin] = Miss();
      continue;
    }
    const RawHit raw{single.ray.tfar,
                     {single.hit.Ng_x, single.hit.Ng_y, single.hit.Ng_z},
                     single.hit.geomID,
                     single.hit.primID,
                     single.hit.instID[0]};
    hits[begin] = make(ray, direction, raw);
  }
}

// Rays on a top-level scene of instances: the static scene (instance 0) or part i (instance
// i + 1) at `motions[i]`; normals rotated to world space, the part reported.
void TraceInstanced(RTCScene top, const TriangleScene& static_scene,
                    const std::vector<TriangleScene>& parts,
                    std::span<const core::PartMotion> motions,
                    std::span<const core::GroundRay> rays, std::span<core::GroundHit> hits) {
  Trace(top, rays, hits,
        [&](const core::GroundRay& ray, const glm::vec3& direction, const RawHit& raw) {
          if (raw.inst_id == kStaticInstance || raw.inst_id > parts.size()) {
            return static_scene.MakeHit(ray.origin, direction, raw.t, raw.ng, raw.geom_id,
                                        raw.prim_id);
          }
          const size_t part = raw.inst_id - 1;
          const core::PartMotion& motion = motions[part];
          core::GroundHit hit = parts[part].MakeHit(
              ray.origin, direction, raw.t, motion.rotation * raw.ng, raw.geom_id, raw.prim_id);
          hit.part_id = motion.part_id;
          return hit;
        });
}

}  // namespace

void Level::CastRays(std::span<const core::GroundRay> rays, std::span<core::GroundHit> hits) const {
  const Impl& impl = *impl_;
  if (impl.rest_top != nullptr) {
    TraceInstanced(impl.rest_top, impl.static_scene, impl.parts, impl.rest, rays, hits);
    return;
  }
  const TriangleScene& scene = impl.static_scene;
  Trace(scene.scene.get(), rays, hits,
        [&scene](const core::GroundRay& ray, const glm::vec3& direction, const RawHit& raw) {
          return scene.MakeHit(ray.origin, direction, raw.t, raw.ng, raw.geom_id, raw.prim_id);
        });
}

namespace {

// Appends the triangles `scene` holds, read back from Embree's buffers.
void ExportScene(const TriangleScene& scene, std::vector<float>* positions,
                 std::vector<uint32_t>* indices, std::vector<uint8_t>* layers) {
  const auto base = static_cast<uint32_t>(positions->size() / 3);
  bool vertices_done = false;
  for (uint32_t geom_id = 0; geom_id < scene.geometries.size(); ++geom_id) {
    const TriangleScene::Geometry& table = scene.geometries[geom_id];
    if (table.prim_count == 0) continue;
    RTCGeometry geometry = rtcGetGeometry(scene.scene.get(), geom_id);
    if (!vertices_done) {
      const auto* vertices =
          static_cast<const float*>(rtcGetGeometryBufferData(geometry, RTC_BUFFER_TYPE_VERTEX, 0));
      positions->insert(positions->end(), vertices, vertices + 3 * size_t{scene.vertex_count});
      vertices_done = true;
    }
    const auto* index_data =
        static_cast<const uint32_t*>(rtcGetGeometryBufferData(geometry, RTC_BUFFER_TYPE_INDEX, 0));
    for (size_t i = 0; i < 3 * size_t{table.prim_count}; ++i) {
      indices->push_back(base + index_data[i]);
    }
    layers->insert(layers->end(), table.prim_count, static_cast<uint8_t>(table.layer));
  }
}

}  // namespace

void Level::ExportMesh(std::vector<float>* positions, std::vector<uint32_t>* indices,
                       std::vector<uint8_t>* layers) const {
  positions->clear();
  indices->clear();
  layers->clear();
  ExportScene(impl_->static_scene, positions, indices, layers);
  for (const TriangleScene& part : impl_->parts) ExportScene(part, positions, indices, layers);
}

// ---------------------------------------------------------------------------------------------
// PosedLevel

PosedLevel::PosedLevel(std::shared_ptr<const Level> level) : level_(std::move(level)) {
  const Level::Impl& impl = *level_->impl_;
  if (impl.parts.empty()) return;
  motions_ = impl.rest;
  top_ = NewTopScene(impl.device, impl.static_scene, impl.parts, motions_, &instances_);
  if (top_ == nullptr) spdlog::error("Embree could not build a top-level scene (see the log)");
}

PosedLevel::~PosedLevel() {
  if (top_ != nullptr) rtcReleaseScene(top_);
}

namespace {

bool IsFinite(const glm::quat& q) {
  return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(q.w);
}

}  // namespace

core::Status PosedLevel::SetParts(std::span<const core::PartMotion> parts,
                                  const std::string& prefix) {
  for (size_t i = 0; i < parts.size(); ++i) {
    const core::PartMotion& p = parts[i];
    if (level_->PartIndex(p.part_id) < 0) {
      return core::InvalidArgument(prefix + "[" + std::to_string(i) + "].part_id " +
                                   std::to_string(p.part_id) + " is not a part of level '" +
                                   QuoteInput(level_->info().level_id) + "'");
    }
    if (!IsFinite(p.position) || !IsFinite(p.rotation) || !IsFinite(p.velocity_mps) ||
        !IsFinite(p.angular_velocity_rps) || glm::dot(p.rotation, p.rotation) <= 0.0f) {
      return core::InvalidArgument(prefix + "[" + std::to_string(i) +
                                   "] has a non-finite value or a zero rotation");
    }
  }
  bool moved = false;
  for (const core::PartMotion& p : parts) {
    const size_t index = static_cast<size_t>(level_->PartIndex(p.part_id));
    core::PartMotion& motion = motions_[index];
    const glm::quat rotation = glm::normalize(p.rotation);
    const bool changed = motion.position != p.position || motion.rotation != rotation;
    motion = p;
    motion.rotation = rotation;
    if (!changed || top_ == nullptr) continue;
    const std::array<float, 12> m = InstanceTransform(motion);
    rtcSetGeometryTransform(instances_[index], 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m.data());
    rtcCommitGeometry(instances_[index]);
    moved = true;
  }
  if (moved) rtcCommitScene(top_);  // the top level only: a few instances
  return core::Status::Ok();
}

void PosedLevel::CastRays(std::span<const core::GroundRay> rays,
                          std::span<core::GroundHit> hits) const {
  if (top_ == nullptr) {
    level_->CastRays(rays, hits);
    return;
  }
  const Level::Impl& impl = *level_->impl_;
  TraceInstanced(top_, impl.static_scene, impl.parts, motions_, rays, hits);
}

const core::PartMotion* PosedLevel::FindPart(uint32_t part_id) const {
  const int index = level_->PartIndex(part_id);
  return index < 0 || motions_.empty() ? nullptr : &motions_[static_cast<size_t>(index)];
}

}  // namespace footfall::level
