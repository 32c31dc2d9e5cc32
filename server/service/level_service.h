// LevelService: load, upload, list, unload levels and raycast them. Synchronous gRPC API: loads
// and builds take real time (file I/O, BVH build) and run on gRPC's sync thread pool, never on
// the callback reaction threads that serve frames.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>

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
  std::atomic<uint64_t> loads_committed{0};    // LoadLevel calls that became a level version
  std::atomic<uint64_t> reloads{0};  // loads and uploads that replaced a level already loaded
};

// UploadLevel commits only when the client half-closes the stream normally and, when the header
// gives `expected_triangle_count` (non-zero), exactly that many triangles have arrived. A call
// that is cancelled, exceeds its deadline or loses its connection commits nothing, even when the
// loss comes while the level is being built, and frees its mesh when the handler returns.
// Memory is reserved from what has arrived, never from the header's claim.
//
// Limits (limits.h): LoadLevel and UploadLevel calls beyond max_concurrent_loads /
// max_concurrent_uploads are refused at once with RESOURCE_EXHAUSTED. An upload still receiving
// after upload_max_open_s, or that received nothing for upload_max_idle_s, is ended by the
// service's watchdog thread with RESOURCE_EXHAUSTED naming the limit (chosen over
// DEADLINE_EXCEEDED, which a client reads as its own deadline) and commits nothing.
class LevelService final : public ::footfall::v1::LevelService::Service {
 public:
  // `store` must outlive the service. `asset_root` bounds every LoadLevel path.
  // Starts the upload watchdog thread; the destructor stops it.
  LevelService(level::LevelStore* store, std::filesystem::path asset_root, const Limits& limits);
  ~LevelService() override;
  LevelService(const LevelService&) = delete;
  LevelService& operator=(const LevelService&) = delete;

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
  using Clock = std::chrono::steady_clock;
  // One open upload as the watchdog sees it.
  struct UploadClock {
    Clock::time_point opened;
    Clock::time_point last_message;
    bool receiving = true;  // false once the last chunk is in: the build is not cut
    std::string ended_by;   // the watchdog's message when it ended the call, else empty
  };

  // Registers an upload's context for BeginShutdown and the watchdog: UNAVAILABLE when shutting
  // down, RESOURCE_EXHAUSTED at max_concurrent_uploads.
  grpc::Status OpenUpload(grpc::ServerContext* context);
  void CloseUpload(grpc::ServerContext* context);
  // A message arrived (or, with receiving = false, the last one did).
  void UploadProgress(grpc::ServerContext* context, bool receiving);
  // The watchdog's message when it ended this upload, else empty.
  std::string UploadEndedBy(grpc::ServerContext* context);
  // Ends uploads over upload_max_open_s or upload_max_idle_s; sleeps until the next may be.
  void RunWatchdog();

  level::LevelStore* store_;
  std::filesystem::path asset_root_;
  Limits limits_;
  level::LoadLimits load_limits_;
  LevelStats stats_;
  Clock::duration upload_max_open_;
  Clock::duration upload_max_idle_;
  // Guards open_uploads_, loads_in_progress_, shutting_down_ and stopping_.
  std::mutex uploads_mutex_;
  std::condition_variable watchdog_wake_;
  std::unordered_map<grpc::ServerContext*, UploadClock> open_uploads_;
  uint32_t loads_in_progress_ = 0;
  bool shutting_down_ = false;
  bool stopping_ = false;  // the destructor: the watchdog returns
  std::thread watchdog_;   // last: starts once everything above is constructed
};

}  // namespace footfall::service
