// Loading a level file from the asset root: path checks, format by extension, limits.
#pragma once

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>

#include "server/core/status.h"
#include "server/level/mesh_data.h"

namespace footfall::level {

struct LoadLimits {
  uint64_t max_file_bytes = 1ull << 30;  // [Limit: > 0] bytes; larger files RESOURCE_EXHAUSTED
  uint64_t max_triangles = 50'000'000;   // [Limit: > 0]; more: RESOURCE_EXHAUSTED
};

// Reads all of `path` into `out` (std::string or a byte vector). NOT_FOUND when absent,
// INVALID_ARGUMENT when not a regular file or unreadable, RESOURCE_EXHAUSTED over `max_bytes`;
// every message starts with `display_name`. Shared by the OBJ text path and the glTF loader.
template <typename Bytes>
core::Status ReadFileBytes(const std::filesystem::path& path, const std::string& display_name,
                           uint64_t max_bytes, Bytes* out) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status))
    return core::NotFound(display_name + ": file not found");
  if (!std::filesystem::is_regular_file(status)) {
    return core::InvalidArgument(display_name + ": not a regular file");
  }
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return core::InvalidArgument(display_name + ": cannot read its size: " + ec.message());
  if (size > max_bytes) {
    return core::ResourceExhausted(display_name + ": " + std::to_string(size) +
                                   " bytes is over the limit of " + std::to_string(max_bytes) +
                                   " bytes");
  }
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"),
                                                       &std::fclose);
  if (!file) {
    return core::InvalidArgument(display_name + ": cannot open: " + std::strerror(errno));
  }
  out->resize(static_cast<size_t>(size));
  const size_t read = size == 0 ? 0 : std::fread(out->data(), 1, out->size(), file.get());
  if (std::ferror(file.get())) {
    return core::InvalidArgument(display_name + ": read error: " + std::strerror(errno));
  }
  out->resize(read);
  return core::Status::Ok();
}

// Resolves `relative` under `asset_root`. PERMISSION_DENIED for an absolute path, a `..` that
// leaves the root, or a symlink whose target lies outside it; NOT_FOUND when the file is absent.
core::StatusOr<std::filesystem::path> ResolveAssetPath(const std::filesystem::path& asset_root,
                                                       const std::string& relative);

// Loads .obj, .gltf or .glb (by extension, case-insensitive). Every error message starts with
// `display_name` and names the line (OBJ) or the accessor / buffer (glTF).
core::StatusOr<MeshData> LoadLevelFile(const std::filesystem::path& path,
                                       const std::string& display_name, const LoadLimits& limits);

}  // namespace footfall::level
