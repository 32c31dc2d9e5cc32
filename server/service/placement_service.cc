#include "server/service/placement_service.h"

#include <fmt/format.h>
#include <google/protobuf/arena.h>
#include <spdlog/spdlog.h>

#include <array>
#include <chrono>

#include "server/level/quote_input.h"
#include "server/service/proto_convert.h"
#include "server/service/session.h"
#include "server/service/status_map.h"

namespace footfall::service {
namespace {

using Clock = std::chrono::steady_clock;

uint64_t MicrosecondsSince(Clock::time_point start) {
  return static_cast<uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - start).count());
}

grpc::Status UnknownLevel(const std::string& id) {
  return ToGrpcStatus(
      core::NotFound(fmt::format("level '{}' is not loaded", level::QuoteInput(id))));
}

grpc::Status ShuttingDown() { return {grpc::StatusCode::UNAVAILABLE, "server is shutting down"}; }

// One Correct call: the decoded frame and the level snapshot it is solved against.
struct CorrectCall {
  DecodedFrame frame;
  std::shared_ptr<const level::Level> level;
  std::unique_ptr<level::PosedLevel> posed;  // this call's parts (levels with parts only)
  Clock::time_point start;
  CountingGround counting;  // used when metrics are on
};

// One received PoseFrame and the arena it is parsed into. Protobuf's Clear (which every parse
// starts with) deletes each singular submessage of a heap message, so parsing nested frames into
// a reused heap message freed and allocated every Vec3 and Quat again (~9% of the server's CPU
// at 100 streams x 10 characters, perf). Parsed into an arena that is reset before each read,
// the frame costs pointer bumps in a block kept from frame to frame, and memory stays bounded
// (one frame per slot).
class FrameSlot {
 public:
  FrameSlot() : arena_(Options(initial_block_.data(), initial_block_.size())) {
    frame_ = google::protobuf::Arena::CreateMessage<pb::PoseFrame>(&arena_);
  }
  // An empty frame to read into; the previous one is gone.
  pb::PoseFrame* Fresh() {
    arena_.Reset();
    frame_ = google::protobuf::Arena::CreateMessage<pb::PoseFrame>(&arena_);
    return frame_;
  }
  const pb::PoseFrame& frame() const { return *frame_; }

 private:
  static google::protobuf::ArenaOptions Options(char* block, size_t size) {
    google::protobuf::ArenaOptions options;
    options.initial_block = block;  // kept by Reset: frames up to ~16 KB never allocate
    options.initial_block_size = size;
    options.max_block_size = size_t{1} << 20;
    return options;
  }
  std::array<char, 16 << 10> initial_block_;
  google::protobuf::Arena arena_;
  pb::PoseFrame* frame_ = nullptr;
};

}  // namespace

