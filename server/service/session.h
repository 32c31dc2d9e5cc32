// Session: the state of one StreamCorrections stream. Per-character solver state (locks,
// smoothing, pelvis) keyed by character_id, the sticky settings, and reusable frame buffers.
// Not thread-safe: one stream's frames are processed one at a time (the reactor guarantees it).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <unordered_map>
#include <vector>

#include "server/core/settings.h"
#include "server/core/solver.h"
#include "server/core/status.h"
#include "server/level/level.h"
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
  // Moving ground: the frame's parts (PoseFrame.parts) are checked against `level` (an id that is
  // not one of its parts is INVALID_ARGUMENT "parts[2].part_id 9 is not a part of level 'x'",
  // nothing kept) and kept per stream, last ones win; a part's velocities not given are derived
  // from its last transform on this stream and time_s (zero without one). When `level` is a new
  // version (a hot replace) the transforms of parts it still has are kept, the others dropped.
  core::Status Prepare(const pb::PoseFrame& frame,
                       const std::shared_ptr<const level::Level>& level);

  // What this frame is solved against: the level with this stream's parts posed (the level
  // itself when it has no parts). Valid until the next Prepare.
  const core::GroundQuery& ground() const;
  // This stream's transform of `part_id`, or null (never given or dropped).
  const core::PartMotion* part(uint32_t part_id) const;

  DecodedFrame& frame() { return frame_; }
  std::span<core::CharacterState* const> states() const { return states_; }
  size_t character_count() const { return characters_.size(); }

 private:
  struct Entry {
    core::CharacterState state;
    std::chrono::steady_clock::time_point last_seen;
  };
  void ForgetIdle(std::chrono::steady_clock::time_point now);
  core::Status CheckParts(const level::Level& level) const;
  void UpdateParts(const std::shared_ptr<const level::Level>& level, double time_s);

  struct PartEntry {
    core::PartMotion motion;
    double time_s = 0.0;  // PoseFrame.time_s when it was given
  };

  core::SolverSettings sticky_;
  Limits limits_;
  DecodedFrame frame_;
  std::vector<core::CharacterState*> states_;
  std::unordered_map<uint64_t, Entry> characters_;
  std::chrono::steady_clock::time_point last_sweep_{};
  std::map<uint32_t, PartEntry> parts_;        // part id -> its last transform on this stream
  std::unique_ptr<level::PosedLevel> posed_;   // for the level of the last frame with parts
  std::shared_ptr<const level::Level> level_;  // the last frame's level (ground() without parts)
};

}  // namespace footfall::service
