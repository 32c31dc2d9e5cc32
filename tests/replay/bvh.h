// BVH motion capture (Biovision Hierarchy, the text format of the CMU database): a small
// recursive-descent reader and forward kinematics. No maintained Debian library reads BVH and
// the grammar is tiny:
//
//   file     := "HIERARCHY" root+ "MOTION" "Frames:" N "Frame Time:" T  value{N * channels}
//   root     := "ROOT" name body
//   joint    := "JOINT" name body
//   body     := "{" "OFFSET" x y z [ "CHANNELS" n channel{n} ] ( joint | end_site )* "}"
//   end_site := "End" "Site" "{" "OFFSET" x y z "}"
//   channel  := Xposition | Yposition | Zposition | Xrotation | Yrotation | Zrotation  (any order)
//
// Keywords and channel names are case-insensitive; the values of a frame may span lines. Errors
// name the source and the line ("walk.bvh:12: expected OFFSET, found 'CHANNEL'").
//
// Forward kinematics (the convention of the CMU files and of every common exporter): a joint's
// local transform is translate(OFFSET + its position channels) * R, R the product of its
// rotation channels in the order listed (Zrotation Yrotation Xrotation: R = Rz * Ry * Rx, so Rx
// applies first to a child's offset); world = parent world * local. Angles in degrees. The
// clip's frame is whatever the file uses (Y up for CMU); positions scale by `unit_scale` to
// meters, rotations do not scale.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "server/core/status.h"

namespace footfall::replay {

enum class BvhChannel : uint8_t {
  kXposition,
  kYposition,
  kZposition,
  kXrotation,
  kYrotation,
  kZrotation
};

struct BvhJoint {
  std::string name;        // "End Site" joints are named "<parent>/End"
  int parent = -1;         // index into BvhClip::joints; -1 for a root
  glm::vec3 offset{0.0f};  // clip units, in the parent's frame
  std::vector<BvhChannel> channels;
  size_t first_channel = 0;  // index of channels[0] within one frame's values
  bool end_site = false;
};

// One parsed clip. Joints are in file order: a parent always precedes its children.
struct BvhClip {
  std::vector<BvhJoint> joints;
  size_t channel_count = 0;  // values per frame
  size_t frame_count = 0;
  double frame_time_s = 0.0;  // seconds between frames (> 0)
  std::vector<float> motion;  // frame_count * channel_count values, frame-major, as in the file

  // Index of the joint called `name` (exact, case-sensitive), or -1.
  int FindJoint(std::string_view name) const;
  // Values of one frame.
  const float* FrameValues(size_t frame) const { return motion.data() + frame * channel_count; }
};

// World transforms of every joint in one frame, in the clip's frame.
struct BvhPose {
  std::vector<glm::vec3> positions_m;  // meters (clip units * unit_scale)
  std::vector<glm::quat> rotations;    // unit; the joint's world orientation
};

// Parses BVH text. INVALID_ARGUMENT with "<source_name>:<line>: ..." on malformed input: an
// unknown keyword or channel, a missing brace, a non-number, a channel count that does not
// match, fewer motion values than Frames * channels, Frame Time <= 0, no joints.
core::StatusOr<BvhClip> ParseBvh(std::string_view text, const std::string& source_name);

// Reads and parses a file (NOT_FOUND when it cannot be opened).
core::StatusOr<BvhClip> LoadBvhFile(const std::filesystem::path& path);

// Forward kinematics of frame `frame` (< clip.frame_count) into `pose` (resized).
void ComputePose(const BvhClip& clip, size_t frame, float unit_scale, BvhPose* pose);

}  // namespace footfall::replay
