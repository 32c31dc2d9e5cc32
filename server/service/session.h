// Session: the state of one StreamCorrections stream. Per-character solver state (locks,
// smoothing, pelvis) keyed by character_id, the sticky settings, and reusable frame buffers.
// Not thread-safe: one stream's frames are processed one at a time (the reactor guarantees it).
#pragma once

#include <chrono>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "server/core/settings.h"
#include "server/core/solver.h"
#include "server/core/status.h"
#include "server/service/limits.h"
#include "server/service/proto_convert.h"

namespace footfall::service {

class Session {
 public:
  Session(const core::SolverSettings& defaults, const Limits& limits);

  // Decodes `frame` on top of the sticky settings (a frame's settings become sticky), looks up
  // or creates each character's state, and forgets characters unseen for
  // limits.character_idle_s. A repeated character_id within the frame is that character's error.
  // On error the session is unchanged.
  core::Status Prepare(const pb::PoseFrame& frame);

  DecodedFrame& frame() { return frame_; }
  std::span<core::CharacterState* const> states() const { return states_; }
  size_t character_count() const { return characters_.size(); }

 private:
  struct Entry {
    core::CharacterState state;
    std::chrono::steady_clock::time_point last_seen;
  };
  void ForgetIdle(std::chrono::steady_clock::time_point now);

  core::SolverSettings sticky_;
  Limits limits_;
  DecodedFrame frame_;
  std::vector<core::CharacterState*> states_;
  std::unordered_map<uint64_t, Entry> characters_;
  std::chrono::steady_clock::time_point last_sweep_{};
};

}  // namespace footfall::service
