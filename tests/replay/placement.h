// Placing a clip on a level: a start point and a heading, and a character controller that makes
// the root follow the ground under the body layers, the way an engine's kinematic controller
// would. The clip's horizontal motion is kept (root motion); only its height changes.
//
//   world(p) = start + Yaw * (p - hips_0) horizontally, and  y_world = y_clip - floor + root_y
//
// where hips_0 is the clip's first hips position, Yaw turns the clip's travel direction (first to
// last hips position, horizontal) onto the heading (cos H, 0, sin H) (H = 0: +X, 90: +Z), and
// root_y is the controller's capsule bottom at that frame. On flat ground at the height of the
// clip's floor the animated feet therefore stand exactly where they stood in the capture.
//
// Controllers (the capsule's axis is at the hips' horizontal position):
//   kCapsule   the capsule's rounded bottom (a sphere of capsule_radius_m) resting on the ground:
//              the ground is sampled by rays over the capsule's disc (every kProbeSpacing_m along
//              and across the travel direction) and the bottom rests at
//                  max_i ( hit_i.y - (r - sqrt(r^2 - d_i^2)) )        d_i: ray i's distance to the
//                  axis
//              so it glides over slopes, bumps and a ramp (fake stairs: the body sees the ramp).
//   kStepRule  the seed's controller (II-C) on step stairs: the capsule stands on the highest
//   ground
//              under its flat contact disc (radius capsule_radius_m / 2); a rise of the support
//              between step_min_height_m and step_max_height_m is a step and is taken at once (the
//              seed moves the character onto the contact point), a smaller one is followed.
// Both: a rise above step_max_height_m in one frame is a wall: the root keeps its height (counted
// as blocked); a drop of at most step_min_height_m is followed (ground snapping, the seed's yo-yo
// guard); a larger drop is a fall under gravity until the root lands.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <vector>

#include "server/core/ground_query.h"
#include "tests/replay/clip.h"

namespace footfall::replay {

enum class Controller : uint8_t { kCapsule, kStepRule };

inline constexpr float kProbeSpacing_m = 0.05f;  // along the heading; across: twice that
inline constexpr float kGravity_mps2 = 9.81f;

struct PlacementOptions {
  glm::vec3 start_m{0.0f};   // world: the hips' first horizontal position (x, z); the first ground
                             // probe starts kFirstProbeAbove_m above start_m.y
  float heading_deg = 0.0f;  // travel direction (cos H, 0, sin H), degrees
  Controller controller = Controller::kCapsule;
  uint32_t body_layer_mask = core::kAllLayers;
  float capsule_radius_m = 0.3f;    // (0, 2]
  float step_min_height_m = 0.05f;  // the seed's yo-yo guard
  float step_max_height_m = 0.45f;  // higher rises are walls
};

inline constexpr float kFirstProbeAbove_m = 2.0f;

// One frame of a placed clip, world space.
struct PlacedFrame {
  double time_s = 0.0;                     // seconds from the first frame
  glm::vec3 root_m{0.0f};                  // capsule bottom center, world, meters
  glm::quat root_rotation{1.0f, 0, 0, 0};  // yaw only: the hips' flattened forward
  glm::vec3 root_velocity_mps{0.0f};       // central difference of root_m, m/s
  glm::vec3 hips_m{0.0f};                  // animated hips, world, meters
  std::array<ClipFootPose, kFeet> feet;    // animated legs, world (rotation: canonical foot)
  bool grounded = true;                    // false while falling or over no ground
};

struct PlacedWalk {
  std::vector<PlacedFrame> frames;
  glm::quat yaw{1.0f, 0, 0, 0};   // clip frame -> world rotation
  glm::vec3 heading{1.0f, 0, 0};  // unit, horizontal: the travel direction in the world
  glm::vec3 clip_origin_m{0.0f};  // the clip's first hips position (y = 0), clip frame
  glm::vec3 start_m{0.0f};        // where it lands (y = 0), world
  float length_m = 0.0f;          // horizontal distance first -> last hips position
  size_t blocked_frames = 0;      // frames where a wall (rise > step_max) held the root
  size_t airborne_frames = 0;     // frames falling
  size_t ungrounded_frames = 0;   // frames with no ground under the capsule at all
};

PlacedWalk PlaceClip(const FootClip& clip, const core::GroundQuery& level,
                     const PlacementOptions& options);

// Only the clip -> world transform of PlaceClip (yaw, heading, origin, start, length; no frames).
PlacedWalk ClipTransform(const FootClip& clip, const PlacementOptions& options);

// A clip-frame point in the world at root height `root_y_m` (the formula above).
glm::vec3 ClipToWorld(const PlacedWalk& walk, const FootClip& clip, const glm::vec3& p_m,
                      float root_y_m);

}  // namespace footfall::replay
