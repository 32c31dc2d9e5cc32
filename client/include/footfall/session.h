// footfall::Session: one StreamCorrections stream, used once per engine frame.
//
//   session->Submit(pose_frame);                 // never blocks
//   footfall::CorrectionFrame answer;            // reuse it: Latest() keeps its capacity
//   footfall::LatestStatus s = session->Latest(&answer);  // never blocks
//   for each foot: blend answer.characters[i].feet[f] with its weights (0 = the animation)
//
// Threading model. A Session owns one background thread (reconnects with backoff and detects a
// stalled stream) and drives the stream with gRPC's callback API (ClientBidiReactor), whose
// reactions run on gRPC's threads. The engine's threads only ever touch a latest-wins slot and a
// published answer, each behind a mutex that is held for O(1) work (a swap, a counter), never
// across I/O or a conversion:
//   * Submit converts the frame (engine frame -> canonical, nested or packed) on the caller's
//     thread, swaps it into the slot, and starts a write if none is in flight. When the previous
//     write is still in flight, the slot keeps only the newest frame; a replaced one is counted
//     as skipped locally. One write in flight, at most one frame waiting: memory is bounded.
//   * Answers are converted back (canonical -> engine frame) on a gRPC thread into one of a few
//     reused buffers and published by setting a pointer; Latest pins the newest buffer, copies
//     it out and unpins it. Neither waits for the server, nor for the other.
//   * Correct waits, but never past its timeout.
// Every method may be called from any thread; concurrent Submit (and Correct) calls are
// serialized among themselves.
//
// When the server is away (the stream is down: killed, restarting, unreachable; or no answer
// came for stale_after: a hung server, or an engine that stopped submitting), Latest keeps
// returning the last correction with its weights (position and rotation weight, pelvis offset)
// scaled down linearly from the moment it went away to 0 over fade_time, then weight 0: the
// animation as it is. Meanwhile the session reconnects with exponential backoff (reconnect_min
// doubling up to reconnect_max, +-20% jitter, reset once a stream is answered) and resumes: the
// frames on a new stream carry the sticky settings again until the server has applied them.
// Per-character solver state (locks, smoothing) starts afresh on the new stream. A stream with
// frames written and no answer for stall_timeout is cancelled and reconnected.
//
// Lifetime: the Session holds its own reference to the Client's channel and may outlive the
// Client. Destroying it cancels the stream (the server frees its per-stream state at once),
// joins its thread and waits for gRPC to confirm the cancellation (normally well under a
// millisecond; it is not a network round trip). Do not destroy it while another thread is in one
// of its methods.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "footfall/engine_frame.h"
#include "footfall/export.h"
#include "footfall/status.h"
#include "footfall/types.h"

namespace footfall {

namespace client {
class SessionCore;  // client/src/session.cc
}  // namespace client

struct SessionOptions {
  std::string level_id;  // level of frames whose PoseFrame::level_id is empty
  // The frame of every pose handed in and every correction handed out (engine_frame.h).
  EngineFrame frame = EngineFrame::kCanonical;
  // Sticky settings sent with the first frame of every stream (before any frame's own settings).
  std::optional<SolverSettings> settings;
  // Frames with at least this many characters are sent in the packed (structure of arrays)
  // form, about 40x cheaper to encode for crowds; 0 = always nested. Frames with per-character
  // settings are always nested. The answer comes back in the same form and is unpacked here.
  uint32_t packed_min_characters = 64;
  // Latest: the weights of the last correction fall linearly from 1 to 0 over fade_time once
  // the server is away. 0 = drop to weight 0 at once.
  std::chrono::milliseconds fade_time{300};
  // The server counts as away when no answer arrived for this long (or the stream is down).
  std::chrono::milliseconds stale_after{250};
  // Reconnect backoff: the first retry after reconnect_min, doubling up to reconnect_max.
  std::chrono::milliseconds reconnect_min{100};
  std::chrono::milliseconds reconnect_max{2000};
  // A stream with frames written but no answer for this long is cancelled and reconnected (a
  // hung server or a half-open connection). 0 = never.
  std::chrono::milliseconds stall_timeout{3000};
  // Round-trip statistics are computed over the last rtt_window answered frames [16, 65536].
  uint32_t rtt_window = 1024;
};

// What Latest() returned.
struct LatestStatus {
  bool available = false;     // an answer has arrived on this session; false: `out` was cleared
  uint64_t frame_id = 0;      // the frame the answer belongs to
  double age_s = 0.0;         // seconds since it arrived (steady clock)
  float weight_scale = 0.0f;  // 1 while the server answers; fades to 0 while it is away
  bool connected = false;     // the current stream has been answered (the server is there)
};

// Counters since the session was opened. Every submitted frame ends as exactly one of: answered,
// skipped locally (replaced in the slot before it was sent), skipped by the server (latest wins
// there too, reported in CorrectionFrame::skipped_frames), lost (sent on a stream that ended
// before answering), or still in flight.
struct SessionStats {
  uint64_t frames_submitted = 0;
  uint64_t frames_sent = 0;  // written to a stream
  uint64_t frames_answered = 0;
  uint64_t frames_skipped_local = 0;
  uint64_t frames_skipped_server = 0;
  uint64_t frames_lost = 0;
  uint64_t frame_errors = 0;      // answers carrying a whole-frame error
  uint64_t character_errors = 0;  // characters answered with their own error
  uint64_t streams_started = 0;
  uint64_t reconnects = 0;  // a stream answered after an earlier one had ended
  bool connected = false;
  // Round trip Submit -> answer of that frame id, over the last rtt_window answers, ms.
  double rtt_p50_ms = 0.0;
  double rtt_p99_ms = 0.0;
  double rtt_max_ms = 0.0;
  uint64_t rtt_samples = 0;  // samples in the window
  uint64_t frames_skipped() const { return frames_skipped_local + frames_skipped_server; }
};

class FOOTFALL_API Session {
 public:
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Hands the newest frame to the stream and returns its frame id (PoseFrame::frame_id, or the
  // previous id + 1 when that is 0). Never blocks and never fails: validation is the server's,
  // and a bad frame or character comes back as an error in its answer. Frame ids should
  // increase; answers are matched to frames by id.
  uint64_t Submit(const PoseFrame& frame);

  // Copies the newest answer into `*out` (reusing its capacity) with its weights scaled by
  // weight_scale, and says how fresh it is. Never blocks. Before the first answer `*out` is
  // cleared and available is false: use the animation as it is.
  LatestStatus Latest(CorrectionFrame* out) const;

  // The simple synchronous path: sends `frame` on the stream and waits for its answer, at most
  // `timeout`. The answer is not faded. Errors: kDeadlineExceeded; kUnavailable when no stream
  // is up or it ends meanwhile; kAborted when a newer frame (from a concurrent Submit) was
  // answered instead; the whole-frame error of the answer (e.g. kNotFound for an unknown level,
  // with *out filled). Per-character errors are in out->characters[i].error with an OK status.
  Status Correct(const PoseFrame& frame, std::chrono::milliseconds timeout, CorrectionFrame* out);

  SessionStats Stats() const;
  const SessionOptions& options() const;

 private:
  friend class Client;
  explicit Session(std::shared_ptr<client::SessionCore> core);
  std::shared_ptr<client::SessionCore> core_;
};

}  // namespace footfall
