#include "server/service/frame_solver.h"

#include <algorithm>

namespace footfall::service {

void SolveCharacters(const core::GroundQuery& ground, std::span<core::CharacterState* const> states,
                     size_t begin, size_t end, DecodedFrame* frame) {
  for (size_t i = begin; i < end; ++i) {
    const DecodedCharacter& c = frame->characters[i];
    if (!c.error.empty()) continue;
    const core::SolverSettings& settings =
        c.settings_index < 0 ? frame->settings : frame->overrides[c.settings_index];
    core::CharacterState* state = states.empty() ? nullptr : states[i];
    core::SolveCharacter(ground, settings, c.input, state, &frame->outputs[i]);
  }
}

bool FrameSolver::Solve(const core::GroundQuery& ground,
                        std::span<core::CharacterState* const> states, DecodedFrame* frame,
                        std::function<void()> done) const {
  const size_t feet = frame->feet.size();
  const size_t characters = frame->characters.size();
  if (pool == nullptr || feet <= inline_max_feet || characters < 2) {
    SolveCharacters(ground, states, 0, characters, frame);
    done();
    return true;
  }
  const size_t chunks =
      std::clamp<size_t>(feet / std::max<size_t>(feet_per_chunk, 1), 1, pool->size() * 8);
  pool->ParallelFor(
      characters, chunks,
      [&ground, states, frame](size_t begin, size_t end) {
        SolveCharacters(ground, states, begin, end, frame);
      },
      std::move(done));
  return false;
}

}  // namespace footfall::service