// One StreamCorrections stream. Keeps exactly one read in flight, so a client that sends faster
// than it reads never blocks: while a frame is being solved or written, newer frames replace the
// pending one (latest wins) and the dropped ones are counted. Buffers: read_, pending_, work_
// (FrameSlots: arena-parsed frames) and write_, reused for the stream's life (memory stays
// bounded).
class PlacementService::StreamReactor final
    : public grpc::ServerBidiReactor<pb::PoseFrame, pb::CorrectionFrame> {
 public:
  // `peer` was admitted (PlacementService::Admit); released in OnDone.
  StreamReactor(PlacementService* service, std::string peer)
      : service_(service), peer_(std::move(peer)), session_(service->defaults_, service->limits_) {
    call_.Start(service_->stream_method_);
    if (service_->feed_ != nullptr) feed_entry_ = service_->feed_->Open(peer_);
    service_->Register(this);
    StartRead(read_->Fresh());
  }

  void OnReadDone(bool ok) override {
    enum class Next { kNothing, kRead, kProcessAndRead, kFinish } next = Next::kNothing;
    {
      std::lock_guard lock(mutex_);
      if (!ok) {
        reads_done_ = true;
        if (!busy_ && !has_pending_) next = Next::kFinish;
      } else if (busy_) {
        if (has_pending_) ++skipped_;
        std::swap(pending_, read_);
        has_pending_ = true;
        next = Next::kRead;
      } else {
        busy_ = true;
        std::swap(work_, read_);
        next = Next::kProcessAndRead;
      }
    }
    switch (next) {
      case Next::kNothing:
        break;
      case Next::kRead:
        StartRead(read_->Fresh());  // read_ now holds a dropped frame (or none)
        break;
      case Next::kProcessAndRead:
        StartRead(read_->Fresh());  // read_ now holds the finished previous frame
        Process();
        break;
      case Next::kFinish:
        FinishOnce(grpc::Status::OK);
        break;
    }
  }

  void OnWriteDone(bool ok) override {
    if (ok) service_->stats_.frames_answered.fetch_add(1, std::memory_order_relaxed);
    if (ok && feed_entry_) feed_entry_->Answered(Clock::now() - start_);
    bool process = false;
    bool finish = false;
    grpc::Status status = grpc::Status::OK;
    {
      std::lock_guard lock(mutex_);
      if (!ok) {
        finish = true;
        status = {grpc::StatusCode::CANCELLED, "write failed: the client went away"};
      } else if (shutdown_requested_) {
        finish = true;
        status = ShuttingDown();
      } else if (has_pending_) {
        std::swap(work_, pending_);
        has_pending_ = false;
        process = true;
      } else if (reads_done_) {
        finish = true;
      }
      if (!process) busy_ = false;
    }
    if (finish) {
      FinishOnce(status);
    } else if (process) {
      Process();
    }
  }

  void OnDone() override {
    call_.Handled(grpc::StatusCode::CANCELLED);  // only if it never finished (already counted)
    if (feed_entry_) service_->feed_->Close(feed_entry_);
    if (ServiceMetrics* metrics = service_->metrics_) {
      metrics->tracked_characters.fetch_sub(tracked_, std::memory_order_relaxed);
    }
    service_->Unregister(this);
    service_->Release(peer_);
    delete this;
  }

  // Called by BeginShutdown with the registry locked (the reactor cannot be deleted meanwhile).
  void RequestShutdown() {
    bool finish_now = false;
    {
      std::lock_guard lock(mutex_);
      shutdown_requested_ = true;
      finish_now = !busy_;
    }
    if (finish_now) FinishOnce(ShuttingDown());
  }

 private:
  // Solves work_ (busy_ is set; only one Process runs at a time).
  void Process() {
    start_ = Clock::now();
    // Not write_.Clear(): protobuf deletes every singular submessage on Clear (each Vec3 and Quat
    // of every character and foot), and EncodeCorrections would allocate them all again; it
    // overwrites them in place instead. Only the frame-level fields are reset here.
    write_.clear_error();
    write_.clear_error_code();
    write_.set_level_version(0);
    const pb::PoseFrame& work = work_->frame();
    write_.set_frame_id(work.frame_id());
    level_ = service_->store_->Get(work.level_id());
    core::Status status = level_ ? session_.Prepare(work, level_)
                                 : core::NotFound(fmt::format("level '{}' is not loaded",
                                                              level::QuoteInput(work.level_id())));
    if (!status.ok()) {
      const grpc::Status grpc_status = ToGrpcStatus(status);
      write_.clear_characters();
      write_.clear_packed();
      write_.set_error(grpc_status.error_message());
      write_.set_error_code(static_cast<int32_t>(grpc_status.error_code()));
      if (ServiceMetrics* metrics = service_->metrics_) {
        metrics->CountError(metrics->frame_errors, static_cast<int>(grpc_status.error_code()));
      }
      level_.reset();
      Write();
      return;
    }
    const core::GroundQuery* ground = &session_.ground();
    if (ServiceMetrics* metrics = service_->metrics_) {
      const auto tracked = static_cast<int64_t>(session_.character_count());
      if (tracked != tracked_) {
        metrics->tracked_characters.fetch_add(tracked - tracked_, std::memory_order_relaxed);
        tracked_ = tracked;
      }
      counting_.Reset(ground);
      ground = &counting_;
    }
    service_->solver_.Solve(*ground, session_.states(), &session_.frame(), [this] {
      EncodeCorrections(session_.frame(), &write_);
      write_.set_level_version(level_->info().version);
      if (ServiceMetrics* metrics = service_->metrics_) {
        RecordSolvedFrame(metrics, ServiceMetrics::kStream, session_.frame(), counting_.rays());
      }
      if (feed_entry_) {
        const Clock::time_point now = Clock::now();
        feed_entry_->Publish(session_.frame(), write_.frame_id(), work_->frame().time_s(),
                             level_->info().level_id, level_->info().version,
                             static_cast<uint32_t>(MicrosecondsSince(start_)), now);
      }
      level_.reset();
      Write();
    });
  }

  void Write() {
    {
      std::lock_guard lock(mutex_);
      write_.set_skipped_frames(skipped_);
      service_->stats_.frames_skipped.fetch_add(skipped_, std::memory_order_relaxed);
      if (ServiceMetrics* metrics = service_->metrics_) {
        metrics->frames_skipped.fetch_add(skipped_, std::memory_order_relaxed);
      }
      skipped_ = 0;
    }
    const Clock::duration server_time = Clock::now() - start_;
    write_.set_server_time_us(static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(server_time).count()));
    if (ServiceMetrics* metrics = service_->metrics_) {
      metrics->frame_server_seconds.Observe(server_time);
    }
    StartWrite(&write_);
  }

  void FinishOnce(const grpc::Status& status) {
    if (finished_.exchange(true)) return;
    call_.Handled(status.error_code());
    Finish(status);
  }

  PlacementService* service_;
  const std::string peer_;
  Session session_;
  // Swapped, never copied. read_ is reset just before each read into it.
  std::unique_ptr<FrameSlot> read_ = std::make_unique<FrameSlot>();     // the read in flight
  std::unique_ptr<FrameSlot> pending_ = std::make_unique<FrameSlot>();  // newest while busy
  std::unique_ptr<FrameSlot> work_ = std::make_unique<FrameSlot>();     // the frame being solved
  pb::CorrectionFrame write_;
  std::shared_ptr<const level::Level> level_;  // snapshot for work_, held while solving
  Clock::time_point start_;
  CountingGround counting_;                       // over level_ while solving, metrics on
  std::shared_ptr<FrameFeed::Entry> feed_entry_;  // null when the viewer is off
  int64_t tracked_ = 0;  // session_'s characters as counted in tracked_characters (metrics on)

  std::mutex mutex_;   // guards the flags and counters below
  bool busy_ = false;  // a frame is being solved or written
  bool has_pending_ = false;
  bool reads_done_ = false;
  bool shutdown_requested_ = false;
  uint64_t skipped_ = 0;
  std::atomic<bool> finished_{false};
  CallRecord call_;  // grpc_server_* of this call (metrics on)
};

