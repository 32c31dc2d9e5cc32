// Level files from the asset root: the path checks that keep a request inside the root, and the
// dispatch to the OBJ and glTF loaders.
#include "server/level/level_file.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>

#include "server/level/gltf_loader.h"
#include "server/level/obj_loader.h"

namespace footfall::level {
namespace {

namespace fs = std::filesystem;

// True when `path` equals `root` or lies below it, compared component by component (so /assets2
// is not inside /assets). Both must be canonical.
bool IsWithin(const fs::path& path, const fs::path& root) {
  auto p = path.begin();
  for (auto r = root.begin(); r != root.end(); ++r, ++p) {
    if (r->empty()) continue;  // a trailing separator
    if (p == path.end() || *p != *r) return false;
  }
  return true;
}

// For a path that does not exist: true when one of its components is a dangling symlink whose
// target would lie outside `root` (refused, rather than reported as merely absent).
bool HasDanglingLinkOutside(const fs::path& root, const fs::path& relative) {
  fs::path prefix = root;
  for (const fs::path& component : relative) {
    prefix /= component;
    std::error_code ec;
    const fs::file_status link = fs::symlink_status(prefix, ec);
    if (ec || !fs::exists(link)) return false;
    if (!fs::is_symlink(link)) continue;
    fs::path target = fs::read_symlink(prefix, ec);
    if (ec) return false;
    if (target.is_relative()) target = prefix.parent_path() / target;
    const fs::path resolved = fs::weakly_canonical(target, ec);
    return ec || !IsWithin(resolved, root);
  }
  return false;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// The whole file as text (ReadFileBytes into a string).
core::StatusOr<std::string> ReadText(const fs::path& path, const std::string& display_name,
                                     uint64_t max_bytes) {
  std::string text;
  if (core::Status s = ReadFileBytes(path, display_name, max_bytes, &text); !s.ok()) return s;
  return text;
}

}  // namespace

core::StatusOr<std::filesystem::path> ResolveAssetPath(const std::filesystem::path& asset_root,
                                                       const std::string& relative) {
  if (relative.empty()) return core::PermissionDenied("an empty path is not a level file");
  const fs::path requested(relative);
  if (requested.is_absolute() || requested.has_root_name() || requested.has_root_directory()) {
    return core::PermissionDenied("'" + relative + "': absolute paths are not allowed");
  }
  const fs::path normal = requested.lexically_normal();
  if (!normal.empty() && *normal.begin() == "..") {
    return core::PermissionDenied("'" + relative + "' leaves the asset root");
  }
  std::error_code ec;
  const fs::path root = fs::canonical(asset_root, ec);
  if (ec) {
    return core::NotFound("asset root '" + asset_root.string() + "': " + ec.message());
  }
  // weakly_canonical resolves every symlink on the way, so a link anywhere in the path that
  // points out of the root is caught here.
  const fs::path resolved = fs::weakly_canonical(root / normal, ec);
  if (ec) return core::NotFound("'" + relative + "': " + ec.message());
  if (!IsWithin(resolved, root)) {
    return core::PermissionDenied("'" + relative + "' resolves outside the asset root");
  }
  if (!fs::exists(resolved, ec)) {
    if (HasDanglingLinkOutside(root, normal)) {
      return core::PermissionDenied("'" + relative + "' links outside the asset root");
    }
    return core::NotFound("'" + relative + "' does not exist under the asset root");
  }
  if (!fs::is_regular_file(resolved, ec)) {
    return core::InvalidArgument("'" + relative + "' is not a regular file");
  }
  return resolved;
}

core::StatusOr<MeshData> LoadLevelFile(const std::filesystem::path& path,
                                       const std::string& display_name, const LoadLimits& limits) {
  const std::string extension = Lower(path.extension().string());
  if (extension == ".obj") {
    auto text = ReadText(path, display_name, limits.max_file_bytes);
    if (!text.ok()) return text.status();
    return ParseObj(*text, display_name, limits);
  }
  if (extension == ".gltf" || extension == ".glb") return LoadGltf(path, display_name, limits);
  return core::InvalidArgument(display_name + ": unknown level file extension '" +
                               path.extension().string() + "' (expected .obj, .gltf or .glb)");
}

}  // namespace footfall::level
