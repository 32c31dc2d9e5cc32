// FootClip: what the replay needs of a captured animation, in the clip's own frame (Y up,
// meters): per frame the hips, and per leg the hip joint, ankle, toe base and the ankle's
// orientation in footfall's canonical foot frame. Built from a BVH (forward kinematics) or
// synthesized (a simple walk, for tests that run without the real data).
//
// The canonical foot frame (server/core/conventions.h): local +Z forward along the foot, local +Y
// up out of the sole, local +X = up x forward (the foot's left). A BVH ankle joint's own axes are
// whatever the skeleton's rest pose made them (in the CMU skeleton the ankle's +Y is rolled about
// 20 degrees off the sole normal, because the rest pose splays the legs), so, like Unity's
// humanoid avatar normalizing bone frames for GetIKRotation, the clip carries one constant
// rotation per foot, `canonical_from_joint`, found from the clip itself: local up = world up seen
// from the ankle joint, averaged over the frames where that foot stands flat and still; local
// forward = the ankle-to-toe offset made perpendicular to it. canonical = joint * that.
//
// Sole points (how a rigid foot touches the ground; the same numbers go to the solver as
// foot_height_m and toe_height_m, so the solver and the evaluation agree on where the sole is):
//   heel sole = ankle - up * foot_height_m - forward * heel_back_m
//   ball sole = toe - up * toe_height_m
//   tip sole  = toe tip - up * toe_height_m       (the front of the foot)
// with up = canonical rotation * +Y. The toe tip is the toe base moved along the foot's forward
// by the length of the toe joint's End Site offset (half the ankle-to-toe length without one):
// the rigid foot the solver plants, not the capture's own toe bend. A BVH has no heel joint:
// heel_back_m (how far the heel reaches behind the ankle) is an assumption, the solver's default
// heel probe offset (5 cm). The footprint sent to the solver is the same: heel probe heel_back_m
// behind the ankle, ball probe at the toe tip (MeasureFootprint). toe_height_m is an assumption
// about the character (the toe base joint above the sole; default 3 cm, the solver's default);
// foot_height_m follows from the skeleton: toe_height_m + the drop from ankle to toe base measured
// along the flat foot's up. The clip's floor is the 10th percentile of the lowest sole point over
// the frames where that foot is still (horizontal speed < kStillSpeed_mps): the height its feet
// rest on.
#pragma once

#include <array>
#include <cstddef>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <string>
#include <vector>

#include "server/core/status.h"
#include "tests/replay/bvh.h"

