// The machinery behind footfall::Session (see session.h for the contract): the latest-wins slot,
// the stream reactor on gRPC's callback API, reconnects, the published answer and the counters.
// Internal to the client library.
//
// Locking: one mutex (mutex_) guards everything shared between the engine's threads, gRPC's
// reaction threads and the supervisor thread; it is held for O(1) work only and never across a
// gRPC call (a gRPC call may run reactions inline, which take the mutex). submit_mutex_
// serializes Submit calls so that the conversion into staging_ happens outside mutex_.
#pragma once

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "client/src/client_core.h"
#include "client/src/session_internals.h"
#include "footfall/session.h"
#include "footfall/v1/placement.grpc.pb.h"

namespace footfall::client {

namespace pb = ::footfall::v1;

class SessionCore;

// One StreamCorrections call. Owned by shared_ptr: by the SessionCore while it is the current
// stream, by whoever is about to call into it outside the mutex, and by itself from Begin()
// until OnDone (gRPC's last reaction). A hold (AddHold) keeps gRPC from finishing the call while
// writes may still be started from outside reactions (by Submit on an engine thread); it is
// released once the read side has ended and no write is in flight.
//
// It points to its SessionCore without owning it: the SessionCore outlives every reactor
// (Shutdown waits until the last one is destroyed, its call released). Owning it would let the
// last reference to the Session, and so to the grpc::Channel, be dropped on a gRPC thread; and
// a channel destroyed while a call on its callback completion queue is still being released
// makes gRPC 1.51 free that queue twice (seen under AddressSanitizer).
class StreamReactor final : public grpc::ClientBidiReactor<pb::PoseFrame, pb::CorrectionFrame> {
 public:
  // Starts the call on `client`'s stub, with its authorization.
  StreamReactor(SessionCore* core, const ClientCore& client);
  // Releases the call, then tells the core (its last use of it).
  ~StreamReactor() override;
  // Starts the call; `self` keeps this object alive until OnDone.
  void Begin(std::shared_ptr<StreamReactor> self);
  void Cancel() { context_->TryCancel(); }

  void OnWriteDone(bool ok) override;
  void OnReadDone(bool ok) override;
  void OnDone(const grpc::Status& status) override;

  // Guarded by SessionCore::mutex_.
  uint64_t generation = 0;
  // Begin (StartRead + StartCall) has returned. gRPC's StartCall reads the call's write state
  // unlocked, so no write may start before it (TSan: StartWrite on an engine thread raced with
  // StartCall on the supervisor's); a frame submitted meanwhile is written right after Begin.
  bool begun = false;
  bool write_in_flight = false;
  bool write_broken = false;
  uint64_t settings_acked = 0;  // newest settings version the server applied on this stream
  bool read_done = false;
  bool hold_released = false;
  bool answered = false;
  bool cancel_requested = false;
  // Owned by gRPC while a write (read) is in flight; else by whoever holds mutex_.
  pb::PoseFrame write;
  pb::CorrectionFrame read;

 private:
  SessionCore* core_;
  std::shared_ptr<StreamReactor> self_;
  std::unique_ptr<grpc::ClientContext> context_ = std::make_unique<grpc::ClientContext>();
};

class SessionCore {
 public:
  SessionCore(std::shared_ptr<ClientCore> client, const SessionOptions& options);
  ~SessionCore();

  // Opens the first stream and starts the supervisor thread. Once, after construction.
  void Start();
  // Stops reconnecting, joins the supervisor, cancels the stream and waits until gRPC has
  // finished it (OnDone: normally well under a millisecond after the cancel). Once, from
  // ~Session; nothing of this object is used by gRPC afterwards.
  void Shutdown();

  uint64_t Submit(const PoseFrame& frame) { return SubmitImpl(frame, false); }
  LatestStatus Latest(CorrectionFrame* out) const;
  Status Correct(const PoseFrame& frame, std::chrono::milliseconds timeout, CorrectionFrame* out);
  SessionStats Stats() const;
  const SessionOptions& options() const { return options_; }

  // Reactions of `stream` (gRPC threads).
  void OnWriteDone(StreamReactor* stream, bool ok);
  void OnReadDone(StreamReactor* stream, bool ok);
  void OnDone(StreamReactor* stream, const grpc::Status& status);
  // From ~StreamReactor, once its call is released: Shutdown may return after this.
  void OnStreamDestroyed();

