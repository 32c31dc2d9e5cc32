// The load generator's view of the server's levels: upload a mesh (UploadLevel, one chunk per
// group, chunks of at most 65,536 triangles, each self-contained), read a level's bounds, and
// cast rays through the Raycast RPC (so characters can be placed on any server's level).
#pragma once

#include <grpcpp/grpcpp.h>

#include <string>

#include "footfall/v1/level.grpc.pb.h"
#include "server/core/ground_query.h"
#include "server/level/mesh_data.h"

namespace footfall::load {

namespace pb = ::footfall::v1;

// Uploads `mesh` as `level_id` (a new version when it exists). Group names become chunk names
// and explicit group layers chunk layers. `timeout_ms` bounds the whole upload.
grpc::Status UploadMesh(pb::LevelService::Stub* stub, const std::string& level_id,
                        const level::MeshData& mesh, int timeout_ms, pb::LevelInfo* info);

// NOT_FOUND when the server does not hold `level_id`.
grpc::Status FindLevel(pb::LevelService::Stub* stub, const std::string& level_id,
                       pb::LevelInfo* info);

// core::GroundQuery over the Raycast RPC. A failed call reports every ray as a miss and counts
// in failures().
class RemoteGround final : public core::GroundQuery {
 public:
  RemoteGround(pb::LevelService::Stub* stub, std::string level_id)
      : stub_(stub), level_id_(std::move(level_id)) {}
  void CastRays(std::span<const core::GroundRay> rays,
                std::span<core::GroundHit> hits) const override;
  size_t failures() const { return failures_; }

 private:
  pb::LevelService::Stub* stub_;
  std::string level_id_;
  mutable size_t failures_ = 0;
};

}  // namespace footfall::load
