// FootPlacementService on gRPC's callback API: Correct (stateless, one frame) and
// StreamCorrections (one Session per stream). Reactions validate, decode, hand off and answer;
// they never block: small frames are solved inline, large ones on the WorkerPool.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include "footfall/v1/placement.grpc.pb.h"
#include "server/core/settings.h"
#include "server/level/level_store.h"
#include "server/service/frame_feed.h"
#include "server/service/frame_solver.h"
#include "server/service/limits.h"
#include "server/service/service_metrics.h"
#include "server/service/worker_pool.h"

namespace footfall::service {

// Counters for tests and logs. Monotonic except active_streams.
struct PlacementStats {
  std::atomic<uint64_t> frames_answered{0};
  std::atomic<uint64_t> frames_skipped{0};
  std::atomic<uint64_t> streams_opened{0};
  std::atomic<int64_t> active_streams{0};
};

class PlacementService final : public ::footfall::v1::FootPlacementService::CallbackService {
 public:
  // `store` and `pool` must outlive the service.
  PlacementService(level::LevelStore* store, WorkerPool* pool, const core::SolverSettings& defaults,
                   const Limits& limits);
  ~PlacementService() override;

  grpc::ServerUnaryReactor* Correct(grpc::CallbackServerContext* context,
                                    const ::footfall::v1::PoseFrame* request,
                                    ::footfall::v1::CorrectionFrame* response) override;
  grpc::ServerBidiReactor<::footfall::v1::PoseFrame, ::footfall::v1::CorrectionFrame>*
  StreamCorrections(grpc::CallbackServerContext* context) override;

  // New calls answer UNAVAILABLE; open streams are finished with UNAVAILABLE after the frame in
  // flight. Returns at once.
  void BeginShutdown();

  const PlacementStats& stats() const { return stats_; }

  // Observability, set before the service is registered (both may stay null: nothing is then
  // recorded or published). `metrics` and `feed` must outlive the service.
  void Observe(ServiceMetrics* metrics, FrameFeed* feed) {
    metrics_ = metrics;
    feed_ = feed;
    stream_method_ =
        metrics != nullptr ? metrics->grpc.Find(kStreamCorrectionsMethod, "bidi_stream") : nullptr;
  }

 private:
  class StreamReactor;
  friend class StreamReactor;
  void Register(StreamReactor* reactor);
  void Unregister(StreamReactor* reactor);
  // Counts a new stream from `peer` against max_streams and max_streams_per_connection; OK, or
  // RESOURCE_EXHAUSTED naming the limit and its value (nothing counted). Release undoes it.
  grpc::Status Admit(const std::string& peer);
  void Release(const std::string& peer);

  level::LevelStore* store_;
  FrameSolver solver_;
  core::SolverSettings defaults_;
  Limits limits_;
  PlacementStats stats_;
  ServiceMetrics* metrics_ = nullptr;
  // StreamCorrections's gRPC counters, resolved once: its calls are counted here, not by the
  // interceptor (service_metrics.h kStreamCorrectionsMethod). Null when metrics are off.
  MethodMetrics* stream_method_ = nullptr;
  FrameFeed* feed_ = nullptr;
  std::atomic<bool> shutting_down_{false};
  std::mutex streams_mutex_;
  std::unordered_set<StreamReactor*> streams_;              // guarded by streams_mutex_
  uint32_t admitted_streams_ = 0;                           // guarded by streams_mutex_
  std::unordered_map<std::string, uint32_t> peer_streams_;  // guarded by streams_mutex_
};

}  // namespace footfall::service
