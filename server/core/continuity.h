// Continuity of a stream's frames for one character: whether this frame follows the last one
// closely enough for its history (speeds, smoothing, locks) to mean anything.
//
// A frame is a discontinuity, and the character's state is reset as if it were new (no lock, no
// smoothing, no pelvis history: the answer is the unsmoothed solve), when
//   * time_s went backwards, or forward by more than kMaxFrameGap_s (a paused or resumed game, a
//     client clock that jumped: a time step that large would make every spring and blend blow up);
//   * the root moved farther than kMaxJointSpeed_mps * dt + kJumpMargin_m (a teleport, a respawn);
//   * an animated ankle moved farther than that (an animation cut, a T-pose frame).
// A frame with the same time_s as the last one (a resend) is neither: it is solved without
// history (dt 0: nothing is smoothed) and the state is kept.
#pragma once

#include "server/core/character_state.h"
#include "server/core/solver.h"

namespace footfall::core {

inline constexpr double kMaxFrameGap_s = 1.0;
// Faster than any animated joint moves (a sprinter's swinging foot peaks near 15 m/s), m/s.
inline constexpr float kMaxJointSpeed_mps = 20.0f;
// Added to that distance so that a late frame's ordinary motion is never a jump, meters.
inline constexpr float kJumpMargin_m = 0.1f;

struct Continuity {
  bool continuous = false;  // history applies: dt_s > 0 and no discontinuity
  float dt_s = 0.0f;        // (0, kMaxFrameGap_s] when continuous, else 0
  bool reset = false;       // a discontinuity: the caller resets the state (ResetCharacterState)
};

// Judges `input` against `state` (which must already have input's foot count).
Continuity CheckContinuity(const CharacterState& state, const CharacterInput& input);

// Forgets everything of the character but its foot count: the next step is a first frame.
void ResetCharacterState(size_t foot_count, CharacterState* state);

}  // namespace footfall::core
