#include "server/level/level_store.h"

#include <algorithm>
#include <utility>

#include "server/level/quote_input.h"

namespace footfall::level {

namespace {

constexpr uint32_t kMaxLayer = 31;

core::Status CheckLayers(const MeshData& mesh, const std::vector<LayerRule>& rules,
                         const std::string& source_name) {
  for (size_t i = 0; i < rules.size(); ++i) {
    if (rules[i].layer > kMaxLayer) {
      return core::InvalidArgument(source_name + ": layer rule " + std::to_string(i) + " ('" +
                                   QuoteInput(rules[i].pattern) + "') layer " +
                                   std::to_string(rules[i].layer) + " is beyond 31");
    }
  }
  for (size_t i = 0; i < mesh.groups.size(); ++i) {
    const int32_t layer = mesh.groups[i].explicit_layer;
    if (layer > static_cast<int32_t>(kMaxLayer)) {
      return core::InvalidArgument(source_name + ": group " + std::to_string(i) + " layer " +
                                   std::to_string(layer) + " is beyond 31");
    }
  }
  return core::Status::Ok();
}

}  // namespace

LevelStore::LevelStore(const EmbreeDevice& device, size_t max_levels, uint64_t max_total_bytes)
    : device_(device), max_levels_(max_levels), max_total_bytes_(max_total_bytes) {}

std::shared_ptr<const Level> LevelStore::Get(std::string_view level_id) const {
  std::shared_lock lock(map_mutex_);
  auto it = levels_.find(level_id);
  return it != levels_.end() ? it->second : nullptr;
}

core::StatusOr<LevelInfo> LevelStore::Commit(const std::string& level_id, const MeshData& mesh,
                                             const std::vector<LayerRule>& rules,
                                             const std::string& source_name, double parse_ms,
                                             const std::function<core::Status()>& before_swap) {
  if (level_id.empty()) return core::InvalidArgument(source_name + ": empty level id");
  if (core::Status status = CheckLayers(mesh, rules, source_name); !status.ok()) return status;

  std::lock_guard commit_lock(commit_mutex_);
  // Only commits add levels and they hold commit_mutex_, so the count cannot grow before the swap.
  const auto at_limit = [&] {
    std::shared_lock lock(map_mutex_);
    return !levels_.contains(level_id) && levels_.size() >= max_levels_;
  };
  if (at_limit()) {
    return core::ResourceExhausted(source_name + ": " + std::to_string(max_levels_) +
                                   " levels are loaded, the limit; unload one first");
  }
  const auto remembered = last_version_.find(level_id);
  const uint64_t version =
      (remembered != last_version_.end() ? remembered->second : version_floor_) + 1;
  core::StatusOr<std::shared_ptr<const Level>> built = Level::Build(
      device_, mesh, AssignLayers(mesh, rules), level_id, version, source_name, parse_ms);
  if (!built.ok()) return built.status();

  std::shared_ptr<const Level> level = std::move(built).value();
  // The size is known only once built. Only commits add memory and they hold commit_mutex_, so
  // the sum cannot grow before the swap (an Unload meanwhile only lowers it).
  const uint64_t others_bytes = [&] {
    std::shared_lock lock(map_mutex_);
    uint64_t sum = 0;
    for (const auto& [id, held] : levels_) {
      if (id != level_id) sum += held->info().memory_bytes;
    }
    return sum;
  }();
  const uint64_t new_bytes = level->info().memory_bytes;
  if (new_bytes > max_total_bytes_ || others_bytes > max_total_bytes_ - new_bytes) {
    // The new scene is freed here; the previous version, if any, stays served.
    return core::ResourceExhausted(
        source_name + ": max_level_bytes " + std::to_string(max_total_bytes_) +
        " would be exceeded: this level needs " + std::to_string(new_bytes) +
        " bytes and the other levels hold " + std::to_string(others_bytes) + " bytes");
  }
  if (before_swap) {
    // Abandoned: the new scene is freed here and the version number is not used up.
    if (core::Status status = before_swap(); !status.ok()) return status;
  }
  LevelInfo info = level->info();
  {
    std::unique_lock lock(map_mutex_);
    levels_[level_id].swap(level);  // `level` now holds the previous version, if any
  }
  last_version_[level_id] = version;
  ForgetUnloaded();
  level.reset();  // outside the map lock: freeing a large scene takes a while
  return info;
}

void LevelStore::ForgetUnloaded() {
  if (last_version_.size() <= 2 * max_levels_ + 16) return;
  // Only commits add levels and they hold commit_mutex_; an Unload meanwhile only makes an id
  // forgettable a commit later.
  std::shared_lock lock(map_mutex_);
  for (auto it = last_version_.begin(); it != last_version_.end();) {
    if (levels_.contains(it->first)) {
      ++it;
    } else {
      version_floor_ = std::max(version_floor_, it->second);
      it = last_version_.erase(it);
    }
  }
}

size_t LevelStore::remembered_ids() const {
  std::lock_guard lock(commit_mutex_);
  return last_version_.size();
}

bool LevelStore::Unload(std::string_view level_id) {
  std::shared_ptr<const Level> unloaded;
  {
    std::unique_lock lock(map_mutex_);
    auto it = levels_.find(level_id);
    if (it == levels_.end()) return false;
    unloaded = std::move(it->second);
    levels_.erase(it);
  }
  return true;  // `unloaded` is released here, outside the lock
}

std::vector<LevelInfo> LevelStore::List() const {
  std::vector<LevelInfo> infos;
  {
    std::shared_lock lock(map_mutex_);
    infos.reserve(levels_.size());
    for (const auto& [id, level] : levels_) infos.push_back(level->info());
  }
  std::sort(infos.begin(), infos.end(),
            [](const LevelInfo& a, const LevelInfo& b) { return a.level_id < b.level_id; });
  return infos;
}

}  // namespace footfall::level
