// Contact as the clip has it on its own flat floor (the reference every metric is measured
// against): per foot and frame, planted or not, from the original clip alone.
//
//   A sole point (heel, ball or tip, clip.h) is down when it is at most kDownHeight_m above the
//   clip's floor and moves horizontally slower than kDownSpeed_mps. A foot is in contact when one
//   of its sole points is down. Gaps of at most kMaxGapFrames frames inside a contact are filled,
//   and contacts shorter than kMinPhase_s are dropped (a swing foot brushing the floor).
//
// The contact curve (the "clip's own contact curve" mode, the curve an animator would author for
// the seed's III-D weights): 1 during contact, easing to 0 over kCurveRamp_s before touchdown and
// after lift-off (or over half the gap when the next contact comes sooner, so the curve always
// reaches 0 while the foot is up), so the weight is already 1 when the foot lands.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "tests/replay/clip.h"

namespace footfall::replay {

inline constexpr float kDownHeight_m = 0.04f;
inline constexpr float kDownSpeed_mps = 0.30f;
inline constexpr size_t kMaxGapFrames = 3;
inline constexpr float kMinPhase_s = 0.05f;
inline constexpr float kCurveRamp_s = 0.10f;

// One contact phase: frames [begin, end) of the clip.
struct ContactPhase {
  size_t begin = 0;
  size_t end = 0;
};

struct FootContacts {
  std::vector<uint8_t> contact;    // per frame: 1 in contact
  std::vector<uint8_t> heel_down;  // per frame: the heel sole point is down (inside contacts)
  std::vector<uint8_t> ball_down;  // per frame: the ball sole point is down (inside contacts)
  std::vector<uint8_t> tip_down;   // per frame: the tip sole point is down (inside contacts)
  std::vector<float> curve;        // per frame: contact weight 0..1
  std::vector<ContactPhase> phases;
};

struct ClipContacts {
  std::array<FootContacts, kFeet> feet;
};

ClipContacts AnalyzeContacts(const FootClip& clip);

// The contacts of a clip cut at frame `cut` (a teleport): every phase spanning it ends at `cut`
// and a new one begins on the frame after; frame `cut` is out of contact (no step across the
// cut is measured). The curve is unchanged.
ClipContacts CutContacts(const ClipContacts& contacts, size_t cut);

}  // namespace footfall::replay
