// LevelStore: level id -> std::shared_ptr<const Level>. A replace builds the new Level first and
// then swaps the pointer, so queries never block on a build and never see half a level; frames
// holding the old pointer finish on the old version. Thread-safe.
#pragma once

#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "server/core/status.h"
#include "server/level/embree_device.h"
#include "server/level/level.h"
#include "server/level/mesh_data.h"

namespace footfall::level {

class LevelStore {
 public:
  // `device` must outlive the store.
  explicit LevelStore(const EmbreeDevice& device, size_t max_levels = 64);

  // nullptr when unknown. O(1), never blocks on a build.
  std::shared_ptr<const Level> Get(std::string_view level_id) const;

  // Builds `mesh` with `rules` and makes it the level `level_id` (version = previous + 1, or 1).
  // On error nothing changes: the previous version, if any, stays served. Builds are serialized.
  core::StatusOr<LevelInfo> Commit(const std::string& level_id, const MeshData& mesh,
                                   const std::vector<LayerRule>& rules,
                                   const std::string& source_name, double parse_ms = 0.0);

  // false when unknown. Frames still holding the level finish on it; memory is freed after.
  bool Unload(std::string_view level_id);

  std::vector<LevelInfo> List() const;

 private:
  const EmbreeDevice& device_;
  size_t max_levels_;
  std::mutex commit_mutex_;  // serializes builds and version assignment
  mutable std::shared_mutex map_mutex_;
  std::unordered_map<std::string, std::shared_ptr<const Level>> levels_;
  std::unordered_map<std::string, uint64_t> last_version_;  // survives Unload
};

}  // namespace footfall::level
