// Loading a level file from the asset root: path checks, format by extension, limits.
#pragma once

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>

#include "server/core/status.h"
#include "server/level/mesh_data.h"

namespace footfall::level {

struct LoadLimits {
  uint64_t max_file_bytes = 1ull << 30;  // [Limit: > 0] bytes; larger files RESOURCE_EXHAUSTED
  uint64_t max_triangles = 50'000'000;   // [Limit: > 0]; more: RESOURCE_EXHAUSTED
};

// Checks a file's bytes as they arrive, so a file that is not what its name says is refused
// from its first bytes instead of after reading all of it. `read` is everything read so far, of
// which [block_begin, read.size()) is new; `file_bytes` is the file's size. The first call sees at
// least the first kReadHeadBytes of the file (or all of it when shorter). A non-ok status stops
// the read and is returned as is.
using ReadCheck =
    std::function<core::Status(std::string_view read, size_t block_begin, uint64_t file_bytes)>;

inline constexpr size_t kReadHeadBytes = 64 * 1024;         // the first block: enough to sniff
inline constexpr size_t kReadBlockBytes = 4 * 1024 * 1024;  // later blocks

// "(refused after reading its first N of M bytes)": appended to a ReadCheck's refusal.
std::string RefusedAfter(size_t read_bytes, uint64_t file_bytes);

// Reads all of `path` into `out` (std::string or a byte vector), in blocks, calling `check` (when
// given) on every block before reading the next. NOT_FOUND when absent, INVALID_ARGUMENT when not
// a regular file, unreadable, or its native path holds a NUL; RESOURCE_EXHAUSTED over
// `max_bytes`; every message starts with `display_name` (which the caller has quoted, QuoteInput).
// Memory grows with what has been read, never ahead of it beyond the file's real size.
// Shared by the OBJ text path and the glTF loader.
template <typename Bytes>
core::Status ReadFileBytes(const std::filesystem::path& path, const std::string& display_name,
                           uint64_t max_bytes, Bytes* out, const ReadCheck& check = {}) {
  if (path.native().find('\0') != std::string::npos) {
    return core::InvalidArgument(display_name + ": the path holds a NUL byte");
  }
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
  out->clear();
  out->reserve(static_cast<size_t>(size));  // address space only; pages come as bytes arrive
  size_t read = 0;
  while (read < size) {
    const size_t block =
        std::min<uint64_t>(read == 0 ? kReadHeadBytes : kReadBlockBytes, size - read);
    out->resize(read + block);
    const size_t got = std::fread(out->data() + read, 1, block, file.get());
    if (std::ferror(file.get())) {
      return core::InvalidArgument(display_name + ": read error: " + std::strerror(errno));
    }
    const size_t block_begin = read;
    read += got;
    out->resize(read);
    if (check) {
      const std::string_view so_far(reinterpret_cast<const char*>(out->data()), read);
      if (core::Status s = check(so_far, block_begin, size); !s.ok()) return s;
    }
    if (got < block) break;  // the file shrank while being read
  }
  return core::Status::Ok();
}

// Resolves `relative` under `asset_root`. INVALID_ARGUMENT when it holds a NUL byte (a C API
// would cut it there and open the prefix); PERMISSION_DENIED for an absolute path, a `..` that
// leaves the root, or a symlink whose target lies outside it; NOT_FOUND when the file is absent.
core::StatusOr<std::filesystem::path> ResolveAssetPath(const std::filesystem::path& asset_root,
                                                       const std::string& relative);

// Loads .obj, .gltf or .glb (by extension, case-insensitive). Every error message starts with
// `display_name` and names the line (OBJ) or the accessor / buffer (glTF).
core::StatusOr<MeshData> LoadLevelFile(const std::filesystem::path& path,
                                       const std::string& display_name, const LoadLimits& limits);

}  // namespace footfall::level
