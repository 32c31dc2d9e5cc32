// Loading a level file from the asset root: path checks, format by extension, limits.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "server/core/status.h"
#include "server/level/mesh_data.h"

namespace footfall::level {

struct LoadLimits {
  uint64_t max_file_bytes = 1ull << 30;  // [Limit: > 0] bytes; larger files RESOURCE_EXHAUSTED
  uint64_t max_triangles = 50'000'000;   // [Limit: > 0]; more: RESOURCE_EXHAUSTED
};

// Resolves `relative` under `asset_root`. PERMISSION_DENIED for an absolute path, a `..` that
// leaves the root, or a symlink whose target lies outside it; NOT_FOUND when the file is absent.
core::StatusOr<std::filesystem::path> ResolveAssetPath(const std::filesystem::path& asset_root,
                                                       const std::string& relative);

// Loads .obj, .gltf or .glb (by extension, case-insensitive). Every error message starts with
// `display_name` and names the line (OBJ) or the accessor / buffer (glTF).
core::StatusOr<MeshData> LoadLevelFile(const std::filesystem::path& path,
                                       const std::string& display_name, const LoadLimits& limits);

}  // namespace footfall::level
