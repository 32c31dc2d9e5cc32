#include "server/service/frame_feed.h"

#include <algorithm>

namespace footfall::service {

std::shared_ptr<FrameFeed::Entry> FrameFeed::Open(const std::string& peer) {
  std::lock_guard lock(mutex_);
  auto entry = std::make_shared<Entry>(next_id_++, peer);
  streams_.emplace(entry->id(), entry);
  return entry;
}

void FrameFeed::Close(const std::shared_ptr<Entry>& entry) {
  if (!entry) return;
  std::lock_guard lock(mutex_);
  streams_.erase(entry->id());
}

std::vector<FeedStreamInfo> FrameFeed::Streams() const {
  std::vector<std::shared_ptr<Entry>> entries;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, entry] : streams_) entries.push_back(entry);
  }
  std::vector<FeedStreamInfo> out;
  out.reserve(entries.size());
  for (const auto& entry : entries) out.push_back(entry->Info());
  std::sort(out.begin(), out.end(), [](const FeedStreamInfo& a, const FeedStreamInfo& b) {
    return a.stream_id < b.stream_id;
  });
  return out;
}

std::shared_ptr<FrameFeed::Entry> FrameFeed::Find(uint64_t stream_id) const {
  std::lock_guard lock(mutex_);
  auto found = streams_.find(stream_id);
  return found == streams_.end() ? nullptr : found->second;
}

void FrameFeed::Entry::Publish(const DecodedFrame& frame, uint64_t frame_id, double time_s,
                               const std::string& level_id, uint64_t level_version,
                               uint32_t server_time_us, Clock::time_point now) {
  frames_.fetch_add(1, std::memory_order_relaxed);
  characters_.store(static_cast<uint32_t>(frame.characters.size()), std::memory_order_relaxed);
  server_time_us_.store(server_time_us, std::memory_order_relaxed);
  if (level_id != level_id_) {  // only this stream's frames write level_id_
    std::lock_guard lock(info_mutex_);
    level_id_ = level_id;
  }
  ++rate_window_frames_;
  const auto window = now - rate_window_start_;
  if (window >= std::chrono::seconds(1)) {
    if (rate_window_start_ != Clock::time_point{}) {
      rate_hz_.store(
          static_cast<double>(rate_window_frames_) / std::chrono::duration<double>(window).count(),
          std::memory_order_relaxed);
    }
    rate_window_start_ = now;
    rate_window_frames_ = 0;
  }

  if (watchers_.load(std::memory_order_relaxed) == 0) return;
  if (now - last_copy_ < std::chrono::duration<double>(1.0 / kMaxRateHz)) return;
  std::unique_lock lock(ring_mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;  // a viewer is copying: this frame is not shown
  last_copy_ = now;
  FeedFrame& slot = ring_[(sequence_ + 1) % kRingSize];
  slot.sequence = sequence_ + 1;
  slot.frame_id = frame_id;
  slot.time_s = time_s;
  slot.level_id = level_id;
  slot.level_version = level_version;
  slot.server_time_us = server_time_us;
  slot.characters.clear();
  slot.feet.clear();
  const size_t characters = std::min(frame.characters.size(), kMaxCharacters);
  const core::SolverSettings& base = frame.settings;
  for (size_t i = 0; i < characters; ++i) {
    const DecodedCharacter& c = frame.characters[i];
    const core::CharacterOutput& out = frame.outputs[i];
    const core::SolverSettings& settings =
        c.settings_index < 0 ? base : frame.overrides[static_cast<size_t>(c.settings_index)];
    FeedCharacter& fc = slot.characters.emplace_back();
    fc.character_id = c.input.character_id;
    fc.root_m = c.input.root_position;
    fc.first_foot = static_cast<uint32_t>(slot.feet.size());
    fc.error = !c.error.empty();
    if (fc.error) continue;
    fc.pelvis_offset_m = out.pelvis_offset;
    const size_t feet = std::min(c.input.feet.size(), out.feet.size());
    fc.foot_count = static_cast<uint32_t>(feet);
    for (size_t f = 0; f < feet; ++f) {
      const core::FootInput& in = c.input.feet[f];
      const core::FootOutput& o = out.feet[f];
      FeedFoot& foot = slot.feet.emplace_back();
      foot.animated_m = in.ankle_position;
      foot.target_m = o.ik_position;
      foot.animated_rotation = in.ankle_rotation;
      foot.target_rotation = o.ik_rotation;
      foot.ground_point_m = o.ground_point;
      foot.ground_normal = o.ground_normal;
      const glm::vec3 reference = in.toe_position.value_or(in.ankle_position);
      foot.ray_origin_m = reference + glm::vec3(0.0f, settings.ray_start_above_m, 0.0f);
      foot.ray_length_m = settings.ray_start_above_m + settings.ray_length_below_m;
      foot.weight = o.position_weight;
      foot.contact = o.contact_weight;
      foot.grounded = o.grounded;
      foot.locked = o.locked;
    }
  }
  ++sequence_;
}

void FrameFeed::Entry::Answered(Clock::duration arrival_to_written) {
  answer_ns_.store(std::chrono::duration_cast<std::chrono::nanoseconds>(arrival_to_written).count(),
                   std::memory_order_relaxed);
}

bool FrameFeed::Entry::Read(uint64_t after, FeedFrame* out) const {
  std::lock_guard lock(ring_mutex_);
  if (sequence_ <= after) return false;
  *out = ring_[sequence_ % kRingSize];
  return true;
}

FeedStreamInfo FrameFeed::Entry::Info() const {
  FeedStreamInfo info;
  info.stream_id = id_;
  info.peer = peer_;
  {
    std::lock_guard lock(info_mutex_);
    info.level_id = level_id_;
  }
  info.frames = frames_.load(std::memory_order_relaxed);
  info.characters = characters_.load(std::memory_order_relaxed);
  info.rate_hz = rate_hz_.load(std::memory_order_relaxed);
  info.server_time_ms = server_time_us_.load(std::memory_order_relaxed) * 1e-3;
  info.answer_ms = static_cast<double>(answer_ns_.load(std::memory_order_relaxed)) * 1e-6;
  info.watchers = watchers_.load(std::memory_order_relaxed);
  return info;
}

}  // namespace footfall::service
