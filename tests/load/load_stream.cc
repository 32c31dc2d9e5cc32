#include "tests/load/load_stream.h"

#include <algorithm>
#include <cstring>
#include <string>

namespace footfall::load {
namespace {

float MicrosecondsBetween(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<float, std::micro>(to - from).count();
}

size_t AnsweredFeet(const pb::CorrectionFrame& answer) {
  if (answer.has_packed()) return static_cast<size_t>(answer.packed().foot_flags_size());
  size_t feet = 0;
  for (const pb::CharacterCorrection& c : answer.characters()) feet += c.feet_size();
  return feet;
}

}  // namespace

void PlacementProtocol::Prepare(uint64_t frame_id, double period_s, Request* frame) {
  if (frame_id > 1) frame->clear_settings();
  frame->set_frame_id(frame_id);
  frame->set_time_s(static_cast<double>(frame_id) * period_s);
}

float PlacementProtocol::Count(const Response& answer, size_t feet_per_frame,
                               StreamTotals* totals) {
  totals->skipped += answer.skipped_frames();
  if (!answer.error().empty()) {
    ++totals->frame_errors;
  } else {
    if (answer.has_packed()) {
      totals->character_errors += answer.packed().errors_size();
    } else {
      for (const pb::CharacterCorrection& c : answer.characters()) {
        totals->character_errors += !c.error().empty();
      }
    }
    totals->wrong_feet += AnsweredFeet(answer) != feet_per_frame;
  }
  const uint64_t version = answer.level_version();
  totals->max_level_version = std::max(totals->max_level_version, version);
  if (totals->min_level_version == 0 || version < totals->min_level_version) {
    totals->min_level_version = version;
  }
  return static_cast<float>(answer.server_time_us());
}

void EchoProtocol::Prepare(uint64_t frame_id, double, Request* message) {
  std::string& payload = *message->mutable_payload();
  if (payload.size() < sizeof(frame_id)) payload.resize(sizeof(frame_id), 'x');
  std::memcpy(payload.data(), &frame_id, sizeof(frame_id));
}

uint64_t EchoProtocol::FrameId(const Response& answer) {
  uint64_t frame_id = 0;
  if (answer.payload().size() >= sizeof(frame_id)) {
    std::memcpy(&frame_id, answer.payload().data(), sizeof(frame_id));
  }
  return frame_id;
}

template <typename Protocol>
LoadStream<Protocol>::LoadStream(typename Protocol::Stub* stub, Request frame,
                                 size_t feet_per_frame, double rate_hz)
    : stub_(stub),
      write_(std::move(frame)),
      feet_per_frame_(feet_per_frame),
      period_s_(1.0 / rate_hz) {}

template <typename Protocol>
void LoadStream<Protocol>::Start() {
  Protocol::Call(stub_, &context_, this);
  this->AddHold();  // Send is called from outside the reactions until Close
  this->StartRead(&answer_);
  this->StartCall();
}

template <typename Protocol>
void LoadStream<Protocol>::PrepareWrite(const Pending& next) {
  Protocol::Prepare(next.frame_id, period_s_, &write_);
  if (next.scheduled >= measure_from_) {
    send_lag_us_.push_back(MicrosecondsBetween(next.scheduled, Clock::now()));
  }
}

template <typename Protocol>
void LoadStream<Protocol>::Send(uint64_t frame_id, Clock::time_point scheduled) {
  {
    std::lock_guard lock(mutex_);
    ring_[frame_id % kRing] = {frame_id, scheduled};
    if (writing_) {
      if (queue_.size() < kMaxQueue) {
        queue_.push_back({frame_id, scheduled});
        ++totals_.sent;
      } else {
        ++totals_.queue_overflow;
      }
      return;
    }
    ++totals_.sent;
    writing_ = true;
    PrepareWrite({frame_id, scheduled});
  }
  this->StartWrite(&write_);
}

template <typename Protocol>
void LoadStream<Protocol>::Close() {
  bool writes_done = false;
  {
    std::lock_guard lock(mutex_);
    closing_ = true;
    if (!writing_ && !writes_done_) writes_done = writes_done_ = true;
  }
  if (writes_done) this->StartWritesDone();
  this->RemoveHold();
}

template <typename Protocol>
void LoadStream<Protocol>::OnWriteDone(bool ok) {
  bool write = false, writes_done = false;
  {
    std::lock_guard lock(mutex_);
    if (!ok) {
      ++totals_.write_failures;
      totals_.write_failures += queue_.size();
      queue_.clear();
      writing_ = false;
      return;
    }
    if (!queue_.empty()) {
      PrepareWrite(queue_.front());
      queue_.pop_front();
      write = true;
    } else {
      writing_ = false;
      if (closing_ && !writes_done_) writes_done = writes_done_ = true;
    }
  }
  if (write) this->StartWrite(&write_);
  if (writes_done) this->StartWritesDone();
}

template <typename Protocol>
void LoadStream<Protocol>::OnReadDone(bool ok) {
  if (!ok) return;  // the stream ended; OnDone follows
  const Clock::time_point now = Clock::now();
  {
    std::lock_guard lock(mutex_);
    const uint64_t frame_id = Protocol::FrameId(answer_);
    const Pending& sent = ring_[frame_id % kRing];
    bool measured = false;
    if (sent.frame_id == frame_id) {
      const float latency = MicrosecondsBetween(sent.scheduled, now);
      measured = sent.scheduled >= measure_from_;
      (measured ? latency_us_ : warmup_latency_us_).push_back(latency);
    } else {
      ++totals_.unmatched;
    }
    ++totals_.answered;
    const float server_us = Protocol::Count(answer_, feet_per_frame_, &totals_);
    if (measured) server_us_.push_back(server_us);
  }
  this->StartRead(&answer_);
}

template <typename Protocol>
void LoadStream<Protocol>::OnDone(const grpc::Status& status) {
  std::lock_guard lock(mutex_);
  status_ = status;
  done_ = true;
  done_cv_.notify_all();
}

template <typename Protocol>
grpc::Status LoadStream<Protocol>::Wait(Clock::time_point deadline) {
  std::unique_lock lock(mutex_);
  if (!done_cv_.wait_until(lock, deadline, [this] { return done_; })) {
    lock.unlock();
    context_.TryCancel();
    lock.lock();
    done_cv_.wait_for(lock, std::chrono::seconds(2), [this] { return done_; });
    if (!done_) return {grpc::StatusCode::DEADLINE_EXCEEDED, "stream did not end"};
    return {grpc::StatusCode::DEADLINE_EXCEEDED, "stream cancelled: answers still missing"};
  }
  return status_;
}

template <typename Protocol>
void LoadStream<Protocol>::TakeSamples(std::vector<float>* latency_us,
                                       std::vector<float>* server_us,
                                       std::vector<float>* send_lag_us,
                                       std::vector<float>* warmup_latency_us) {
  std::lock_guard lock(mutex_);
  latency_us->insert(latency_us->end(), latency_us_.begin(), latency_us_.end());
  server_us->insert(server_us->end(), server_us_.begin(), server_us_.end());
  send_lag_us->insert(send_lag_us->end(), send_lag_us_.begin(), send_lag_us_.end());
  warmup_latency_us->insert(warmup_latency_us->end(), warmup_latency_us_.begin(),
                            warmup_latency_us_.end());
  latency_us_.clear();
  server_us_.clear();
  send_lag_us_.clear();
  warmup_latency_us_.clear();
}

template <typename Protocol>
bool LoadStream<Protocol>::finished() const {
  std::lock_guard lock(mutex_);
  return done_;
}

template <typename Protocol>
StreamTotals LoadStream<Protocol>::totals() const {
  std::lock_guard lock(mutex_);
  return totals_;
}

SilentStream::SilentStream(pb::FootPlacementService::Stub* stub, pb::PoseFrame frame,
                           double rate_hz)
    : stub_(stub), write_(std::move(frame)), period_s_(1.0 / rate_hz) {}

void SilentStream::Start() {
  stub_->async()->StreamCorrections(&context_, this);
  StartCall();  // and no StartRead, ever
}

void SilentStream::Send(uint64_t frame_id) {
  {
    std::lock_guard lock(mutex_);
    if (done_) return;
    if (writing_) {
      ++totals_.held;
      return;
    }
    writing_ = true;
    ++totals_.sent;
    PlacementProtocol::Prepare(frame_id, period_s_, &write_);
  }
  StartWrite(&write_);
}

void SilentStream::OnWriteDone(bool ok) {
  std::lock_guard lock(mutex_);
  writing_ = false;
  if (!ok) ++totals_.failed;
}

void SilentStream::OnDone(const grpc::Status&) {
  std::lock_guard lock(mutex_);
  done_ = true;
  done_cv_.notify_all();
}

bool SilentStream::Stop(Clock::time_point deadline) {
  context_.TryCancel();
  std::unique_lock lock(mutex_);
  return done_cv_.wait_until(lock, deadline, [this] { return done_; });
}

SilentStream::Totals SilentStream::totals() const {
  std::lock_guard lock(mutex_);
  return totals_;
}

template class LoadStream<PlacementProtocol>;
template class LoadStream<EchoProtocol>;

}  // namespace footfall::load
