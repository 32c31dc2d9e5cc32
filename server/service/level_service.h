// LevelService: load, upload, list, unload levels and raycast them. Synchronous gRPC API: loads
// and builds take real time (file I/O, BVH build) and run on gRPC's sync thread pool, never on
// the callback reaction threads that serve frames.
#pragma once

#include <filesystem>

#include "footfall/v1/level.grpc.pb.h"
#include "server/level/level_file.h"
#include "server/level/level_store.h"
#include "server/service/limits.h"

namespace footfall::service {

class LevelService final : public ::footfall::v1::LevelService::Service {
 public:
  // `store` must outlive the service. `asset_root` bounds every LoadLevel path.
  LevelService(level::LevelStore* store, std::filesystem::path asset_root, const Limits& limits);

  grpc::Status LoadLevel(grpc::ServerContext* context,
                         const ::footfall::v1::LoadLevelRequest* request,
                         ::footfall::v1::LevelInfo* response) override;
  grpc::Status UploadLevel(grpc::ServerContext* context,
                           grpc::ServerReader<::footfall::v1::UploadLevelChunk>* reader,
                           ::footfall::v1::LevelInfo* response) override;
  grpc::Status UnloadLevel(grpc::ServerContext* context,
                           const ::footfall::v1::UnloadLevelRequest* request,
                           ::footfall::v1::UnloadLevelResponse* response) override;
  grpc::Status ListLevels(grpc::ServerContext* context,
                          const ::footfall::v1::ListLevelsRequest* request,
                          ::footfall::v1::ListLevelsResponse* response) override;
  grpc::Status Raycast(grpc::ServerContext* context, const ::footfall::v1::RaycastRequest* request,
                       ::footfall::v1::RaycastResponse* response) override;

 private:
  level::LevelStore* store_;
  std::filesystem::path asset_root_;
  Limits limits_;
  level::LoadLimits load_limits_;
};

}  // namespace footfall::service
