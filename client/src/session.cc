#include "footfall/session.h"

#include <fmt/format.h>

#include <algorithm>
#include <random>

#include "client/src/proto_convert.h"
#include "client/src/session_core.h"

namespace footfall {
namespace client {
namespace {

// Written frames remembered for round trips and unpacking: far more than a live stream holds
// (the server reads continuously); past it the oldest entries are dropped (their round trip is
// not measured).
constexpr size_t kMaxInFlight = 65536;

double Milliseconds(Clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

uint64_t SeedFor(const void* self) {
  std::random_device random;
  return (static_cast<uint64_t>(random()) << 32) ^ reinterpret_cast<uintptr_t>(self);
}

}  // namespace

// ---- StreamReactor ------------------------------------------------------------------------------

StreamReactor::StreamReactor(SessionCore* core, const ClientCore& client) : core_(core) {
  client.Authorize(context_.get());
  client.placement->async()->StreamCorrections(context_.get(), this);
  AddHold();  // writes are started from engine threads: see the class comment
}

StreamReactor::~StreamReactor() {
  context_.reset();  // the call's last reference, and its completion-queue reference
  core_->OnStreamDestroyed();
}

void StreamReactor::Begin(std::shared_ptr<StreamReactor> self) {
  self_ = std::move(self);
  StartRead(&read);
  StartCall();
}

void StreamReactor::OnWriteDone(bool ok) { core_->OnWriteDone(this, ok); }
void StreamReactor::OnReadDone(bool ok) { core_->OnReadDone(this, ok); }
void StreamReactor::OnDone(const grpc::Status& status) {
  core_->OnDone(this, status);
  self_.reset();  // may delete this: nothing after it
}

// ---- SessionCore --------------------------------------------------------------------------------

SessionCore::SessionCore(std::shared_ptr<ClientCore> client, const SessionOptions& options)
    : client_(std::move(client)),
      options_(options),
      backoff_(options.reconnect_min, options.reconnect_max, SeedFor(this)),
      rtt_(options.rtt_window) {
  if (options_.settings) {
    auto settings = std::make_shared<pb::SolverSettings>();
    ToProto(*options_.settings, settings.get());
    desired_settings_ = std::move(settings);
    desired_version_ = 1;
  }
}

SessionCore::~SessionCore() = default;

void SessionCore::Start() {
  StartStream();
  supervisor_ = std::thread([this] { SupervisorLoop(); });
}

void SessionCore::Shutdown() {
  {
    std::lock_guard lock(mutex_);
    shutdown_ = true;
  }
  supervisor_cv_.notify_all();
  answer_cv_.notify_all();
  if (supervisor_.joinable()) supervisor_.join();
  std::shared_ptr<StreamReactor> stream;
  {
    std::lock_guard lock(mutex_);
    stream = stream_;
  }
  if (stream) stream->Cancel();
  stream.reset();
  // Unbounded on purpose: gRPC runs OnDone for every started call once it is cancelled, and the
  // reactor, destroyed right after, calls into this object until then.
  std::unique_lock lock(mutex_);
  answer_cv_.wait(lock, [this] { return live_streams_ == 0; });
}

void SessionCore::StartStream() {
  {
    std::lock_guard lock(mutex_);
    if (shutdown_) return;
  }
  // Once bound to a call, a reactor must be started: it is published and begun even if a
  // Shutdown comes in between (Shutdown joins this thread first, then cancels stream_).
  auto stream = std::make_shared<StreamReactor>(this, *client_);
  {
    std::lock_guard lock(mutex_);
    ++live_streams_;
    stream->generation = ++generation_;
    stream_ = stream;
    ++counters_.streams_started;
  }
  stream->Begin(stream);
  bool write = false;
  {
    std::lock_guard lock(mutex_);
    stream->begun = true;
    write = TakeWriteLocked(stream.get());
  }
  if (write) stream->StartWrite(&stream->write);
}

void SessionCore::SupervisorLoop() {
  std::unique_lock lock(mutex_);
  while (!shutdown_) {
    const Clock::time_point now = Clock::now();
    if (!stream_) {
      if (now >= next_attempt_) {
        lock.unlock();
        StartStream();
        lock.lock();
        continue;
      }
      supervisor_cv_.wait_until(lock, next_attempt_);
      continue;
    }
    const auto stall = options_.stall_timeout;
    if (stall.count() > 0 && !in_flight_.empty() && !stream_->cancel_requested &&
        now - last_progress_ > stall) {
      // Frames written, nothing answered for stall_timeout: a hung server or a half-open
      // connection. Cancel; OnDone schedules the reconnect.
      stream_->cancel_requested = true;
      std::shared_ptr<StreamReactor> stream = stream_;
      lock.unlock();
      stream->Cancel();
      stream.reset();
      lock.lock();
      continue;
    }
    // Poll for stalls a few times per stall_timeout; a stream's end wakes us at once.
    const auto poll = stall.count() > 0 ? std::max(stall / 4, std::chrono::milliseconds(10))
                                        : std::chrono::milliseconds(1000);
    supervisor_cv_.wait_for(lock, poll);
  }
}

bool SessionCore::TakeWriteLocked(StreamReactor* stream) {
  if (!has_pending_ || shutdown_ || stream != stream_.get() || !stream->begun ||
      stream->write_in_flight || stream->write_broken || stream->read_done) {
    return false;
  }
  stream->write.Swap(&pending_);
  has_pending_ = false;
  InFlight entry;
  if (desired_version_ > stream->settings_acked && desired_settings_) {
    // Not yet applied on this stream: the whole merged set (it includes the frame's own).
    *stream->write.mutable_settings() = *desired_settings_;
    entry.settings_version = desired_version_;
    entry.settings = desired_settings_;
  } else {
    stream->write.clear_settings();
  }
  if (in_flight_.empty()) last_progress_ = Clock::now();
  if (in_flight_.size() >= kMaxInFlight) in_flight_.pop_front();
  entry.frame_id = stream->write.frame_id();
  entry.submitted = pending_submitted_;
  if (stream->write.has_packed()) {
    const auto& counts = stream->write.packed().feet_counts();
    entry.feet_counts.assign(counts.begin(), counts.end());
  }
  in_flight_.push_back(std::move(entry));
  ++counters_.frames_sent;
  stream->write_in_flight = true;
  return true;
}

uint64_t SessionCore::SubmitImpl(const PoseFrame& frame, bool awaited) {
  std::lock_guard submit_lock(submit_mutex_);
  const uint64_t id = frame.frame_id != 0 ? frame.frame_id : last_frame_id_ + 1;
  last_frame_id_ = std::max(last_frame_id_, id);
  const bool packed = options_.packed_min_characters > 0 &&
                      frame.characters.size() >= options_.packed_min_characters &&
                      !HasCharacterSettings(frame);
  EncodePoseFrame(frame, options_.frame, packed, &staging_);
  if (forget_parts_.exchange(false, std::memory_order_relaxed)) known_parts_.clear();
  if (!frame.parts.empty() || !known_parts_.empty()) {
    // Parts not in this frame are re-sent where they were, without the velocities they were last
    // given (the server derives zero for a part that stands still).
    for (auto& [part_id, part] : known_parts_) part.velocity = part.angular_velocity = {};
    for (const PartTransform& part : frame.parts) known_parts_[part.part_id] = part;
    frame_parts_.clear();
    for (const auto& [part_id, part] : known_parts_) frame_parts_.push_back(part);
    EncodeParts(frame_parts_, options_.frame, staging_.mutable_parts());
  }
  staging_.set_frame_id(id);
  if (frame.level_id.empty()) staging_.set_level_id(options_.level_id);
  const Clock::time_point now = Clock::now();

  std::shared_ptr<StreamReactor> writer;
  {
    std::lock_guard lock(mutex_);
    ++counters_.frames_submitted;
    if (has_pending_) {
      // Latest wins: the unsent frame is dropped (its settings live on in desired_settings_).
      ++counters_.frames_skipped_local;
      if (awaited_id_ && *awaited_id_ == pending_.frame_id()) awaited_superseded_ = true;
    }
    if (staging_.has_settings()) {
      auto merged = desired_settings_ ? std::make_shared<pb::SolverSettings>(*desired_settings_)
                                      : std::make_shared<pb::SolverSettings>();
      merged->MergeFrom(staging_.settings());
      desired_settings_ = std::move(merged);
      ++desired_version_;
    }
    pending_.Swap(&staging_);
    has_pending_ = true;
    pending_submitted_ = now;
    if (awaited) {
      awaited_id_ = id;
      if (awaited_result_) UnpinLocked(awaited_result_);
      awaited_result_ = nullptr;
      awaited_superseded_ = false;
    }
    if (stream_ && TakeWriteLocked(stream_.get())) writer = stream_;
  }
  if (writer) writer->StartWrite(&writer->write);
  return id;
}

void SessionCore::OnWriteDone(StreamReactor* stream, bool ok) {
  bool write = false;
  bool release = false;
  {
    std::lock_guard lock(mutex_);
    stream->write_in_flight = false;
    if (!ok) stream->write_broken = true;
    write = TakeWriteLocked(stream);
    if (!stream->write_in_flight && stream->read_done && !stream->hold_released) {
      stream->hold_released = true;
      release = true;
    }
  }
  if (write) stream->StartWrite(&stream->write);
  if (release) stream->RemoveHold();
}

void SessionCore::OnReadDone(StreamReactor* stream, bool ok) {
  if (!ok) {
    // The server finished the stream, or it broke: no more answers on it.
    bool release = false;
    {
      std::lock_guard lock(mutex_);
      stream->read_done = true;
      if (!stream->write_in_flight && !stream->hold_released) {
        stream->hold_released = true;
        release = true;
      }
    }
    if (release) stream->RemoveHold();
    return;
  }

  const Clock::time_point now = Clock::now();
  const uint64_t id = stream->read.frame_id();
  std::optional<InFlight> sent;
  AnswerBuffer* buffer = nullptr;
  {
    std::lock_guard lock(mutex_);
    // Frames older than the answer were skipped by the server (counted in skipped_frames).
    while (!in_flight_.empty() && in_flight_.front().frame_id < id) in_flight_.pop_front();
    if (!in_flight_.empty() && in_flight_.front().frame_id == id) {
      sent = std::move(in_flight_.front());
      in_flight_.pop_front();
    }
    buffer = writing_ = FreeBufferLocked();
  }
  static const std::vector<uint32_t> kNoFeetCounts;
  const std::vector<uint32_t>& feet_counts = sent ? sent->feet_counts : kNoFeetCounts;
  CorrectionFrame* answer = &buffer->frame;
  // The conversion runs outside the mutex: Latest() and Submit() never wait for it.
  Status decoded = DecodeCorrectionFrame(stream->read, options_.frame, feet_counts, answer);
  if (!decoded.ok()) {
    answer->error = decoded.message();
    answer->error_code = static_cast<int>(decoded.code());
  }
  uint64_t character_errors = 0;
  for (const CharacterCorrection& c : answer->characters) character_errors += !c.error.empty();

  {
    std::lock_guard lock(mutex_);
    ++counters_.frames_answered;
    counters_.frames_skipped_server += stream->read.skipped_frames();
    counters_.character_errors += character_errors;
    if (!answer->error.empty()) ++counters_.frame_errors;
    // A part the level does not have (or no longer has): forget every known part, so that the
    // next frames carry only what the engine sends again (else each frame would be refused).
    if (answer->error_code == static_cast<int>(StatusCode::kInvalidArgument) &&
        answer->error.find("].part_id") != std::string::npos) {
      forget_parts_.store(true, std::memory_order_relaxed);
    }
    if (sent) {
      rtt_.Add(Milliseconds(now - sent->submitted));
      if (sent->settings_version > 0) AcknowledgeSettingsLocked(stream, *sent, *answer);
    }
    last_progress_ = now;
    if (!stream->answered) {
      stream->answered = true;
      backoff_.Reset();
      if (had_failure_) {
        ++counters_.reconnects;
        had_failure_ = false;
      }
    }
    if (awaited_id_ && !awaited_result_) {
      if (id == *awaited_id_) {
        awaited_result_ = buffer;
        ++buffer->readers;
      }
      if (id > *awaited_id_) awaited_superseded_ = true;
    }
    latest_ = buffer;
    writing_ = nullptr;
    latest_arrival_ = now;
  }
  answer_cv_.notify_all();
  stream->StartRead(&stream->read);
}

void SessionCore::AcknowledgeSettingsLocked(StreamReactor* stream, const InFlight& sent,
                                            const CorrectionFrame& answer) {
  if (answer.error.empty()) {
    stream->settings_acked = std::max(stream->settings_acked, sent.settings_version);
    if (sent.settings_version > accepted_version_) {
      accepted_version_ = sent.settings_version;
      accepted_settings_ = sent.settings;
    }
  } else if (answer.error_code == static_cast<int>(StatusCode::kInvalidArgument) &&
             sent.settings_version > accepted_version_) {
    // The server refused the settings (this client sends well-formed frames otherwise): go
    // back to the last accepted set, as a new version so that it is sent until applied.
    desired_settings_ =
        accepted_settings_ ? accepted_settings_ : std::make_shared<const pb::SolverSettings>();
    ++desired_version_;
  }
}

SessionCore::AnswerBuffer* SessionCore::FreeBufferLocked() {
  for (const std::unique_ptr<AnswerBuffer>& b : buffers_) {
    if (b.get() != latest_ && b.get() != writing_ && b->readers == 0) return b.get();
  }
  buffers_.push_back(std::make_unique<AnswerBuffer>());
  return buffers_.back().get();
}

void SessionCore::OnStreamDestroyed() {
  // Notified under the mutex: once it is released, Shutdown may return and this be destroyed.
  std::lock_guard lock(mutex_);
  --live_streams_;
  answer_cv_.notify_all();
}

void SessionCore::OnDone(StreamReactor* stream, const grpc::Status& status) {
  std::lock_guard lock(mutex_);
  if (stream_.get() == stream) {
    const Clock::time_point now = Clock::now();
    stream_.reset();
    counters_.frames_lost += in_flight_.size();
    in_flight_.clear();
    // The fade starts at the first loss of the stream after the last answer (failed reconnects
    // must not move it later).
    if (disconnected_at_ <= latest_arrival_) disconnected_at_ = now;
    had_failure_ = true;
    last_stream_status_ = status.ok()
                              ? Status(StatusCode::kUnavailable, "the server ended the stream")
                              : FromGrpc(status);
    next_attempt_ = now + backoff_.Next();
  }
  supervisor_cv_.notify_all();
  answer_cv_.notify_all();
}

LatestStatus SessionCore::Latest(CorrectionFrame* out) const {
  AnswerBuffer* answer = nullptr;
  Clock::time_point arrival, disconnected_at;
  bool connected = false;
  {
    std::lock_guard lock(mutex_);
    answer = latest_;
    if (answer) ++answer->readers;  // pinned: the reactor writes elsewhere meanwhile
    arrival = latest_arrival_;
    disconnected_at = disconnected_at_;
    connected = stream_ && stream_->answered;
  }
  LatestStatus status;
  status.connected = connected;
  if (!answer) {
    *out = CorrectionFrame{};
    return status;
  }
  *out = answer->frame;  // vector assignment keeps out's capacity
  {
    std::lock_guard lock(mutex_);
    --answer->readers;
  }
  const Clock::time_point now = Clock::now();
  // Away: no answer for stale_after, or the stream went down (whichever came first).
  Clock::time_point fade_begin = arrival + options_.stale_after;
  if (!connected) fade_begin = std::min(fade_begin, std::max(disconnected_at, arrival));
  status.available = true;
  status.frame_id = out->frame_id;
  status.age_s = std::chrono::duration<double>(now - arrival).count();
  status.weight_scale = FadeScale(now - fade_begin, options_.fade_time);
  ScaleWeights(status.weight_scale, out);
  return status;
}

Status SessionCore::Correct(const PoseFrame& frame, std::chrono::milliseconds timeout,
                            CorrectionFrame* out) {
  const Clock::time_point deadline = Clock::now() + timeout;
  std::lock_guard correct_lock(correct_mutex_);
  uint64_t generation = 0;
  {
    std::lock_guard lock(mutex_);
    if (!stream_) {
      return {StatusCode::kUnavailable,
              fmt::format("no stream to {} (reconnecting after: {})", client_->address,
                          last_stream_status_.message())};
    }
    generation = stream_->generation;
  }
  const uint64_t id = SubmitImpl(frame, true);
  AnswerBuffer* result = nullptr;
  Status status;
  {
    std::unique_lock lock(mutex_);
    const auto stream_changed = [&] { return !stream_ || stream_->generation != generation; };
    answer_cv_.wait_until(lock, deadline, [&] {
      return awaited_result_ || awaited_superseded_ || shutdown_ || stream_changed();
    });
    result = awaited_result_;  // stays pinned until copied below
    awaited_result_ = nullptr;
    if (result) {
      status = Status::Ok();
    } else if (awaited_superseded_) {
      status = {StatusCode::kAborted, fmt::format("frame {} was superseded by a newer frame", id)};
    } else if (shutdown_) {
      status = {StatusCode::kCancelled, "the session is closing"};
    } else if (stream_changed()) {
      status = {StatusCode::kUnavailable,
                fmt::format("the stream ended before frame {} was answered: {}", id,
                            last_stream_status_.message())};
    } else {
      status = {StatusCode::kDeadlineExceeded,
                fmt::format("frame {} not answered within {} ms", id, timeout.count())};
    }
    awaited_id_.reset();
    awaited_superseded_ = false;
  }
  if (!result) return status;
  *out = result->frame;
  {
    std::lock_guard lock(mutex_);
    UnpinLocked(result);
  }
  if (!out->error.empty()) return {static_cast<StatusCode>(out->error_code), out->error};
  return Status::Ok();
}

SessionStats SessionCore::Stats() const {
  SessionStats stats;
  std::vector<double> samples;
  {
    std::lock_guard lock(mutex_);
    stats = counters_;
    stats.connected = stream_ && stream_->answered;
    samples = rtt_.samples();
  }
  stats.rtt_samples = samples.size();
  if (!samples.empty()) {
    stats.rtt_max_ms = *std::max_element(samples.begin(), samples.end());
    stats.rtt_p99_ms = RttWindow::Percentile(&samples, 99.0);
    stats.rtt_p50_ms = RttWindow::Percentile(&samples, 50.0);
  }
  return stats;
}

}  // namespace client

// ---- Session ------------------------------------------------------------------------------------

Session::Session(std::shared_ptr<client::SessionCore> core) : core_(std::move(core)) {}
Session::~Session() { core_->Shutdown(); }

uint64_t Session::Submit(const PoseFrame& frame) { return core_->Submit(frame); }
LatestStatus Session::Latest(CorrectionFrame* out) const { return core_->Latest(out); }
Status Session::Correct(const PoseFrame& frame, std::chrono::milliseconds timeout,
                        CorrectionFrame* out) {
  return core_->Correct(frame, timeout, out);
}
SessionStats Session::Stats() const { return core_->Stats(); }
const SessionOptions& Session::options() const { return core_->options(); }

}  // namespace footfall
