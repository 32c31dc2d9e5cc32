#include "tests/bench/raw_embree.h"

#include <algorithm>
#include <cstring>
#include <limits>

namespace footfall::bench {

RawEmbreeScene::RawEmbreeScene(RTCDevice device, const level::MeshData& mesh, int scene_flags) {
  scene_ = rtcNewScene(device);
  rtcSetSceneFlags(scene_, static_cast<RTCSceneFlags>(scene_flags));
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  // Vertex buffers get one float of padding: Embree reads 16 bytes for the last vertex.
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0,
                                                               RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                               mesh.vertex_count() + 1));
  std::memcpy(vertices, mesh.positions.data(), mesh.positions.size() * sizeof(float));
  auto* indices = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(uint32_t), mesh.triangle_count()));
  std::memcpy(indices, mesh.indices.data(), mesh.indices.size() * sizeof(uint32_t));
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene_, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene_);
}

RawEmbreeScene::~RawEmbreeScene() { rtcReleaseScene(scene_); }

uint64_t RawEmbreeScene::Intersect1(std::span<const core::GroundRay> rays) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  uint64_t hits = 0;
  for (const core::GroundRay& ray : rays) {
    RTCRayHit rh;
    rh.ray.org_x = ray.origin.x;
    rh.ray.org_y = ray.origin.y;
    rh.ray.org_z = ray.origin.z;
    rh.ray.dir_x = ray.direction.x;
    rh.ray.dir_y = ray.direction.y;
    rh.ray.dir_z = ray.direction.z;
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = ray.max_distance_m;
    rh.ray.mask = ray.layer_mask;
    rh.ray.flags = 0;
    rh.ray.time = 0.0f;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_, &context, &rh);
    hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
  }
  return hits;
}

uint64_t RawEmbreeScene::Intersect8(std::span<const core::GroundRay> rays) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  uint64_t hits = 0;
  for (size_t base = 0; base < rays.size(); base += 8) {
    alignas(32) RTCRayHit8 rh;
    alignas(32) int valid[8];
    const size_t n = std::min<size_t>(8, rays.size() - base);
    for (size_t i = 0; i < 8; ++i) {
      const core::GroundRay& ray = rays[base + std::min(i, n - 1)];
      valid[i] = i < n ? -1 : 0;
      rh.ray.org_x[i] = ray.origin.x;
      rh.ray.org_y[i] = ray.origin.y;
      rh.ray.org_z[i] = ray.origin.z;
      rh.ray.dir_x[i] = ray.direction.x;
      rh.ray.dir_y[i] = ray.direction.y;
      rh.ray.dir_z[i] = ray.direction.z;
      rh.ray.tnear[i] = 0.0f;
      rh.ray.tfar[i] = ray.max_distance_m;
      rh.ray.mask[i] = ray.layer_mask;
      rh.ray.flags[i] = 0;
      rh.ray.time[i] = 0.0f;
      rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect8(valid, scene_, &context, &rh);
    for (size_t i = 0; i < n; ++i) hits += rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
  }
  return hits;
}

}  // namespace footfall::bench
