#include "server/core/continuity.h"

#include <glm/geometric.hpp>

namespace footfall::core {

Continuity CheckContinuity(const CharacterState& state, const CharacterInput& input) {
  Continuity c;
  if (!state.initialized) return c;
  const double elapsed = input.time_s - state.last_time_s;
  if (elapsed == 0.0) return c;  // a resend: no history this frame, state kept
  if (!(elapsed > 0.0) || elapsed > kMaxFrameGap_s) {
    c.reset = true;
    return c;
  }
  const float dt = static_cast<float>(elapsed);
  const float reach_m = kMaxJointSpeed_mps * dt + kJumpMargin_m;
  const float reach2 = reach_m * reach_m;
  const auto jumped = [reach2](const glm::vec3& a, const glm::vec3& b) {
    const glm::vec3 d = a - b;
    return !(glm::dot(d, d) <= reach2);  // NaN counts as a jump
  };
  if (jumped(input.root_position, state.last_root_position)) {
    c.reset = true;
    return c;
  }
  for (size_t i = 0; i < input.feet.size() && i < state.feet.size(); ++i) {
    const FootState& fs = state.feet[i];
    if (fs.initialized && jumped(input.feet[i].ankle_position, fs.previous_ankle)) {
      c.reset = true;
      return c;
    }
  }
  c.continuous = true;
  c.dt_s = dt;
  return c;
}

void ResetCharacterState(size_t foot_count, CharacterState* state) {
  state->feet.assign(foot_count, FootState{});
  state->initialized = false;
  state->pelvis_offset = glm::vec3(0.0f);
  state->pelvis_velocity_mps = glm::vec3(0.0f);
  state->pelvis_goal_m = 0.0f;
}

}  // namespace footfall::core
