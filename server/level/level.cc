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

}  // namespace

// The (geomID, primID) -> (layer, level triangle index) tables: one geometry per non-empty layer,
// its primitives in load order minus degenerate triangles.
struct Level::Impl {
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

  // One hit from Embree's answer: `t` is in meters (the direction was normalized) and `ng` the
  // unnormalized geometric normal in object space, which is world space here (no instances).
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

  EmbreeScene scene;                 // committed once, never modified
  std::vector<Geometry> geometries;  // indexed by Embree geomID

  size_t SideTableBytes() const {
    size_t bytes = sizeof(Level) + sizeof(Impl) + geometries.capacity() * sizeof(Geometry);
    for (const Geometry& g : geometries) bytes += g.triangle_index.capacity() * sizeof(uint32_t);
    return bytes;
  }
};

Level::Level() = default;
Level::~Level() = default;

core::StatusOr<std::shared_ptr<const Level>> Level::Build(
    const EmbreeDevice& device, const MeshData& mesh, const std::vector<uint8_t>& layers,
    std::string level_id, uint64_t version, const std::string& source_name, double parse_ms) {
  const Clock::time_point start = Clock::now();
  if (core::Status status = Validate(mesh, layers, source_name); !status.ok()) return status;

  const size_t triangle_count = mesh.triangle_count();
  const size_t vertex_count = mesh.vertex_count();

  // Per layer: triangle counts (all) and the triangles that go into the scene (non-degenerate).
  std::array<uint64_t, kLayerCount> layer_counts{};
  std::array<uint32_t, kLayerCount> kept_counts{};
  std::vector<uint8_t> kept(triangle_count, 0);
  glm::vec3 bounds_min(std::numeric_limits<float>::infinity());
  glm::vec3 bounds_max(-std::numeric_limits<float>::infinity());
  size_t degenerate_count = 0;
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
      ++kept_counts[layers[t]];
    }
  }

  std::shared_ptr<Level> level(new Level());
  level->impl_ = std::make_unique<Impl>();
  Impl& impl = *level->impl_;
  RTCDevice rtc_device = device.get();
  bool embree_failed = false;

  const int64_t embree_bytes = device.MeasureBuild([&] {
    rtcGetDeviceError(rtc_device);  // clears this thread's stale error code
    impl.scene = device.NewScene(kSceneFlags);
    if (!impl.scene) {
      embree_failed = true;
      return;
    }
    rtcSetSceneBuildQuality(impl.scene.get(), kBuildQuality);

    // One vertex buffer shared by every layer's geometry, owned by Embree (no copy of ours
    // survives the build). Float3 vertex buffers need one float of padding at the end: Embree
    // reads them with 16-byte loads.
    RTCBuffer vertices = rtcNewBuffer(rtc_device, (3 * vertex_count + 1) * sizeof(float));
    if (vertices == nullptr) {
      embree_failed = true;
      return;
    }
    auto* vertex_data = static_cast<float*>(rtcGetBufferData(vertices));
    std::memcpy(vertex_data, mesh.positions.data(), 3 * vertex_count * sizeof(float));
    vertex_data[3 * vertex_count] = 0.0f;

    for (uint32_t layer = 0; layer < kLayerCount && !embree_failed; ++layer) {
      if (kept_counts[layer] == 0) continue;
      RTCGeometry geometry = rtcNewGeometry(rtc_device, RTC_GEOMETRY_TYPE_TRIANGLE);
      if (geometry == nullptr) {
        embree_failed = true;
        break;
      }
      rtcSetGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices, 0,
                           3 * sizeof(float), vertex_count);
      auto* index_data = static_cast<uint32_t*>(
          rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                  3 * sizeof(uint32_t), kept_counts[layer]));
      if (index_data == nullptr) {
        rtcReleaseGeometry(geometry);
        embree_failed = true;
        break;
      }
      Impl::Geometry table;
      table.layer = layer;
      bool contiguous = true;
      uint32_t prim = 0;
      for (size_t t = 0; t < triangle_count; ++t) {
        if (layers[t] != layer || kept[t] == 0) continue;
        if (prim == 0) table.first_triangle = static_cast<uint32_t>(t);
        contiguous = contiguous && t == table.first_triangle + prim;
        std::memcpy(index_data + 3 * size_t{prim}, &mesh.indices[3 * t], 3 * sizeof(uint32_t));
        ++prim;
      }
      table.prim_count = prim;
      if (!contiguous) {
        table.triangle_index.reserve(prim);
        for (size_t t = 0; t < triangle_count; ++t) {
          if (layers[t] == layer && kept[t] != 0) {
            table.triangle_index.push_back(static_cast<uint32_t>(t));
          }
        }
      }
      // Debian's Embree is built with ray masks: a ray sees this geometry iff
      // (ray.mask & (1 << layer)) != 0, which is how layer_mask hides layers without filters.
      rtcSetGeometryMask(geometry, 1u << layer);
      rtcCommitGeometry(geometry);
      const uint32_t geom_id = rtcAttachGeometry(impl.scene.get(), geometry);
      rtcReleaseGeometry(geometry);  // the scene holds it now
      if (geom_id >= impl.geometries.size()) impl.geometries.resize(geom_id + 1);
      impl.geometries[geom_id] = std::move(table);
    }
    rtcReleaseBuffer(vertices);  // the geometries hold it now
    if (embree_failed) return;
    rtcCommitScene(impl.scene.get());
    embree_failed = rtcGetDeviceError(rtc_device) != RTC_ERROR_NONE;
  });
  if (embree_failed) {
    return core::Internal(source_name + ": Embree could not build the scene (see the log)");
  }
  impl.geometries.shrink_to_fit();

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
  const double build_only_ms = MillisecondsSince(start);
  info.build_ms = parse_ms + build_only_ms;
  spdlog::debug(
      "level {} v{} ({}): {} triangles ({} degenerate, not in the scene), {} bytes, "
      "built in {:.1f} ms",
      QuoteInput(info.level_id), info.version, source_name, triangle_count, degenerate_count,
      info.memory_bytes, build_only_ms);
  return std::shared_ptr<const Level>(std::move(level));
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

}  // namespace

