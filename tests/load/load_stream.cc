#include "tests/load/load_stream.h"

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

LoadStream::LoadStream(pb::FootPlacementService::Stub* stub, pb::PoseFrame frame,
                       size_t feet_per_frame, double rate_hz)
    : stub_(stub),
      write_(std::move(frame)),
      feet_per_frame_(feet_per_frame),
      period_s_(1.0 / rate_hz) {}

void LoadStream::Start() {
  stub_->async()->StreamCorrections(&context_, this);
  AddHold();  // Send is called from outside the reactions until Close
  StartRead(&answer_);
  StartCall();
}

void LoadStream::PrepareWrite(const Pending& next) {
  if (next.frame_id > 1) write_.clear_settings();
  write_.set_frame_id(next.frame_id);
  write_.set_time_s(static_cast<double>(next.frame_id) * period_s_);
  send_lag_us_.push_back(MicrosecondsBetween(next.scheduled, Clock::now()));
}

void LoadStream::Send(uint64_t frame_id, Clock::time_point scheduled) {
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
  StartWrite(&write_);
}

void LoadStream::Close() {
  bool writes_done = false;
  {
    std::lock_guard lock(mutex_);
    closing_ = true;
    if (!writing_ && !writes_done_) writes_done = writes_done_ = true;
  }
  if (writes_done) StartWritesDone();
  RemoveHold();
}

void LoadStream::OnWriteDone(bool ok) {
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
  if (write) StartWrite(&write_);
  if (writes_done) StartWritesDone();
}

void LoadStream::OnReadDone(bool ok) {
  if (!ok) return;  // the stream ended; OnDone follows
  const Clock::time_point now = Clock::now();
  {
    std::lock_guard lock(mutex_);
    const Pending& sent = ring_[answer_.frame_id() % kRing];
    if (sent.frame_id == answer_.frame_id()) {
      latency_us_.push_back(MicrosecondsBetween(sent.scheduled, now));
    }
    ++totals_.answered;
    totals_.skipped += answer_.skipped_frames();
    server_us_.push_back(static_cast<float>(answer_.server_time_us()));
    if (!answer_.error().empty()) {
      ++totals_.frame_errors;
    } else {
      if (answer_.has_packed()) {
        totals_.character_errors += answer_.packed().errors_size();
      } else {
        for (const pb::CharacterCorrection& c : answer_.characters()) {
          totals_.character_errors += !c.error().empty();
        }
      }
      totals_.wrong_feet += AnsweredFeet(answer_) != feet_per_frame_;
    }
    const uint64_t version = answer_.level_version();
    totals_.max_level_version = std::max(totals_.max_level_version, version);
    if (totals_.min_level_version == 0 || version < totals_.min_level_version) {
      totals_.min_level_version = version;
    }
  }
  StartRead(&answer_);
}

void LoadStream::OnDone(const grpc::Status& status) {
  std::lock_guard lock(mutex_);
  status_ = status;
  done_ = true;
  done_cv_.notify_all();
}

grpc::Status LoadStream::Wait(Clock::time_point deadline) {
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

void LoadStream::TakeSamples(std::vector<float>* latency_us, std::vector<float>* server_us,
                             std::vector<float>* send_lag_us) {
  std::lock_guard lock(mutex_);
  latency_us->insert(latency_us->end(), latency_us_.begin(), latency_us_.end());
  server_us->insert(server_us->end(), server_us_.begin(), server_us_.end());
  send_lag_us->insert(send_lag_us->end(), send_lag_us_.begin(), send_lag_us_.end());
  latency_us_.clear();
  server_us_.clear();
  send_lag_us_.clear();
}

bool LoadStream::finished() const {
  std::lock_guard lock(mutex_);
  return done_;
}

StreamTotals LoadStream::totals() const {
  std::lock_guard lock(mutex_);
  return totals_;
}

}  // namespace footfall::load
