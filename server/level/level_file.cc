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
#include <string_view>
#include <system_error>

#include "server/level/gltf_loader.h"
#include "server/level/obj_loader.h"
#include "server/level/quote_input.h"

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

// The whole OBJ file as text (ReadFileBytes into a string), refused as soon as a block shows it
// is not text: the first block gets CheckObjText's sniff, every later one a search for NUL.
core::StatusOr<std::string> ReadObjText(const fs::path& path, const std::string& display_name,
                                        uint64_t max_bytes) {
  const ReadCheck check = [&](std::string_view read, size_t block_begin, uint64_t file_bytes) {
    const std::string_view block = read.substr(block_begin);
    if (block_begin > 0 && std::memchr(block.data(), '\0', block.size()) == nullptr) {
      return core::Status::Ok();
    }
    core::Status s = CheckObjText(read, display_name);
    if (s.ok()) return s;
    return core::Status(s.code(), s.message() + " " + RefusedAfter(read.size(), file_bytes));
  };
  std::string text;
  if (core::Status s = ReadFileBytes(path, display_name, max_bytes, &text, check); !s.ok()) {
    return s;
  }
  return text;
}

}  // namespace

std::string RefusedAfter(size_t read_bytes, uint64_t file_bytes) {
  return "(refused after reading its first " + std::to_string(read_bytes) + " of " +
         std::to_string(file_bytes) + " bytes)";
}

core::StatusOr<std::filesystem::path> ResolveAssetPath(const std::filesystem::path& asset_root,
                                                       const std::string& relative) {
  if (relative.empty()) return core::PermissionDenied("an empty path is not a level file");
  // Every message below quotes at most 100 characters of the path (QuoteInput).
  const std::string quoted = QuoteInput(relative);
  if (const size_t nul = relative.find('\0'); nul != std::string::npos) {
    return core::InvalidArgument("path '" + quoted + "' holds a NUL byte at offset " +
                                 std::to_string(nul));
  }
  const fs::path requested(relative);
  if (requested.is_absolute() || requested.has_root_name() || requested.has_root_directory()) {
    return core::PermissionDenied("'" + quoted + "': absolute paths are not allowed");
  }
  const fs::path normal = requested.lexically_normal();
  if (!normal.empty() && *normal.begin() == "..") {
    return core::PermissionDenied("'" + quoted + "' leaves the asset root");
  }
  std::error_code ec;
  const fs::path root = fs::canonical(asset_root, ec);
  if (ec) {
    return core::NotFound("asset root '" + QuoteInput(asset_root.string()) + "': " + ec.message());
  }
  // weakly_canonical resolves every symlink on the way, so a link anywhere in the path that
  // points out of the root is caught here.
  const fs::path resolved = fs::weakly_canonical(root / normal, ec);
  if (ec) return core::NotFound("'" + quoted + "': " + ec.message());
  if (!IsWithin(resolved, root)) {
    return core::PermissionDenied("'" + quoted + "' resolves outside the asset root");
  }
  if (!fs::exists(resolved, ec)) {
    if (HasDanglingLinkOutside(root, normal)) {
      return core::PermissionDenied("'" + quoted + "' links outside the asset root");
    }
    return core::NotFound("'" + quoted + "' does not exist under the asset root");
  }
  if (!fs::is_regular_file(resolved, ec)) {
    return core::InvalidArgument("'" + quoted + "' is not a regular file");
  }
  return resolved;
}

core::StatusOr<MeshData> LoadLevelFile(const std::filesystem::path& path,
                                       const std::string& display_name, const LoadLimits& limits) {
  const std::string extension = Lower(path.extension().string());
  if (extension == ".obj") {
    auto text = ReadObjText(path, display_name, limits.max_file_bytes);
    if (!text.ok()) return text.status();
    return ParseObj(*text, display_name, limits);
  }
  if (extension == ".gltf" || extension == ".glb") return LoadGltf(path, display_name, limits);
  return core::InvalidArgument(display_name + ": unknown level file extension '" +
                               QuoteInput(path.extension().string()) +
                               "' (expected .obj, .gltf or .glb)");
}

}  // namespace footfall::level
