// Conventions shared by every ring of footfall. The same text is in README.md and in the header
// comment of every proto file: keep the three in agreement.
//
//   * Right-handed, +Y up (glTF's frame). Forward of a foot is its local +Z, up its local +Y.
//   * Meters, seconds, meters per second. Degrees only in settings (`_deg`), radians inside core.
//   * Quaternions unit length, Hamilton, stored as glm::quat. Build them by component name:
//     glm::quat's constructor takes (w, x, y, z) while it stores x, y, z, w; never memcpy one.
//   * World space unless a name says `_local`.
#pragma once

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

namespace footfall::core {

// World up, unit.
inline constexpr glm::vec3 kUp{0.0f, 1.0f, 0.0f};
// A foot's forward in its own (local) frame.
inline constexpr glm::vec3 kFootForwardLocal{0.0f, 0.0f, 1.0f};
// A foot's up, out of the sole, in its own (local) frame.
inline constexpr glm::vec3 kFootUpLocal{0.0f, 1.0f, 0.0f};
// A foot's local lateral axis (+Y x +Z): a positive turn about it pitches the toes down.
inline constexpr glm::vec3 kFootLateralLocal{1.0f, 0.0f, 0.0f};

// Builds a quaternion from named components (the only way core code should make one from data).
inline glm::quat QuatFromXyzw(float x, float y, float z, float w) { return glm::quat(w, x, y, z); }

}  // namespace footfall::core
