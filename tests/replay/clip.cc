#include "tests/replay/clip.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>
#include <limits>
#include <numbers>
#include <optional>

namespace footfall::replay {

namespace {

constexpr glm::vec3 kUp{0.0f, 1.0f, 0.0f};

float HorizontalDistance(const glm::vec3& a, const glm::vec3& b) {
  return std::hypot(a.x - b.x, a.z - b.z);
}

// Value below which `fraction` of `values` lie (nearest rank); 0 for an empty set.
float Percentile(std::vector<float> values, float fraction) {
  if (values.empty()) return 0.0f;
  const size_t k = std::min(values.size() - 1,
                            static_cast<size_t>(fraction * static_cast<float>(values.size())));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

// Horizontal speed of a track at frame f (central difference; one-sided at the ends), m/s.
float TrackSpeed(const std::vector<glm::vec3>& track, size_t f, double dt_s) {
  if (track.size() < 2) return 0.0f;
  const size_t a = f == 0 ? 0 : f - 1;
  const size_t b = std::min(track.size() - 1, f + 1);
  return HorizontalDistance(track[b], track[a]) / static_cast<float>(dt_s * double(b - a));
}

// Rotation whose local axes are (x, y, z) = (up x forward, up, forward); both unit, orthogonal.
glm::quat FrameFromUpForward(const glm::vec3& up, const glm::vec3& forward) {
  return glm::normalize(glm::quat_cast(glm::mat3(glm::cross(up, forward), up, forward)));
}

}  // namespace

glm::vec3 HeelSole(const glm::vec3& ankle_m, const glm::quat& rotation, float foot_height_m,
                   float heel_back_m) {
  return ankle_m - rotation * glm::vec3(0.0f, foot_height_m, heel_back_m);
}

glm::vec3 BallSole(const glm::vec3& toe_m, const glm::quat& rotation, float toe_height_m) {
  return toe_m - (rotation * kUp) * toe_height_m;
}

FootprintExtent MeasureFootprint(const FootClip& clip) {
  // In the canonical frame the foot's forward is local +Z.
  double front = 0.0;
  size_t n = 0;
  for (const ClipFrame& frame : clip.frames) {
    for (const ClipFootPose& p : frame.feet) {
      front += (glm::inverse(p.rotation) * (p.tip_m - p.ankle_m)).z;
      ++n;
    }
  }
  FootprintExtent e;
  e.heel_behind_ankle_m = clip.heel_back_m;
  if (n > 0) e.tip_ahead_of_ankle_m = static_cast<float>(front / static_cast<double>(n));
  return e;
}

core::StatusOr<FootClip> MakeFootClip(const BvhClip& bvh, const std::string& name,
                                      const ClipOptions& options) {
  if (!(options.unit_scale > 0.0f)) {
    return core::InvalidArgument(fmt::format("unit scale {} must be > 0", options.unit_scale));
  }
  const size_t last =
      options.last_frame == 0 ? bvh.frame_count : std::min(options.last_frame, bvh.frame_count);
  if (options.first_frame + 2 > last) {
    return core::InvalidArgument(fmt::format("{}: frames [{}, {}) of {}: fewer than 2 frames", name,
                                             options.first_frame, last, bvh.frame_count));
  }
  const auto find = [&](const std::string& joint, const char* role) -> core::StatusOr<int> {
    const int index = bvh.FindJoint(joint);
    if (index < 0) {
      std::string known;
      for (const BvhJoint& j : bvh.joints) {
        if (!j.end_site) known += (known.empty() ? "" : ", ") + j.name;
      }
      return core::InvalidArgument(
          fmt::format("{}: no joint '{}' for the {} (joints: {})", name, joint, role, known));
    }
    return index;
  };
  const auto hips = find(options.joints.hips, "hips");
  if (!hips.ok()) return hips.status();
  std::array<int, kFeet> ankle{}, toe{}, knee{}, hip{}, tip{};
  const std::array<const std::string*, kFeet> ankle_names = {&options.joints.left_ankle,
                                                             &options.joints.right_ankle};
  const std::array<const std::string*, kFeet> toe_names = {&options.joints.left_toe,
                                                           &options.joints.right_toe};
  for (size_t foot = 0; foot < kFeet; ++foot) {
    const auto a = find(*ankle_names[foot], foot == kLeft ? "left ankle" : "right ankle");
    if (!a.ok()) return a.status();
    const auto t = find(*toe_names[foot], foot == kLeft ? "left toe" : "right toe");
    if (!t.ok()) return t.status();
    ankle[foot] = *a;
    toe[foot] = *t;
    knee[foot] = bvh.joints[static_cast<size_t>(*a)].parent;
    hip[foot] = knee[foot] < 0 ? -1 : bvh.joints[static_cast<size_t>(knee[foot])].parent;
    tip[foot] = -1;
    for (size_t j = 0; j < bvh.joints.size(); ++j) {
      if (bvh.joints[j].parent == *t && bvh.joints[j].end_site) tip[foot] = static_cast<int>(j);
    }
    if (hip[foot] < 0) {
      return core::InvalidArgument(
          fmt::format("{}: ankle '{}' needs a parent (knee) and a grandparent (hip)", name,
                      *ankle_names[foot]));
    }
  }

  FootClip clip;
  clip.name = name;
  clip.frame_time_s = bvh.frame_time_s;
  clip.toe_height_m = options.toe_height_m;
  const float s = options.unit_scale;
  std::array<std::vector<glm::quat>, kFeet> joint_rotations;
  BvhPose pose;
  for (size_t f = options.first_frame; f < last; ++f) {
    ComputePose(bvh, f, s, &pose);
    ClipFrame frame;
    frame.hips_m = pose.positions_m[static_cast<size_t>(*hips)];
    frame.hips_rotation = pose.rotations[static_cast<size_t>(*hips)];
    for (size_t foot = 0; foot < kFeet; ++foot) {
      ClipFootPose& p = frame.feet[foot];
      p.hip_m = pose.positions_m[static_cast<size_t>(hip[foot])];
      p.ankle_m = pose.positions_m[static_cast<size_t>(ankle[foot])];
      p.toe_m = pose.positions_m[static_cast<size_t>(toe[foot])];
      joint_rotations[foot].push_back(pose.rotations[static_cast<size_t>(ankle[foot])]);
    }
    clip.frames.push_back(frame);
  }
  const size_t n = clip.frames.size();

  // Leg lengths, still frames, canonical foot frames.
  float drop_sum_m = 0.0f;
  for (size_t foot = 0; foot < kFeet; ++foot) {
    const BvhJoint& a = bvh.joints[static_cast<size_t>(ankle[foot])];
    const BvhJoint& k = bvh.joints[static_cast<size_t>(knee[foot])];
    clip.leg_length_m[foot] = s * (glm::length(a.offset) + glm::length(k.offset));

    std::vector<glm::vec3> ankles(n), toes(n);
    for (size_t f = 0; f < n; ++f) {
      ankles[f] = clip.frames[f].feet[foot].ankle_m;
      toes[f] = clip.frames[f].feet[foot].toe_m;
    }
    std::vector<size_t> still;
    std::vector<float> still_ankle_y, still_toe_y;
    for (size_t f = 0; f < n; ++f) {
      if (TrackSpeed(ankles, f, clip.frame_time_s) < kStillSpeed_mps &&
          TrackSpeed(toes, f, clip.frame_time_s) < kStillSpeed_mps) {
        still.push_back(f);
        still_ankle_y.push_back(ankles[f].y);
        still_toe_y.push_back(toes[f].y);
      }
    }
    // Flat and still: both joints within 2 cm of their low (10th percentile) still heights, so
    // a foot standing on its toes (a kneel) does not count.
    const float ankle_low = Percentile(still_ankle_y, 0.1f) + 0.02f;
    const float toe_low = Percentile(still_toe_y, 0.1f) + 0.02f;
    glm::vec3 up_local_sum(0.0f);
    for (size_t f : still) {
      if (ankles[f].y > ankle_low || toes[f].y > toe_low) continue;
      up_local_sum += glm::inverse(joint_rotations[foot][f]) * kUp;
    }
    // The toe base's offset in the ankle's frame (direction only).
    const glm::vec3 toe_local = glm::normalize(bvh.joints[static_cast<size_t>(toe[foot])].offset);
    const glm::vec3 toe_offset_m = s * bvh.joints[static_cast<size_t>(toe[foot])].offset;
    glm::vec3 up_local = glm::length(up_local_sum) > 0.0f ? glm::normalize(up_local_sum) : kUp;
    glm::vec3 forward_local = toe_local - glm::dot(toe_local, up_local) * up_local;
    if (glm::length(forward_local) < 1e-3f) forward_local = glm::vec3(0, 0, 1);
    forward_local = glm::normalize(forward_local);
    clip.canonical_from_joint[foot] = FrameFromUpForward(up_local, forward_local);
    drop_sum_m += -glm::dot(toe_offset_m, up_local);
    // The toe tip extends the rigid foot along its forward by the toe's End Site length (the
    // capture's own toe bend is not followed: the solver never sees it).
    const float tip_length_m =
        tip[foot] >= 0 ? s * glm::length(bvh.joints[static_cast<size_t>(tip[foot])].offset)
                       : 0.5f * glm::length(toe_offset_m);
    for (size_t f = 0; f < n; ++f) {
      ClipFootPose& p = clip.frames[f].feet[foot];
      p.rotation = glm::normalize(joint_rotations[foot][f] * clip.canonical_from_joint[foot]);
      p.tip_m = p.toe_m + p.rotation * glm::vec3(0.0f, 0.0f, tip_length_m);
    }
  }
  clip.foot_height_m = clip.toe_height_m + std::max(0.0f, 0.5f * drop_sum_m);

  // Floor: 10th percentile of the lowest sole point of still feet.
  std::vector<float> rest_y;
  for (size_t foot = 0; foot < kFeet; ++foot) {
    std::vector<glm::vec3> ankles(n);
    for (size_t f = 0; f < n; ++f) ankles[f] = clip.frames[f].feet[foot].ankle_m;
    for (size_t f = 0; f < n; ++f) {
      if (TrackSpeed(ankles, f, clip.frame_time_s) >= kStillSpeed_mps) continue;
      const ClipFootPose& p = clip.frames[f].feet[foot];
      rest_y.push_back(
          std::min(HeelSole(p.ankle_m, p.rotation, clip.foot_height_m, clip.heel_back_m).y,
                   BallSole(p.toe_m, p.rotation, clip.toe_height_m).y));
    }
  }
  if (rest_y.empty()) {
    for (const ClipFrame& frame : clip.frames) {
      for (const ClipFootPose& p : frame.feet) {
        rest_y.push_back(
            std::min(HeelSole(p.ankle_m, p.rotation, clip.foot_height_m, clip.heel_back_m).y,
                     BallSole(p.toe_m, p.rotation, clip.toe_height_m).y));
      }
    }
  }
  clip.floor_y_m = Percentile(rest_y, 0.1f);
  return clip;
}

FootClip MakeSyntheticWalk(double duration_s) {
  FootClip clip;
  clip.name = "synthetic-walk";
  clip.frame_time_s = 1.0 / 120.0;
  clip.toe_height_m = 0.03f;
  clip.foot_height_m = 0.08f;
  clip.floor_y_m = 0.0f;
  clip.canonical_from_joint = {glm::quat(1, 0, 0, 0), glm::quat(1, 0, 0, 0)};

  constexpr float kSpeed_mps = 1.2f;
  constexpr float kStride_m = 1.2f;        // one foot's cycle
  constexpr float kStanceFraction = 0.6f;  // of the cycle
  constexpr float kSwingHeight_m = 0.12f;
  constexpr float kHipWidth_m = 0.09f;
  constexpr float kFootWidth_m = 0.10f;
  constexpr float kHipsHeight_m = 0.90f;
  const glm::vec3 toe_offset_m(0.0f, -0.05f, 0.12f);  // flat foot: ankle 8 cm, toe base 3 cm up
  const std::array<float, kFeet> phase_offset = {0.0f, 0.5f};
  const std::array<float, kFeet> side = {1.0f, -1.0f};  // left foot at +X (the +Z walker's left)

  const auto frames = static_cast<size_t>(duration_s / clip.frame_time_s);
  for (size_t f = 0; f < frames; ++f) {
    const float t = static_cast<float>(f) * static_cast<float>(clip.frame_time_s);
    const float z = kSpeed_mps * t;
    const float phi = z / kStride_m;  // cycles walked
    ClipFrame frame;
    frame.hips_m = {0.0f, kHipsHeight_m + 0.015f * std::cos(4.0f * std::numbers::pi_v<float> * phi),
                    z};
    for (size_t foot = 0; foot < kFeet; ++foot) {
      ClipFootPose& p = frame.feet[foot];
      p.hip_m = frame.hips_m + glm::vec3(side[foot] * kHipWidth_m, -0.09f, 0.0f);
      const float u = phi + phase_offset[foot];
      const float k = std::floor(u);
      const float phase = u - k;  // [0, 1): stance first, then swing
      // The stance of cycle k is centered under the hips: anchor at the hips' z at mid-stance.
      const auto anchor = [&](float cycle) {
        return kStride_m * (cycle - phase_offset[foot] + 0.5f * kStanceFraction);
      };
      glm::vec3 ankle(side[foot] * kFootWidth_m, clip.foot_height_m, anchor(k));
      if (phase >= kStanceFraction) {
        const float s = (phase - kStanceFraction) / (1.0f - kStanceFraction);
        const float blend = s * s * (3.0f - 2.0f * s);
        ankle.z = anchor(k) + blend * (anchor(k + 1.0f) - anchor(k));
        ankle.y += kSwingHeight_m * std::sin(std::numbers::pi_v<float> * s);
      }
      p.ankle_m = ankle;
      p.rotation = glm::quat(1, 0, 0, 0);
      p.toe_m = ankle + toe_offset_m;
      p.tip_m = p.toe_m + glm::vec3(0.0f, 0.0f, 0.06f);
    }
    clip.frames.push_back(frame);
  }
  // The legs are as long as the walk stretches them (hip to ankle), so that it never overreaches.
  for (size_t foot = 0; foot < kFeet; ++foot) {
    float longest = 0.0f;
    for (const ClipFrame& frame : clip.frames) {
      longest = std::max(longest, glm::distance(frame.feet[foot].hip_m, frame.feet[foot].ankle_m));
    }
    clip.leg_length_m[foot] = longest + 0.001f;
  }
  return clip;
}

}  // namespace footfall::replay

namespace footfall::replay {
namespace {

// Lower case, without a namespace prefix (up to the last ':') and without separators.
std::string NormalizedJointName(std::string_view name) {
  const size_t colon = name.rfind(':');
  if (colon != std::string_view::npos) name.remove_prefix(colon + 1);
  std::string out;
  for (char c : name) {
    if (c == '_' || c == '.' || c == '-' || c == ' ') continue;
    out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return out;
}

// The part of a normalized name left after the side's mark ("left..", "l..", "..left", "..l"),
// or nullopt when the name has no mark of that side. `side` is "left" or "right".
std::optional<std::string> WithoutSide(const std::string& n, std::string_view side) {
  const std::string full(side);
  const char letter = side[0];
  if (n.starts_with(full)) return n.substr(full.size());
  if (n.ends_with(full)) return n.substr(0, n.size() - full.size());
  if (n.size() > 1 && n.front() == letter) return n.substr(1);
  if (n.size() > 1 && n.back() == letter) return n.substr(0, n.size() - 1);
  return std::nullopt;
}

bool IsOneOf(const std::string& s, std::initializer_list<std::string_view> words) {
  for (std::string_view w : words) {
    if (s == w) return true;
  }
  return false;
}

std::string JointList(const BvhClip& bvh) {
  std::string known;
  for (const BvhJoint& j : bvh.joints) {
    if (!j.end_site) known += (known.empty() ? "" : ", ") + j.name;
  }
  return known;
}

}  // namespace

core::StatusOr<ClipJointNames> DetectClipJoints(const BvhClip& bvh, const std::string& name) {
  ClipJointNames names;
  int hips = -1;
  for (size_t j = 0; j < bvh.joints.size() && hips < 0; ++j) {
    if (IsOneOf(NormalizedJointName(bvh.joints[j].name), {"hips", "hip", "pelvis", "root"})) {
      hips = static_cast<int>(j);
    }
  }
  if (hips < 0 && !bvh.joints.empty()) hips = 0;
  if (hips < 0) return core::InvalidArgument(name + ": no joints");
  names.hips = bvh.joints[static_cast<size_t>(hips)].name;

  for (const std::string_view side : {std::string_view("left"), std::string_view("right")}) {
    int ankle = -1;
    for (size_t j = 0; j < bvh.joints.size() && ankle < 0; ++j) {
      if (bvh.joints[j].end_site) continue;
      const auto rest = WithoutSide(NormalizedJointName(bvh.joints[j].name), side);
      if (rest && IsOneOf(*rest, {"foot", "ankle"})) ankle = static_cast<int>(j);
    }
    if (ankle < 0) {
      return core::InvalidArgument(fmt::format(
          "{}: no {} ankle joint (a name like {}Foot or {}Ankle; joints: {}); pass --joints", name,
          side, side == "left" ? "Left" : "Right", side == "left" ? "Left" : "Right",
          JointList(bvh)));
    }
    // The toe: the first descendant named like one, else the first child that is a joint.
    int toe = -1, first_child = -1;
    std::vector<bool> below(bvh.joints.size(), false);
    below[static_cast<size_t>(ankle)] = true;
    for (size_t j = static_cast<size_t>(ankle) + 1; j < bvh.joints.size(); ++j) {
      const BvhJoint& joint = bvh.joints[j];
      if (joint.parent < 0 || !below[static_cast<size_t>(joint.parent)]) continue;
      below[j] = true;
      if (joint.end_site) continue;
      if (first_child < 0 && joint.parent == ankle) first_child = static_cast<int>(j);
      const std::string n = NormalizedJointName(joint.name);
      const auto rest = WithoutSide(n, side);
      const std::string& base = rest ? *rest : n;
      if (toe < 0 && IsOneOf(base, {"toe", "toes", "toebase", "ball"})) toe = static_cast<int>(j);
    }
    if (toe < 0) toe = first_child;
    if (toe < 0) {
      return core::InvalidArgument(fmt::format("{}: the {} ankle '{}' has no toe joint below it",
                                               name, side,
                                               bvh.joints[static_cast<size_t>(ankle)].name));
    }
    const std::string& ankle_name = bvh.joints[static_cast<size_t>(ankle)].name;
    const std::string& toe_name = bvh.joints[static_cast<size_t>(toe)].name;
    if (side == "left") {
      names.left_ankle = ankle_name;
      names.left_toe = toe_name;
    } else {
      names.right_ankle = ankle_name;
      names.right_toe = toe_name;
    }
  }
  return names;
}

float DetectUnitScale(const BvhClip& bvh, const ClipJointNames& joints) {
  float units = 0.0f;
  int legs = 0;
  for (const std::string* ankle_name : {&joints.left_ankle, &joints.right_ankle}) {
    const int ankle = bvh.FindJoint(*ankle_name);
    if (ankle < 0) continue;
    const BvhJoint& a = bvh.joints[static_cast<size_t>(ankle)];
    if (a.parent < 0) continue;
    const BvhJoint& knee = bvh.joints[static_cast<size_t>(a.parent)];
    units += glm::length(a.offset) + glm::length(knee.offset);
    ++legs;
  }
  if (legs == 0 || !(units > 0.0f)) return 1.0f;
  units /= static_cast<float>(legs);
  constexpr float kHumanLeg_m = 0.85f;
  float best = 1.0f, best_error = std::numeric_limits<float>::infinity();
  for (const float scale : {1.0f, 0.01f, 0.0254f, 0.001f, 0.056444f}) {
    const float error = std::abs(std::log(units * scale / kHumanLeg_m));
    if (error < best_error) {
      best_error = error;
      best = scale;
    }
  }
  return best;
}

bool FirstFrameIsInsertedPose(const BvhClip& bvh, const ClipJointNames& joints, float unit_scale) {
  if (bvh.frame_count < 2) return false;
  const auto integral_rotations = [&](size_t frame) {
    const float* values = bvh.FrameValues(frame);
    for (const BvhJoint& j : bvh.joints) {
      for (size_t c = 0; c < j.channels.size(); ++c) {
        const BvhChannel ch = j.channels[c];
        if (ch == BvhChannel::kXposition || ch == BvhChannel::kYposition ||
            ch == BvhChannel::kZposition) {
          continue;
        }
        const float v = values[j.first_channel + c];
        if (v != std::round(v)) return false;
      }
    }
    return true;
  };
  if (integral_rotations(0) && !integral_rotations(1)) return true;
  BvhPose p0, p1;
  ComputePose(bvh, 0, unit_scale, &p0);
  ComputePose(bvh, 1, unit_scale, &p1);
  for (const std::string* n : {&joints.left_ankle, &joints.right_ankle}) {
    const int j = bvh.FindJoint(*n);
    if (j >= 0 && glm::distance(p0.positions_m[static_cast<size_t>(j)],
                                p1.positions_m[static_cast<size_t>(j)]) > 0.2f) {
      return true;
    }
  }
  return false;
}

}  // namespace footfall::replay
