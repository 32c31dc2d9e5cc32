// LoadStream: one StreamCorrections stream of the open-loop load generator. Frames are sent when
// the scheduler says (Send), whatever the answers are doing; each answer's latency is measured
// from the *scheduled* send time of the frame it answers, so a slow server or a late sender shows
// up as latency instead of silently sending less (no coordinated omission). At most one write is
// in flight (gRPC's rule); a frame due while one is in flight waits in a short queue, and its
// waiting counts in its latency.
//
// Threads: Send and Close are called from one scheduler thread; the reactions run on gRPC's
// threads; Take* and the counters may be read from any thread.
#pragma once

#include <grpcpp/grpcpp.h>

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

#include "footfall/v1/placement.grpc.pb.h"

namespace footfall::load {

namespace pb = ::footfall::v1;
using Clock = std::chrono::steady_clock;

struct StreamTotals {
  uint64_t sent = 0;
  uint64_t answered = 0;
  uint64_t skipped = 0;           // the server's skipped_frames (latest wins), summed
  uint64_t frame_errors = 0;      // answers with CorrectionFrame.error set
  uint64_t character_errors = 0;  // characters answered with an error
  uint64_t wrong_feet = 0;        // answers whose foot count differs from the request's
  uint64_t queue_overflow = 0;    // frames not sent: the send queue was full
  uint64_t write_failures = 0;
  uint64_t max_level_version = 0;
  uint64_t min_level_version = 0;  // 0 = none seen yet
};

class LoadStream final : public grpc::ClientBidiReactor<pb::PoseFrame, pb::CorrectionFrame> {
 public:
  // `frame` is sent on every Send with the next frame id (its settings only on the first).
  LoadStream(pb::FootPlacementService::Stub* stub, pb::PoseFrame frame, size_t feet_per_frame,
             double rate_hz);

  void Start();
  void Send(uint64_t frame_id, Clock::time_point scheduled);
  // No more Send: half-closes once the queue is written; the server then answers what it holds
  // and ends the stream.
  void Close();
  // Waits for the end of the stream until `deadline`, then cancels it and waits 2 s more. Returns
  // the final status (DEADLINE_EXCEEDED when it never ended).
  grpc::Status Wait(Clock::time_point deadline);

  // Latency (us, from the scheduled send), server time (us) and send lag (us: actual write start
  // minus schedule) samples recorded since the previous call, appended to the vectors.
  void TakeSamples(std::vector<float>* latency_us, std::vector<float>* server_us,
                   std::vector<float>* send_lag_us);
  StreamTotals totals() const;
  bool finished() const;  // OnDone has run

  void OnWriteDone(bool ok) override;
  void OnReadDone(bool ok) override;
  void OnWritesDoneDone(bool) override {}
  void OnDone(const grpc::Status& status) override;

 private:
  struct Pending {
    uint64_t frame_id = 0;
    Clock::time_point scheduled;
  };
  // Fills write_ for `next` (mutex_ held, no write in flight).
  void PrepareWrite(const Pending& next);

  static constexpr size_t kRing = 4096;    // frames remembered for their answer
  static constexpr size_t kMaxQueue = 64;  // frames waiting for the write in flight

  pb::FootPlacementService::Stub* stub_;
  grpc::ClientContext context_;
  pb::PoseFrame write_;
  pb::CorrectionFrame answer_;
  size_t feet_per_frame_;
  double period_s_;

  mutable std::mutex mutex_;
  std::condition_variable done_cv_;
  std::array<Pending, kRing> ring_{};
  std::deque<Pending> queue_;
  bool writing_ = false;
  bool closing_ = false;
  bool writes_done_ = false;
  bool done_ = false;
  grpc::Status status_;
  StreamTotals totals_;
  std::vector<float> latency_us_, server_us_, send_lag_us_;
};

}  // namespace footfall::load
