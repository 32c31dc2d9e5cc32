// FrameFeed: what the live viewer (server/observe/viewer) sees of the streams, fed by the
// per-frame path without ever making it wait. Each stream has an entry (its peer, rate, server
// time); while at least one viewer watches a stream, the stream copies at most kMaxRateHz frames a
// second into the entry's bounded ring of kRingSize slots, and only when the ring's lock is free
// (try_lock): a viewer that is reading drops that frame, never the engine's answer. Nothing is
// copied for streams nobody watches (one relaxed load per frame).
//
// Threads: Open/Close/Streams/Find take the registry mutex (stream open and close, the viewer's
// list); Publish and Read take only the entry's ring mutex, Publish with try_lock.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "server/service/proto_convert.h"

namespace footfall::service {

struct FeedFoot {
  glm::vec3 animated_m{0.0f};      // world, meters: the animated ankle sent by the engine
  glm::vec3 target_m{0.0f};        // world, meters: the corrected ankle IK goal answered
  glm::vec3 ground_point_m{0.0f};  // world, meters: where the sole meets the ground
  glm::vec3 ground_normal{0.0f, 1.0f, 0.0f};   // world, unit
  glm::quat animated_rotation{1.0f, 0, 0, 0};  // world, unit: the animated ankle's
  glm::quat target_rotation{1.0f, 0, 0, 0};    // world, unit: the corrected ankle's
  glm::vec3 ray_origin_m{0.0f};                // world, meters: top of the reference ray
  float ray_length_m = 0.0f;                   // meters, straight down from ray_origin_m
  float weight = 0.0f;                         // [0, 1] position weight answered
  float contact = 0.0f;                        // [0, 1] contact weight used
  bool grounded = false;
  bool locked = false;
};

struct FeedCharacter {
  uint64_t character_id = 0;
  glm::vec3 root_m{0.0f};           // world, meters
  glm::vec3 pelvis_offset_m{0.0f};  // world, meters (Y <= 0)
  uint32_t first_foot = 0;          // into FeedFrame::feet
  uint32_t foot_count = 0;
  bool error = false;  // the character was answered with its own error
};

// One solved frame as the viewer shows it.
struct FeedFrame {
  uint64_t sequence = 0;  // 1, 2, ... per stream entry; 0: nothing published yet
  uint64_t frame_id = 0;
  double time_s = 0.0;  // the frame's time_s
  std::string level_id;
  uint64_t level_version = 0;
  uint32_t server_time_us = 0;  // microseconds
  std::vector<FeedCharacter> characters;
  std::vector<FeedFoot> feet;
};

// The viewer's line of the stream list.
struct FeedStreamInfo {
  uint64_t stream_id = 0;
  std::string peer;
  std::string level_id;
  uint64_t frames = 0;          // answered
  uint32_t characters = 0;      // in the last frame
  double rate_hz = 0.0;         // answered frames per second, over the last second or so
  double server_time_ms = 0.0;  // last frame: arrival to answer, milliseconds
  double answer_ms = 0.0;       // last frame: arrival to its answer written out, milliseconds
  uint32_t watchers = 0;
};

class FrameFeed {
 public:
  static constexpr size_t kRingSize = 4;
  static constexpr double kMaxRateHz = 30.0;      // frames copied per watched stream per second
  static constexpr size_t kMaxCharacters = 1024;  // characters copied per frame (the first ones)

  class Entry;
  // The stream's handle; Close when the stream ends.
  std::shared_ptr<Entry> Open(const std::string& peer);
  void Close(const std::shared_ptr<Entry>& entry);

  std::vector<FeedStreamInfo> Streams() const;
  // nullptr when no such stream is open.
  std::shared_ptr<Entry> Find(uint64_t stream_id) const;

 private:
  mutable std::mutex mutex_;
  uint64_t next_id_ = 1;                                          // guarded by mutex_
  std::unordered_map<uint64_t, std::shared_ptr<Entry>> streams_;  // guarded by mutex_
};

class FrameFeed::Entry {
 public:
  using Clock = std::chrono::steady_clock;
  Entry(uint64_t id, std::string peer) : id_(id), peer_(std::move(peer)) {}

  uint64_t id() const { return id_; }

  // Per-frame path. Records the frame's numbers for the stream list (relaxed stores) and, when
  // watched and due, copies it into the ring unless a viewer holds the ring. Never waits.
  void Publish(const DecodedFrame& frame, uint64_t frame_id, double time_s,
               const std::string& level_id, uint64_t level_version, uint32_t server_time_us,
               Clock::time_point now);
  // Per-frame path: the answer of the last published frame was written out.
  void Answered(Clock::duration arrival_to_written);

  // Viewer side. Watch/Unwatch count the viewers of this stream.
  void Watch() { watchers_.fetch_add(1, std::memory_order_relaxed); }
  void Unwatch() { watchers_.fetch_sub(1, std::memory_order_relaxed); }
  // Copies the newest published frame into `out` when its sequence is above `after`; false
  // otherwise (out unchanged). Holds the ring lock for the copy only.
  bool Read(uint64_t after, FeedFrame* out) const;
  FeedStreamInfo Info() const;

 private:
  const uint64_t id_;
  const std::string peer_;
  std::atomic<uint32_t> watchers_{0};
  // Stream list numbers, written by the stream's frames (one at a time), read by the viewer.
  std::atomic<uint64_t> frames_{0};
  std::atomic<uint32_t> characters_{0};
  std::atomic<uint32_t> server_time_us_{0};
  std::atomic<int64_t> answer_ns_{0};
  std::atomic<double> rate_hz_{0.0};
  // Only the stream's frames touch these (one at a time).
  Clock::time_point rate_window_start_{};
  uint64_t rate_window_frames_ = 0;
  Clock::time_point last_copy_{};
  mutable std::mutex info_mutex_;  // guards level_id_ (written only when it changes)
  std::string level_id_;

  mutable std::mutex ring_mutex_;
  std::array<FeedFrame, kRingSize> ring_;  // guarded by ring_mutex_
  uint64_t sequence_ = 0;                  // guarded by ring_mutex_; newest is ring_[seq % size]
};

}  // namespace footfall::service
