#include "server/service/session.h"

#include <fmt/format.h>

#include <cmath>

#include "server/level/quote_input.h"

namespace footfall::service {

Session::Session(const core::SolverSettings& defaults, const Limits& limits)
    : sticky_(defaults), limits_(limits) {}

namespace {

// The angular velocity that turns `from` into `to` in dt_s seconds, world, rad/s.
glm::vec3 AngularVelocity(const glm::quat& from, const glm::quat& to, double dt_s) {
  glm::quat d = to * glm::conjugate(from);
  if (d.w < 0.0f) d = -d;  // the short way round
  const float s = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  if (s < 1e-9f) return glm::vec3(2.0f * d.x, 2.0f * d.y, 2.0f * d.z) / static_cast<float>(dt_s);
  const float angle = 2.0f * std::atan2(s, d.w);
  return glm::vec3(d.x, d.y, d.z) / s * (angle / static_cast<float>(dt_s));
}

}  // namespace

core::Status Session::CheckParts(const level::Level& level) const {
  for (size_t i = 0; i < frame_.parts.size(); ++i) {
    if (level.PartIndex(frame_.parts[i].part_id) < 0) {
      return core::InvalidArgument(fmt::format("parts[{}].part_id {} is not a part of level '{}'",
                                               i, frame_.parts[i].part_id,
                                               level::QuoteInput(level.info().level_id)));
    }
  }
  return core::Status::Ok();
}

void Session::UpdateParts(const std::shared_ptr<const level::Level>& level, double time_s) {
  level_ = level;
  if (!level->has_parts()) return;  // parts_ kept: a later version may have them again
  std::vector<core::PartMotion> changed;
  changed.reserve(frame_.parts.size());
  for (size_t i = 0; i < frame_.parts.size(); ++i) {
    core::PartMotion m = frame_.parts[i];
    const auto previous = parts_.find(m.part_id);
    const bool derive = previous != parts_.end() && time_s > previous->second.time_s;
    const double dt_s = derive ? time_s - previous->second.time_s : 0.0;
    if ((frame_.parts_velocity_given[i] & 1) == 0 && derive) {
      m.velocity_mps = (m.position - previous->second.motion.position) / static_cast<float>(dt_s);
    }
    if ((frame_.parts_velocity_given[i] & 2) == 0 && derive) {
      m.angular_velocity_rps = AngularVelocity(previous->second.motion.rotation, m.rotation, dt_s);
    }
    parts_[m.part_id] = PartEntry{m, time_s};
    changed.push_back(m);
  }
  if (posed_ == nullptr || posed_->level() != level) {
    // A new level or version: keep the transforms of the parts it still has.
    std::erase_if(parts_, [&](const auto& item) { return level->PartIndex(item.first) < 0; });
    posed_ = std::make_unique<level::PosedLevel>(level);
    changed.clear();
    for (const auto& [id, entry] : parts_) changed.push_back(entry.motion);
  }
  // Ids were checked (CheckParts) and values validated (DecodeFrame): this cannot fail.
  (void)posed_->SetParts(changed, "parts");
}

const core::GroundQuery& Session::ground() const {
  if (posed_ != nullptr && posed_->level() == level_) return *posed_;
  return *level_;
}

const core::PartMotion* Session::part(uint32_t part_id) const {
  const auto found = parts_.find(part_id);
  return found == parts_.end() ? nullptr : &found->second.motion;
}

core::Status Session::Prepare(const pb::PoseFrame& frame,
                              const std::shared_ptr<const level::Level>& level) {
  core::Status status = DecodeFrame(frame, sticky_, limits_, &frame_);
  if (!status.ok()) return status;
  if (status = CheckParts(*level); !status.ok()) return status;
  sticky_ = frame_.settings;
  UpdateParts(level, frame.time_s());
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
