// LoadStream: one stream of the open-loop load generator: StreamCorrections (PlacementProtocol),
// or the raw gRPC echo it is compared with (EchoProtocol, tests/bench/echo_server.h). Frames are
// sent when the scheduler says (Send), whatever the answers are doing; each answer's latency is
// measured from the *scheduled* send time of the frame it answers, so a slow server or a late
// sender shows up as latency instead of silently sending less (no coordinated omission). At most
// one write is in flight (gRPC's rule); a frame due while one is in flight waits in a short queue,
// and its waiting counts in its latency.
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

#include "footfall/bench/echo.grpc.pb.h"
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
  uint64_t unmatched = 0;         // answers whose frame id matches no frame sent (recently)
  uint64_t queue_overflow = 0;    // frames not sent: the send queue was full
  uint64_t write_failures = 0;
  uint64_t max_level_version = 0;
  uint64_t min_level_version = 0;  // 0 = none seen yet
};

// What the scheduler and the report see of a stream, whatever it drives.
class Driver {
 public:
  virtual ~Driver() = default;
  virtual void Start() = 0;
  virtual void Send(uint64_t frame_id, Clock::time_point scheduled) = 0;
  virtual void Close() = 0;
  virtual grpc::Status Wait(Clock::time_point deadline) = 0;
  virtual void set_measure_from(Clock::time_point t) = 0;
  virtual void TakeSamples(std::vector<float>* latency_us, std::vector<float>* server_us,
                           std::vector<float>* send_lag_us,
                           std::vector<float>* warmup_latency_us) = 0;
  virtual StreamTotals totals() const = 0;
  virtual bool finished() const = 0;
};

// footfall's StreamCorrections: frame ids, errors, feet, skipped frames and server time counted.
struct PlacementProtocol {
  using Request = pb::PoseFrame;
  using Response = pb::CorrectionFrame;
  using Stub = pb::FootPlacementService::Stub;
  static void Call(Stub* stub, grpc::ClientContext* context,
                   grpc::ClientBidiReactor<Request, Response>* reactor) {
    stub->async()->StreamCorrections(context, reactor);
  }
  // The settings go with the first frame only; the frame clock advances one period per frame.
  static void Prepare(uint64_t frame_id, double period_s, Request* frame);
  static uint64_t FrameId(const Response& answer) { return answer.frame_id(); }
  // Counts the answer into `totals`; returns its server_time_us.
  static float Count(const Response& answer, size_t feet_per_frame, StreamTotals* totals);
};

// The raw echo: the frame id rides in the payload's first 8 bytes (the payload is at least 8).
struct EchoProtocol {
  using Request = ::footfall::bench::EchoMessage;
  using Response = ::footfall::bench::EchoMessage;
  using Stub = ::footfall::bench::Echo::Stub;
  static void Call(Stub* stub, grpc::ClientContext* context,
                   grpc::ClientBidiReactor<Request, Response>* reactor) {
    stub->async()->Stream(context, reactor);
  }
  static void Prepare(uint64_t frame_id, double period_s, Request* message);
  static uint64_t FrameId(const Response& answer);
  static float Count(const Response&, size_t, StreamTotals*) { return 0.0f; }
};

template <typename Protocol>
class LoadStream final
    : public Driver,
      public grpc::ClientBidiReactor<typename Protocol::Request, typename Protocol::Response> {
 public:
  using Request = typename Protocol::Request;
  using Response = typename Protocol::Response;

  // `frame` is sent on every Send with the next frame id (Protocol::Prepare).
  LoadStream(typename Protocol::Stub* stub, Request frame, size_t feet_per_frame, double rate_hz);

  void Start() override;
  void Send(uint64_t frame_id, Clock::time_point scheduled) override;
  // No more Send: half-closes once the queue is written; the server then answers what it holds
  // and ends the stream.
  void Close() override;
  // Waits for the end of the stream until `deadline`, then cancels it and waits 2 s more. Returns
  // the final status (DEADLINE_EXCEEDED when it never ended).
  grpc::Status Wait(Clock::time_point deadline) override;

  // Frames scheduled before `t` are the warm-up (connections opening, windows and caches
  // growing): they are sent, answered and counted as all frames are, but their latency goes to
  // the warm-up samples, and their server time and send lag are not kept.
  void set_measure_from(Clock::time_point t) override {
    std::lock_guard lock(mutex_);
    measure_from_ = t;
  }

  // Latency (us, from the scheduled send), server time (us) and send lag (us: actual write start
  // minus schedule) samples recorded since the previous call, appended to the vectors; the
  // warm-up frames' latencies to `warmup_latency_us`.
  void TakeSamples(std::vector<float>* latency_us, std::vector<float>* server_us,
                   std::vector<float>* send_lag_us, std::vector<float>* warmup_latency_us) override;
  StreamTotals totals() const override;
  bool finished() const override;  // OnDone has run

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

  typename Protocol::Stub* stub_;
  grpc::ClientContext context_;
  Request write_;
  Response answer_;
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
  Clock::time_point measure_from_{};
  std::vector<float> latency_us_, server_us_, send_lag_us_, warmup_latency_us_;
};

// A StreamCorrections stream whose client never reads an answer (a hung or hostile engine
// instance; issue 11): it writes a frame when the scheduler says, at most one write in flight,
// and never calls StartRead. Once the answers it does not read fill the stream's HTTP/2 receive
// window, the server can write it nothing more; what that costs the server is what
// footfall-load --silent-streams measures on the other streams. A frame due while the previous
// write is still held (the server stopped reading it, so our send window is full too) is not
// sent and is counted as held.
class SilentStream final : public grpc::ClientBidiReactor<pb::PoseFrame, pb::CorrectionFrame> {
 public:
  struct Totals {
    uint64_t sent = 0;    // writes started
    uint64_t held = 0;    // frames not sent: the previous write was still in flight
    uint64_t failed = 0;  // writes that failed (the stream ended)
  };

  SilentStream(pb::FootPlacementService::Stub* stub, pb::PoseFrame frame, double rate_hz);
  void Start();
  void Send(uint64_t frame_id);
  // Cancels the stream and waits for its end until `deadline`; false when it did not end.
  bool Stop(Clock::time_point deadline);
  Totals totals() const;

  void OnWriteDone(bool ok) override;
  void OnDone(const grpc::Status& status) override;

 private:
  pb::FootPlacementService::Stub* stub_;
  grpc::ClientContext context_;
  pb::PoseFrame write_;
  double period_s_;
  mutable std::mutex mutex_;
  std::condition_variable done_cv_;
  bool writing_ = false;
  bool done_ = false;
  Totals totals_;
};

extern template class LoadStream<PlacementProtocol>;
extern template class LoadStream<EchoProtocol>;

}  // namespace footfall::load
