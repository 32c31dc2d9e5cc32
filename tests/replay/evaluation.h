// Evaluation of one replayed configuration against the level's IK layers (ground truth: Embree
// raycasts in this process on the same mesh the server holds), per foot and per contact phase,
// contact as the clip has it on its own flat floor (clip_contact.h).
//
// Per frame and foot the final pose is what an engine shows after applying the correction:
//   pelvis   = the answer's pelvis_offset (configurations with pelvis; else 0), added to the hips
//            and the hip joints, and to every animated leg joint (a swinging leg moves with the
//            pelvis; a weighted IK goal overrides it, as in Unity's and Unreal's foot IK)
//   ankle    = mix(animated ankle + pelvis, ik_position, position_weight)
//   rotation = slerp(animated rotation, ik_rotation, rotation_weight)   (canonical foot frame)
//   toe      = ankle + (rotation * inverse(animated rotation)) * (animated toe - animated ankle)
//   tip      = ankle + (same rotation) * (animated tip - animated ankle)
//   soles    = HeelSole(ankle), BallSole(toe), TipSole(tip) (clip.h), with the same heel_back_m,
//            foot_height_m / toe_height_m the solver was given: the foot touches the ground where
//            its lowest sole point does.
// Ground under a sole point: a ray straight down on the IK layers from 0.5 m above the higher of
// the point and the root (so a foot sunk into a slope still finds the slope's top, not what lies
// under it), up to 3.5 m. Heights are vertical (world Y) differences.
//
// Metrics (keys of report.json; ratios in [0, 1]):
//   contact_frames            foot-frames in contact (both feet counted), over all walkers
//   penetration_frames_ratio  contact foot-frames whose deepest sole point (heel, ball, tip) is
//                             > 1 cm below ground
//   max_penetration_m         deepest sole point below ground over contact foot-frames (>= 0)
//   float_frames_ratio        contact foot-frames whose lowest sole point is > 2 cm above ground
//                             (no part of the sole touches)
//   sliding_m_p95             95th percentile over contact foot-frames of the planted point's
//                             horizontal displacement since its contact phase began: frame by
//                             frame it moves by the smallest horizontal step (as a vector) of the
//                             sole points (heel, ball, tip) the clip has down in both frames. A
//                             foot rolling over its ball (toe-off) or pivoting on its heel (a
//                             turn) keeps that point still and does not slide; a foot whose every
//                             planted point moves does.
//   jitter_m_p99              99th percentile over contact foot-frames of the frame-to-frame
//                             jump (3D) of the planted target: of the sole points the clip has
//                             down in both frames, the one that moved least (a foot rolling over
//                             its ball keeps that point still; a target snapping between two
//                             treads moves them all)
//   skating_ratio             GMD (Karunratanakul et al. 2023): frames where a foot joint
//                             (ankle or toe base) < 5 cm above the ground moves horizontally
//                             > 0.5 m/s (speed over 0.05 s, GMD's 20 fps), either foot, over all
//                             frames and walkers
//   overreach_frames_ratio    foot-frames (all, not only contact) whose ankle is farther than the
//                             clip's hip -> knee -> ankle length (+ 1 mm) from its hip joint
// Extras (report.json "details"): the third difference of the planted target (p99, the same
// point rule over four frames),
// root jitter (third difference of the final hips height, p99, and the largest frame-to-frame
// hips jump), swing foot-frames below ground, locked fraction, and the worst frames.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <string>
#include <vector>

#include "server/core/ground_query.h"
#include "tests/replay/clip.h"
#include "tests/replay/clip_contact.h"
#include "tests/replay/placement.h"