void Level::CastRays(std::span<const core::GroundRay> rays, std::span<core::GroundHit> hits) const {
  const size_t count = std::min(rays.size(), hits.size());
  RTCScene scene = impl_->scene.get();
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
      hits[begin + lane] =
          valid[lane] != 0 && geom_id != RTC_INVALID_GEOMETRY_ID
              ? impl_->MakeHit(
                    rays[begin + lane].origin, directions[lane], packet.ray.tfar[lane],
                    {packet.hit.Ng_x[lane], packet.hit.Ng_y[lane], packet.hit.Ng_z[lane]}, geom_id,
                    packet.hit.primID[lane])
              : Miss();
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
    hits[begin] = single.hit.geomID != RTC_INVALID_GEOMETRY_ID
                      ? impl_->MakeHit(ray.origin, direction, single.ray.tfar,
                                       {single.hit.Ng_x, single.hit.Ng_y, single.hit.Ng_z},
                                       single.hit.geomID, single.hit.primID)
                      : Miss();
  }
}

void Level::ExportMesh(std::vector<float>* positions, std::vector<uint32_t>* indices,
                       std::vector<uint8_t>* layers) const {
  positions->clear();
  indices->clear();
  layers->clear();
  for (uint32_t geom_id = 0; geom_id < impl_->geometries.size(); ++geom_id) {
    const Impl::Geometry& table = impl_->geometries[geom_id];
    if (table.prim_count == 0) continue;
    RTCGeometry geometry = rtcGetGeometry(impl_->scene.get(), geom_id);
    if (positions->empty()) {
      const auto* vertices =
          static_cast<const float*>(rtcGetGeometryBufferData(geometry, RTC_BUFFER_TYPE_VERTEX, 0));
      positions->assign(vertices, vertices + 3 * info_.vertex_count);
    }
    const auto* index_data =
        static_cast<const uint32_t*>(rtcGetGeometryBufferData(geometry, RTC_BUFFER_TYPE_INDEX, 0));
    indices->insert(indices->end(), index_data, index_data + 3 * size_t{table.prim_count});
    layers->insert(layers->end(), table.prim_count, static_cast<uint8_t>(table.layer));
  }
}

}  // namespace footfall::level
