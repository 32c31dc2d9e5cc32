// LevelStore: level id -> std::shared_ptr<const Level>. A replace builds the new Level first and
// then swaps the pointer, so queries never block on a build and never see half a level; frames
// holding the old pointer finish on the old version. Thread-safe.
#pragma once

#include <cstdint>
#include <functional>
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
  // `device` must outlive the store. `max_total_bytes` bounds LevelInfo.memory_bytes summed over
  // every level held (bytes).
  explicit LevelStore(const EmbreeDevice& device, size_t max_levels = 64,
                      uint64_t max_total_bytes = UINT64_MAX);

  // nullptr when unknown. O(1), never blocks on a build.
  std::shared_ptr<const Level> Get(std::string_view level_id) const;

  // Builds `mesh` with `rules` and makes it the level `level_id` (version = previous + 1, or 1;
  // versions keep counting across an Unload: an id is never served the same version twice, see
  // remembered_ids). On error nothing changes: the previous version,
  // if any, stays served. Builds are serialized; Get, List and Unload never wait for one.
  // Errors: INVALID_ARGUMENT for an empty id, a rule or explicit group layer above 31, or a mesh
  // Level::Build refuses (the message names `source_name`); RESOURCE_EXHAUSTED when `level_id` is
  // new and max_levels are already loaded, or when the built level would bring the memory of all
  // levels over max_total_bytes (a replace counts the new version instead of the old one; the
  // message names max_level_bytes and its value); INTERNAL when Embree fails.
  // `before_swap`, when given, is called once the new Level is built, just before it replaces the
  // old one: a non-ok status abandons the commit (nothing changes, the version is not used up)
  // and is returned. UploadLevel uses it to drop an upload whose client went away during the
  // build. It runs under the commit lock: keep it short.
  core::StatusOr<LevelInfo> Commit(const std::string& level_id, const MeshData& mesh,
                                   const std::vector<LayerRule>& rules,
                                   const std::string& source_name, double parse_ms = 0.0,
                                   const std::function<core::Status()>& before_swap = {});

  // false when unknown. Frames still holding the level finish on it; memory is freed after.
  bool Unload(std::string_view level_id);

  // Every loaded level, sorted by id.
  std::vector<LevelInfo> List() const;

  // Ids whose last version is remembered: every loaded one, and unloaded ones until more than
  // 2 * max_levels + 16 are remembered; then the unloaded ones are forgotten (so a client that
  // loads and unloads ever new ids does not grow the store without end), and every id without a
  // remembered version (new, or forgotten) starts counting above the highest version any
  // forgotten id reached instead of at 1. Versions never repeat for an id either way.
  size_t remembered_ids() const;

 private:
  // Lets `levels_` be searched with a string_view without building a std::string.
  struct StringHash {
    using is_transparent = void;
    size_t operator()(std::string_view s) const { return std::hash<std::string_view>{}(s); }
  };

  const EmbreeDevice& device_;
  size_t max_levels_;
  uint64_t max_total_bytes_;
  // Forgets unloaded ids' versions when too many are remembered (commit_mutex_ held).
  void ForgetUnloaded();

  mutable std::mutex commit_mutex_;      // serializes builds and version assignment; guards
                                         // last_version_ and version_floor_
  mutable std::shared_mutex map_mutex_;  // guards levels_; held only to look up or swap
  std::unordered_map<std::string, std::shared_ptr<const Level>, StringHash, std::equal_to<>>
      levels_;
  std::unordered_map<std::string, uint64_t> last_version_;  // survives Unload (for a while)
  uint64_t version_floor_ = 0;  // highest version of a forgotten id: where new ids count from
};

}  // namespace footfall::level
