#include "server/service/session.h"

#include <fmt/format.h>

namespace footfall::service {

Session::Session(const core::SolverSettings& defaults, const Limits& limits)
    : sticky_(defaults), limits_(limits) {}

core::Status Session::Prepare(const pb::PoseFrame& frame) {
  core::Status status = DecodeFrame(frame, sticky_, limits_, &frame_);
  if (!status.ok()) return status;
  sticky_ = frame_.settings;
  const auto now = std::chrono::steady_clock::now();
  states_.resize(frame_.characters.size());
  for (size_t i = 0; i < frame_.characters.size(); ++i) {
    DecodedCharacter& c = frame_.characters[i];
    Entry& entry = characters_[c.input.character_id];
    if (entry.last_seen == now) {
      // Two characters of this frame share an id: they would share (and race on) one state.
      if (c.error.empty()) {
        c.error = fmt::format("characters[{}].character_id {} repeats an earlier character", i,
                              c.input.character_id);
      }
      states_[i] = nullptr;
      continue;
    }
    entry.last_seen = now;
    states_[i] = &entry.state;
  }
  ForgetIdle(now);
  return core::Status::Ok();
}

void Session::ForgetIdle(std::chrono::steady_clock::time_point now) {
  const auto idle = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(limits_.character_idle_s));
  if (now - last_sweep_ < idle / 4) return;
  last_sweep_ = now;
  std::erase_if(characters_, [&](const auto& item) { return now - item.second.last_seen > idle; });
}

}  // namespace footfall::service
