// Levels, poses and options the client tests build through the public API only (canonical frame
// unless a test converts them): a flat floor, a standing character with two planted feet.
#pragma once

#include <cstdint>
#include <string>

#include "footfall/client.h"
#include "footfall/types.h"

namespace footfall::testing {

// Client options for tests: patient connects (a loaded test machine may take seconds to get a
// fresh server process to accept), everything else the defaults.
inline ClientOptions TestClientOptions() {
  ClientOptions options;
  options.connect_timeout = std::chrono::milliseconds(15000);
  return options;
}

// The ankle joint above the sole, meters: the server's default foot_height_m.
inline constexpr float kAnkleHeightM = 0.08f;
// Yaw +90 degrees about +Y: a character or foot whose model forward (+Z) faces +X.
inline constexpr Quat kFacingPlusX{0.0f, 0.70710678f, 0.0f, 0.70710678f};

// A square floor at height y_m, half_size_m to each side of the origin (two triangles, seen
// from above counter-clockwise), canonical frame.
inline UploadLevelRequest FloorLevel(const std::string& id, float y_m, float half_size_m = 60.0f) {
  UploadLevelRequest request;
  request.level_id = id;
  Mesh& mesh = request.meshes.emplace_back();
  mesh.name = "floor";
  const float s = half_size_m;
  mesh.positions = {-s, y_m, -s, -s, y_m, s, s, y_m, s, s, y_m, -s};
  mesh.indices = {0, 1, 2, 0, 2, 3};
  return request;
}

// A character standing at `root` (on the ground) facing +X, feet planted 0.1 m to each side,
// ankles kAnkleHeightM above the ground (+ `ankle_lift_m`), contact weight 1.
inline CharacterPose StandingCharacter(uint64_t id, Vec3 root, float ankle_lift_m = 0.0f) {
  CharacterPose c;
  c.character_id = id;
  c.root_position = root;
  c.root_rotation = kFacingPlusX;
  for (float side : {-0.1f, 0.1f}) {
    FootPose& foot = c.feet.emplace_back();
    foot.ankle_position = {root.x, root.y + kAnkleHeightM + ankle_lift_m, root.z + side};
    foot.ankle_rotation = kFacingPlusX;
    foot.contact_weight = 1.0f;
  }
  return c;
}

// `count` standing characters in a row along +Z (0.6 m apart) on a floor at height y_m, ids
// first_id, first_id + 1, ...
inline PoseFrame CrowdFrame(const std::string& level, int count, float y_m = 0.0f,
                            uint64_t first_id = 100, float x_m = 0.0f) {
  PoseFrame frame;
  frame.level_id = level;
  for (int i = 0; i < count; ++i) {
    frame.characters.push_back(
        StandingCharacter(first_id + static_cast<uint64_t>(i), {x_m, y_m, 0.6f * i}));
  }
  return frame;
}

}  // namespace footfall::testing
