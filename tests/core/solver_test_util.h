// Shared helpers for the solver tests: feet built the way an animation would hand them over,
// angles, and the sole points the tests measure.
#pragma once

#include <cmath>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <optional>
#include <vector>

#include "server/core/conventions.h"
#include "server/core/solver.h"
#include "tests/core/analytic_ground.h"

namespace footfall::testing {

inline constexpr float kPi = 3.14159265358979f;
inline constexpr float kRadPerDeg = kPi / 180.0f;

// Yaw about +Y, then pitch about the foot's +X (positive: toes down), then roll about its +Z.
inline glm::quat YawPitchRoll(float yaw_rad, float pitch_rad = 0.0f, float roll_rad = 0.0f) {
  return glm::angleAxis(yaw_rad, glm::vec3(0, 1, 0)) *
         glm::angleAxis(pitch_rad, glm::vec3(1, 0, 0)) *
         glm::angleAxis(roll_rad, glm::vec3(0, 0, 1));
}

// The test foot, rigid, in its own frame: ankle 0.08 m above the sole (foot_height_m default),
// toe base 0.13 m ahead of it and 0.03 m above the sole (toe_height_m default).
inline constexpr glm::vec3 kToeLocal{0.0f, -0.05f, 0.13f};

// A foot as the animation hands it over: ankle and rotation, the toe base where the rigid foot
// puts it, and optionally a contact curve value.
inline core::FootInput Foot(const glm::vec3& ankle, const glm::quat& rotation,
                            std::optional<float> contact = 1.0f, bool with_toe = true) {
  core::FootInput foot;
  foot.ankle_position = ankle;
  foot.ankle_rotation = rotation;
  if (with_toe) foot.toe_position = ankle + rotation * kToeLocal;
  foot.contact_weight = contact;
  return foot;
}

// A flat foot (yaw only) whose sole is `hover_m` above the ground under its ankle.
inline core::FootInput FootAbove(const AnalyticGround& ground, float x, float z, float yaw_rad,
                                 float hover_m, std::optional<float> contact = 1.0f) {
  const float ground_y = ground.HeightAt(x, z);
  return Foot({x, ground_y + 0.08f + hover_m, z}, YawPitchRoll(yaw_rad), contact);
}

inline core::CharacterInput Character(const std::vector<core::FootInput>& feet,
                                      const glm::vec3& root = glm::vec3(0.0f),
                                      const glm::vec3& velocity = glm::vec3(0.0f),
                                      double time_s = 0.0) {
  core::CharacterInput input;
  input.root_position = root;
  input.root_velocity_mps = velocity;
  input.feet = feet;
  input.time_s = time_s;
  return input;
}

inline core::CharacterOutput Solve(const core::GroundQuery& ground,
                                   const core::SolverSettings& settings,
                                   const core::CharacterInput& input,
                                   core::CharacterState* state = nullptr) {
  core::CharacterOutput out;
  core::SolveCharacter(ground, settings, input, state, &out);
  return out;
}

inline float AngleDeg(const glm::vec3& a, const glm::vec3& b) {
  const float c = glm::dot(glm::normalize(a), glm::normalize(b));
  return std::acos(std::fmin(1.0f, std::fmax(-1.0f, c))) / kRadPerDeg;
}

// Heading of a direction about +Y, degrees: atan2(x, z).
inline float HeadingDeg(const glm::vec3& v) { return std::atan2(v.x, v.z) / kRadPerDeg; }

inline float AngleDiffDeg(float a, float b) {
  float d = std::fmod(a - b, 360.0f);
  if (d > 180.0f) d -= 360.0f;
  if (d < -180.0f) d += 360.0f;
  return std::abs(d);
}

inline glm::vec3 FootUp(const core::FootOutput& foot) { return foot.ik_rotation * core::kUp; }
inline glm::vec3 FootForward(const core::FootOutput& foot) {
  return foot.ik_rotation * core::kFootForwardLocal;
}

// The sole point under the corrected ankle: ik position minus foot up * foot height.
inline glm::vec3 AnkleSole(const core::FootOutput& foot, float foot_height_m = 0.08f) {
  return foot.ik_position - FootUp(foot) * foot_height_m;
}

// The sole point under the corrected toe base (mid-foot): the rigid foot's toe carried with the
// corrected ankle, minus foot up * toe height.
inline glm::vec3 ToeSole(const core::FootOutput& foot, float toe_height_m = 0.03f) {
  return foot.ik_position + foot.ik_rotation * kToeLocal - FootUp(foot) * toe_height_m;
}

}  // namespace footfall::testing
