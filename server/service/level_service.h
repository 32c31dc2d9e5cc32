// LevelService: load, upload, list, unload levels and raycast them. Synchronous gRPC API: loads
// and builds take real time (file I/O, BVH build) and run on gRPC's sync thread pool, never on
// the callback reaction threads that serve frames.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <unordered_set>

#include "footfall/v1/level.grpc.pb.h"
#include "server/level/level_file.h"
#include "server/level/level_store.h"
#include "server/service/limits.h"

namespace footfall::service {

// Counters of LevelService's long calls, read by Server::Shutdown, tests and tools (relaxed
// atomics; a snapshot may mix moments).
struct LevelStats {
  std::atomic<int64_t> active_uploads{0};     // UploadLevel calls in progress
  std::atomic<int64_t> active_loads{0};       // LoadLevel calls in progress
  std::atomic<int64_t> upload_bytes_held{0};  // mesh bytes held by open uploads, freed as each ends
  std::atomic<uint64_t> uploads_committed{0};  // uploads that became a level version
  std::atomic<uint64_t> uploads_abandoned{0};  // cancelled, timed out or broken: nothing committed
};

// UploadLevel commits only when the client half-closes the stream normally and, when the header
// gives `expected_triangle_count` (non-zero), exactly that many triangles have arrived. A call
// that is cancelled, exceeds its deadline or loses its connection commits nothing, even when the
// loss comes while the level is being built, and frees its mesh when the handler returns.
// Memory is reserved from what has arrived, never from the header's claim.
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

  // Cancels every open upload (nothing of them is committed) and refuses new ones with
  // UNAVAILABLE, so that a shutdown never waits for a client that is still sending. Idempotent.
  void BeginShutdown();

  const LevelStats& stats() const { return stats_; }

 private:
  // Registers an upload's context for BeginShutdown; false when shutting down.
  bool OpenUpload(grpc::ServerContext* context);
  void CloseUpload(grpc::ServerContext* context);

  level::LevelStore* store_;
  std::filesystem::path asset_root_;
  Limits limits_;
  level::LoadLimits load_limits_;
  LevelStats stats_;
  std::mutex uploads_mutex_;  // guards open_uploads_ and shutting_down_
  std::unordered_set<grpc::ServerContext*> open_uploads_;
  bool shutting_down_ = false;
};

}  // namespace footfall::service