namespace footfall::replay {

inline constexpr size_t kLeft = 0;
inline constexpr size_t kRight = 1;
inline constexpr size_t kFeet = 2;

// Joint names of a BVH clip (case-sensitive, as in the file). Defaults fit the CMU files of
// ../shared/data (cmu_131_01_walk.bvh). The hip and knee are the ankle's grandparent and parent.
struct ClipJointNames {
  std::string hips = "Hips";
  std::string left_ankle = "LeftAnkle";
  std::string left_toe = "LeftToe";
  std::string right_ankle = "RightAnkle";
  std::string right_toe = "RightToe";
};

// Joint names detected from common naming schemes: the CMU files (LeftAnkle/LeftToe), the
// cgspeed conversion and Motionbuilder (LeftFoot/LeftToeBase), Mixamo (mixamorig:LeftFoot),
// and side-suffixed rigs (foot.L, Foot_L, l_ankle). Names are compared without case, without any
// namespace prefix up to a ':' and without '_', '.', '-' and spaces. The ankle is a joint named
// foot or ankle with the side's mark; the toe is the first joint below it named toe, toes,
// toebase or ball, else its first child that is not an End Site. The hips are the joint named
// hips, hip, pelvis or root, else the first root of the file. INVALID_ARGUMENT naming what is
// missing, with the joints the file has.
core::StatusOr<ClipJointNames> DetectClipJoints(const BvhClip& bvh, const std::string& name);

// Meters per clip unit from the skeleton's size: of the common units (meters, centimeters,
// inches, millimeters, the cgspeed CMU conversion's 0.056444 m) the one that makes the mean
// thigh + shin length of `joints` closest to a human's 0.85 m (in ratio). The ankle's parent and
// grandparent are the knee and the hip.
float DetectUnitScale(const BvhClip& bvh, const ClipJointNames& joints);

// True when frame 0 is a T-pose the exporter inserted (the cgspeed conversion does): every value
// of the frame's rotation channels is an integer and frame 1 is not, or frame 0's pose is far
// from frame 1's (some foot more than 0.2 m away at unit scale `unit_scale`).
bool FirstFrameIsInsertedPose(const BvhClip& bvh, const ClipJointNames& joints, float unit_scale);

struct ClipFootPose {
  glm::vec3 hip_m{0.0f};              // hip joint (top of the thigh), clip frame, meters
  glm::vec3 ankle_m{0.0f};            // clip frame, meters
  glm::vec3 toe_m{0.0f};              // toe base, clip frame, meters
  glm::vec3 tip_m{0.0f};              // toe tip (the toe's End Site), clip frame, meters
  glm::quat rotation{1.0f, 0, 0, 0};  // ankle, canonical foot frame (see above), clip frame
};

struct ClipFrame {
  glm::vec3 hips_m{0.0f};  // the root joint, clip frame, meters
  glm::quat hips_rotation{1.0f, 0, 0, 0};
  std::array<ClipFootPose, kFeet> feet;
};

struct FootClip {
  std::string name;           // file name or "synthetic-walk"
  double frame_time_s = 0.0;  // seconds between frames
  std::vector<ClipFrame> frames;
  std::array<float, kFeet> leg_length_m{};              // hip -> knee -> ankle bone lengths, meters
  std::array<glm::quat, kFeet> canonical_from_joint{};  // see above (identity when synthetic)
  float toe_height_m = 0.03f;                           // toe base above the sole, meters
  float foot_height_m = 0.08f;                          // ankle above the sole, meters
  float heel_back_m = 0.05f;  // heel behind the ankle, along the foot's forward, meters
  float floor_y_m = 0.0f;     // the clip's own floor, clip frame Y, meters

  double duration_s() const { return frame_time_s * static_cast<double>(frames.size()); }
};

// Horizontal speed under which a foot counts as still when estimating the floor and the
// canonical foot frames, meters per second.
inline constexpr float kStillSpeed_mps = 0.15f;

struct ClipOptions {
  ClipJointNames joints;
  float unit_scale = 1.0f;     // meters per clip unit (> 0)
  float toe_height_m = 0.03f;  // [0, 0.2] the toe base above the sole, meters
  size_t first_frame = 0;      // use frames [first_frame, last_frame)
  size_t last_frame = 0;       // 0 = to the end
};

// Builds the clip: forward kinematics of every frame, the canonical foot frames, heights, floor.
// INVALID_ARGUMENT naming the joint when a joint is missing or has no grandparent, when the frame
// range is empty, or when unit_scale <= 0.
core::StatusOr<FootClip> MakeFootClip(const BvhClip& bvh, const std::string& name,
                                      const ClipOptions& options);

// A deterministic synthetic walk (no data needed): `duration_s` at 120 Hz, walking +Z at about
// 1.2 m/s after a short standing start, flat feet in stance on the floor y = 0, swing arcs 12 cm
// high, legs as long as the walk stretches them (hip to ankle). Stance feet do not slide (0 m by
// construction).
FootClip MakeSyntheticWalk(double duration_s = 4.0);

// Sole points of one foot pose (clip or world frame: any frame, as long as it is one).
glm::vec3 HeelSole(const glm::vec3& ankle_m, const glm::quat& rotation, float foot_height_m,
                   float heel_back_m);
glm::vec3 BallSole(const glm::vec3& toe_m, const glm::quat& rotation, float toe_height_m);
// The tip sole uses toe_height_m too (a flat foot's toe tip is level with its toe base).
inline glm::vec3 TipSole(const glm::vec3& tip_m, const glm::quat& rotation, float toe_height_m) {
  return BallSole(tip_m, rotation, toe_height_m);
}

// The foot's extent along its forward, meters, for the solver's probe offsets (both measured
// from the ankle, as the solver lays its footprint out): the heel behind it (heel_back_m) and the
// toe tip ahead of it (mean over the clip of the ankle -> tip vector along the foot's forward).
struct FootprintExtent {
  float heel_behind_ankle_m = 0.05f;
  float tip_ahead_of_ankle_m = 0.18f;
};
FootprintExtent MeasureFootprint(const FootClip& clip);

}  // namespace footfall::replay
