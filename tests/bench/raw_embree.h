// RawEmbreeScene: the baseline the benchmarks compare footfall against. The same mesh as a
// Level, built straight on Embree's C API with one geometry and no footfall code in the way, and
// traced with rtcIntersect1 (one ray at a time) or rtcIntersect8 (packets of 8).
#pragma once

#include <embree3/rtcore.h>

#include <cstdint>
#include <span>
#include <vector>

#include "server/core/ground_query.h"
#include "server/level/mesh_data.h"

namespace footfall::bench {

class RawEmbreeScene {
 public:
  // `scene_flags` (RTCSceneFlags): the default builds Embree's fastest layout; pass the Level's
  // (RTC_SCENE_FLAG_COMPACT | RTC_SCENE_FLAG_ROBUST) to see what those flags cost.
  RawEmbreeScene(RTCDevice device, const level::MeshData& mesh, int scene_flags = 0);
  ~RawEmbreeScene();
  RawEmbreeScene(const RawEmbreeScene&) = delete;
  RawEmbreeScene& operator=(const RawEmbreeScene&) = delete;

  // Traces every ray; returns how many hit (so the work cannot be optimized away).
  uint64_t Intersect1(std::span<const core::GroundRay> rays) const;
  uint64_t Intersect8(std::span<const core::GroundRay> rays) const;

 private:
  RTCScene scene_ = nullptr;
};

}  // namespace footfall::bench