 private:
  // A frame written to a stream and not yet answered.
  struct InFlight {
    uint64_t frame_id = 0;
    Clock::time_point submitted;
    std::vector<uint32_t> feet_counts;  // packed frames only: to unpack the answer
    // The sticky settings it carried (version 0: none).
    uint64_t settings_version = 0;
    std::shared_ptr<const pb::SolverSettings> settings;
  };

  uint64_t SubmitImpl(const PoseFrame& frame, bool awaited);
  // With mutex_ held: moves the pending frame into `stream`'s write buffer when the stream can
  // take it now; true when the caller must StartWrite (after unlocking).
  bool TakeWriteLocked(StreamReactor* stream);
  // With mutex_ held: the answer to a frame that carried settings version sent.settings_version.
  void AcknowledgeSettingsLocked(StreamReactor* stream, const InFlight& sent,
                                 const CorrectionFrame& answer);
  void StartStream();
  void SupervisorLoop();

  const std::shared_ptr<ClientCore> client_;
  const SessionOptions options_;

  std::mutex submit_mutex_;
  pb::PoseFrame staging_;       // guarded by submit_mutex_
  uint64_t last_frame_id_ = 0;  // guarded by submit_mutex_
  // Moving ground: the last transform the engine gave of every part (guarded by submit_mutex_).
  // Every frame carries all of them, so that a frame dropped here or on the server (latest wins)
  // or a reconnect (a new stream knows no transforms) never loses a part's position.
  std::map<uint32_t, PartTransform> known_parts_;
  std::vector<PartTransform> frame_parts_;  // reused
  std::atomic<bool> forget_parts_{false};   // set by an answer refusing a part id
  std::mutex correct_mutex_;                // one Correct at a time

  mutable std::mutex mutex_;
  std::condition_variable answer_cv_;      // an answer arrived, a stream ended, shutdown
  std::condition_variable supervisor_cv_;  // a stream ended, shutdown
  bool shutdown_ = false;
  // The latest-wins slot.
  pb::PoseFrame pending_;
  bool has_pending_ = false;
  Clock::time_point pending_submitted_;
  // Sticky settings. The server applies a frame's settings only when it solves that frame (not
  // when it skips it, nor when it refuses them), so the session sends the whole merged set with
  // every frame until the server has answered one that carried it (per stream: a new stream
  // knows nothing). Settings the server refuses (a whole-frame INVALID_ARGUMENT) are dropped:
  // the desired set goes back to the last one the server accepted.
  std::shared_ptr<const pb::SolverSettings> desired_settings_;  // null: none ever set
  uint64_t desired_version_ = 0;
  std::shared_ptr<const pb::SolverSettings> accepted_settings_;  // null: none accepted yet
  uint64_t accepted_version_ = 0;
  // The stream.
  std::shared_ptr<StreamReactor> stream_;  // null while waiting to reconnect
  int live_streams_ = 0;  // reactors not yet destroyed (1, briefly 2 around a reconnect)
  uint64_t generation_ = 0;
  std::deque<InFlight> in_flight_;
  Clock::time_point last_progress_;  // last answer, or the write that started an idle stream
  Clock::time_point next_attempt_;
  Clock::time_point disconnected_at_;
  bool had_failure_ = false;
  Status last_stream_status_;
  Backoff backoff_;
  // Answers (already in the engine frame, unfaded) live in a small pool of buffers that are
  // reused, so that a steady stream allocates nothing. Who may touch a buffer is decided under
  // mutex_ only: the reactor decodes into one that is neither published nor read; a reader
  // (Latest, Correct) pins the one it copies from (readers > 0) and unpins it afterwards.
  struct AnswerBuffer {
    CorrectionFrame frame;
    int readers = 0;
  };
  // With mutex_ held: a buffer the reactor may overwrite (allocated when all are in use: at most
  // the published one, one per concurrent reader, and the one being written).
  AnswerBuffer* FreeBufferLocked();
  void UnpinLocked(AnswerBuffer* buffer) { --buffer->readers; }
  std::vector<std::unique_ptr<AnswerBuffer>> buffers_;
  AnswerBuffer* latest_ = nullptr;   // the newest answer, or null before the first
  AnswerBuffer* writing_ = nullptr;  // the buffer the reactor is decoding into
  Clock::time_point latest_arrival_;
  // Correct.
  std::optional<uint64_t> awaited_id_;
  AnswerBuffer* awaited_result_ = nullptr;  // pinned for Correct while set
  bool awaited_superseded_ = false;
  // Counters.
  SessionStats counters_;
  RttWindow rtt_;

  std::thread supervisor_;
};

}  // namespace footfall::client