PlacementService::PlacementService(level::LevelStore* store, WorkerPool* pool,
                                   const core::SolverSettings& defaults, const Limits& limits)
    : store_(store), defaults_(defaults), limits_(limits) {
  solver_.pool = pool;
}

PlacementService::~PlacementService() = default;

grpc::ServerUnaryReactor* PlacementService::Correct(grpc::CallbackServerContext* context,
                                                    const pb::PoseFrame* request,
                                                    pb::CorrectionFrame* response) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (shutting_down_.load()) {
    reactor->Finish(ShuttingDown());
    return reactor;
  }
  auto call = std::make_unique<CorrectCall>();
  call->start = Clock::now();
  call->level = store_->Get(request->level_id());
  if (!call->level) {
    reactor->Finish(UnknownLevel(request->level_id()));
    return reactor;
  }
  if (core::Status s = DecodeFrame(*request, defaults_, limits_, &call->frame); !s.ok()) {
    reactor->Finish(ToGrpcStatus(s));
    return reactor;
  }
  if (call->level->has_parts() || !call->frame.parts.empty()) {
    // Moving ground: this call's parts on a top level of its own; velocities as given.
    call->posed = std::make_unique<level::PosedLevel>(call->level);
    if (core::Status s = call->posed->SetParts(call->frame.parts, "parts"); !s.ok()) {
      reactor->Finish(ToGrpcStatus(s));
      return reactor;
    }
  }
  CorrectCall* raw = call.release();
  const core::GroundQuery* ground =
      raw->posed ? static_cast<const core::GroundQuery*>(raw->posed.get()) : raw->level.get();
  if (metrics_ != nullptr) {
    raw->counting.Reset(ground);
    ground = &raw->counting;
  }
  solver_.Solve(*ground, {}, &raw->frame, [this, raw, reactor, request, response] {
    std::unique_ptr<CorrectCall> owned(raw);
    EncodeCorrections(owned->frame, response);
    response->set_frame_id(request->frame_id());
    response->set_level_version(owned->level->info().version);
    const Clock::duration server_time = Clock::now() - owned->start;
    response->set_server_time_us(static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(server_time).count()));
    if (metrics_ != nullptr) {
      RecordSolvedFrame(metrics_, ServiceMetrics::kCorrect, owned->frame, owned->counting.rays());
      metrics_->frame_server_seconds.Observe(server_time);
    }
    stats_.frames_answered.fetch_add(1, std::memory_order_relaxed);
    reactor->Finish(grpc::Status::OK);
  });
  return reactor;
}