namespace footfall::replay {

inline constexpr float kPenetrationLimit_m = 0.01f;
inline constexpr float kFloatLimit_m = 0.02f;
inline constexpr float kSkatingHeight_m = 0.05f;
inline constexpr float kSkatingSpeed_mps = 0.5f;
inline constexpr float kSkatingWindow_s = 0.05f;
inline constexpr float kOverreachSlack_m = 0.001f;

enum SolePoint : size_t { kHeel = 0, kBall = 1, kTip = 2 };
inline constexpr size_t kSolePoints = 3;

// One foot of one frame, final pose, world space.
struct FootSample {
  glm::vec3 ankle_m{0.0f};
  glm::vec3 toe_m{0.0f};
  glm::vec3 tip_m{0.0f};
  glm::quat rotation{1.0f, 0, 0, 0};            // canonical foot frame
  std::array<glm::vec3, kSolePoints> sole_m{};  // heel, ball, tip sole points
  std::array<float, kSolePoints> ground_y_m{};  // world Y of the ground under each
  std::array<bool, kSolePoints> ground{};       // ground found under it
  glm::vec3 hip_m{0.0f};                        // hip joint after the pelvis offset
  float position_weight = 0.0f;                 // as answered (0 for `none`)
  bool locked = false;
  bool grounded = false;        // the server's `grounded`
  float contact_weight = 0.0f;  // the server's contact weight (given or derived), 0 for `none`
};

// The final pose of one walker over the clip.
struct WalkerTrack {
  std::vector<std::array<FootSample, kFeet>> feet;  // per frame
  std::vector<glm::vec3> hips_m;                    // per frame, after the pelvis offset
  std::vector<glm::vec3> pelvis_offset_m;           // per frame
};

// Fills the ground heights of every sample of `track` (`placed` gives the root heights).
void MeasureGround(const core::GroundQuery& level, uint32_t ik_layer_mask, const PlacedWalk& placed,
                   WalkerTrack* track);

// Worst frames, for the report's "where" column.
struct Location {
  std::string metric;  // "penetration", "float", "sliding", "jitter", "overreach"
  size_t walker = 0;
  size_t frame = 0;
  size_t foot = 0;          // kLeft or kRight
  float value_m = 0.0f;     // the metric's value at that frame
  glm::vec3 where_m{0.0f};  // world position (the sole point or ankle concerned)
};

struct Metrics {
  size_t frames = 0;          // frames * walkers
  size_t contact_frames = 0;  // foot-frames
  float penetration_frames_ratio = 0.0f;
  float max_penetration_m = 0.0f;
  float float_frames_ratio = 0.0f;
  float sliding_m_p95 = 0.0f;
  float jitter_m_p99 = 0.0f;
  float skating_ratio = 0.0f;
  float overreach_frames_ratio = 0.0f;
  // Extras.
  float sliding_m_max = 0.0f;
  float jitter_m_max = 0.0f;
  float jitter_d3_m_p99 = 0.0f;                 // third difference of the planted target in contact
  float root_jitter_d3_m_p99 = 0.0f;            // third difference of the final hips height
  float root_jump_m_max = 0.0f;                 // largest frame-to-frame change of the hips height
  float swing_penetration_frames_ratio = 0.0f;  // swing foot-frames > 1 cm below ground
  float mean_abs_contact_gap_m = 0.0f;          // mean |lowest sole point - ground| in contact
  float locked_contact_ratio = 0.0f;            // contact foot-frames the server reported locked
  float weighted_contact_ratio = 0.0f;          // contact foot-frames with position_weight >= 0.5
  std::vector<Location> worst;  // a few worst frames per metric that misses its target
};

// Per-frame values of one walker (for plots and for the test's diagnostics).
struct FrameValues {
  std::array<float, kFeet> lowest_gap_m{};  // lowest sole point above ground (NaN: no ground)
  std::array<float, kFeet> deepest_m{};     // deepest sole point below ground (>= 0)
  std::array<float, kFeet> sliding_m{};     // pivot drift in contact (0 outside)
};

Metrics ComputeMetrics(const FootClip& clip, const ClipContacts& contacts,
                       const std::vector<WalkerTrack>& tracks, double frame_time_s);

std::vector<FrameValues> ComputeFrameValues(const ClipContacts& contacts, const WalkerTrack& track);

}  // namespace footfall::replay