grpc::ServerBidiReactor<pb::PoseFrame, pb::CorrectionFrame>* PlacementService::StreamCorrections(
    grpc::CallbackServerContext* context) {
  // A reactor that finishes at once: the stream is refused with `status`.
  class Refused final : public grpc::ServerBidiReactor<pb::PoseFrame, pb::CorrectionFrame> {
   public:
    Refused(const grpc::Status& status, MethodMetrics* method) {
      CallRecord call;
      call.Start(method);
      call.Handled(status.error_code());
      Finish(status);
    }
    void OnDone() override { delete this; }
  };
  if (shutting_down_.load()) return new Refused(ShuttingDown(), stream_method_);
  std::string peer = context->peer();
  if (grpc::Status admitted = Admit(peer); !admitted.ok())
    return new Refused(admitted, stream_method_);
  stats_.streams_opened.fetch_add(1, std::memory_order_relaxed);
  return new StreamReactor(this, std::move(peer));
}

grpc::Status PlacementService::Admit(const std::string& peer) {
  std::lock_guard lock(streams_mutex_);
  if (admitted_streams_ >= limits_.max_streams) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED,
            fmt::format("max_streams {} reached: that many streams are open on this server "
                        "(--max-streams)",
                        limits_.max_streams)};
  }
  uint32_t& from_peer = peer_streams_[peer];
  if (from_peer >= limits_.max_streams_per_connection) {
    if (from_peer == 0) peer_streams_.erase(peer);
    return {grpc::StatusCode::RESOURCE_EXHAUSTED,
            fmt::format("max_streams_per_connection {} reached: that many streams are open on "
                        "this connection (--max-streams-per-connection)",
                        limits_.max_streams_per_connection)};
  }
  ++from_peer;
  ++admitted_streams_;
  return grpc::Status::OK;
}

void PlacementService::Release(const std::string& peer) {
  std::lock_guard lock(streams_mutex_);
  --admitted_streams_;
  if (auto found = peer_streams_.find(peer); found != peer_streams_.end() && --found->second == 0) {
    peer_streams_.erase(found);
  }
}

void PlacementService::Register(StreamReactor* reactor) {
  std::lock_guard lock(streams_mutex_);
  streams_.insert(reactor);
  stats_.active_streams.fetch_add(1, std::memory_order_relaxed);
}

void PlacementService::Unregister(StreamReactor* reactor) {
  std::lock_guard lock(streams_mutex_);
  streams_.erase(reactor);
  stats_.active_streams.fetch_sub(1, std::memory_order_relaxed);
}

void PlacementService::BeginShutdown() {
  shutting_down_.store(true);
  std::lock_guard lock(streams_mutex_);
  for (StreamReactor* reactor : streams_) reactor->RequestShutdown();
}

}  // namespace footfall::service
