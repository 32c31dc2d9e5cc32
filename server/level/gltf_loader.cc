// glTF 2.0 geometry through tinygltf. tinygltf parses the JSON and loads buffers; everything it
// does not check (GLB chunk sizes before it allocates, accessor and bufferView bounds, index
// ranges, non-finite positions, node cycles) is checked here, so a malformed file is refused with
// a message naming the accessor instead of reading out of bounds.
#include "server/level/gltf_loader.h"

#include <spdlog/spdlog.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "server/level/quote_input.h"

namespace footfall::level {
namespace {

namespace fs = std::filesystem;

constexpr uint32_t kGlbMagic = 0x46546C67;      // "glTF"
constexpr uint32_t kGlbChunkJson = 0x4E4F534A;  // "JSON"
constexpr size_t kGlbHeaderBytes = 12;
constexpr size_t kGlbChunkHeaderBytes = 8;

constexpr int kModeTriangles = 4;
constexpr int kModeTriangleStrip = 5;
constexpr int kModeTriangleFan = 6;

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

uint32_t ReadLe32(const unsigned char* p) {
  return uint32_t{p[0]} | uint32_t{p[1]} << 8 | uint32_t{p[2]} << 16 | uint32_t{p[3]} << 24;
}

// True when `path` equals `dir` or lies below it, compared component by component (so /assets2
// is not inside /assets). Both must be canonical.
bool IsWithin(const fs::path& path, const fs::path& dir) {
  auto p = path.begin();
  for (auto d = dir.begin(); d != dir.end(); ++d, ++p) {
    if (d->empty()) continue;  // a trailing separator
    if (p == path.end() || *p != *d) return false;
  }
  return true;
}

// Texture files are never read: footfall needs geometry only.
bool IsImageFileName(const fs::path& path) {
  static constexpr std::array<const char*, 11> kImageExtensions = {
      ".png", ".jpg", ".jpeg", ".ktx", ".ktx2", ".webp", ".basis", ".dds", ".gif", ".bmp", ".tga"};
  const std::string ext = Lower(path.extension().string());
  return std::find(kImageExtensions.begin(), kImageExtensions.end(), ext) != kImageExtensions.end();
}

// What a glTF library message (tinygltf, its JSON parser) may quote of the file: those messages
// can carry a token of the file, which may be megabytes long.
constexpr size_t kMaxLibraryMessageChars = 300;

// The first bytes of a level file named .glb or .gltf, before the rest is read: a GLB starts with
// the magic 'glTF'; a .gltf is JSON, whose first byte after whitespace (and a UTF-8 byte order
// mark) is '{', or a GLB under a .gltf name.
core::Status CheckGltfHead(std::string_view head, bool glb_name, const std::string& name,
                           uint64_t file_bytes) {
  const bool magic = head.size() >= 4 && head.compare(0, 4, "glTF") == 0;
  if (glb_name) {
    if (magic) return core::Status::Ok();
    return core::InvalidArgument(name + ": not a GLB file (it does not start with 'glTF') " +
                                 RefusedAfter(head.size(), file_bytes));
  }
  if (magic) return core::Status::Ok();
  std::string_view rest = head;
  if (rest.substr(0, 3) == "\xEF\xBB\xBF") rest.remove_prefix(3);
  const size_t first = rest.find_first_not_of(" \t\r\n");
  if (first != std::string_view::npos && rest[first] == '{') return core::Status::Ok();
  if (first == std::string_view::npos && head.size() == file_bytes) {
    return core::InvalidArgument(name + ": not a glTF file (it is empty or only whitespace)");
  }
  std::string found = "only whitespace";
  if (first != std::string_view::npos) {
    char byte[8];
    std::snprintf(byte, sizeof byte, "0x%02x", static_cast<unsigned char>(rest[first]));
    found = std::string("byte ") + byte;
  }
  return core::InvalidArgument(name + ": not a glTF file (JSON must start with '{', found " +
                               found + ") " + RefusedAfter(head.size(), file_bytes));
}

// The 12-byte GLB header and every chunk header, against the real size, before tinygltf sees the
// bytes: a length field that claims more than the file holds is refused, never allocated.
core::Status ValidateGlb(const std::string& bytes, const std::string& name) {
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const uint64_t file_bytes = bytes.size();
  if (file_bytes < kGlbHeaderBytes) {
    return core::InvalidArgument(name + ": truncated GLB header (" + std::to_string(file_bytes) +
                                 " bytes, 12 needed)");
  }
  if (ReadLe32(data) != kGlbMagic) return core::InvalidArgument(name + ": not a GLB file");
  if (const uint32_t version = ReadLe32(data + 4); version != 2) {
    return core::InvalidArgument(name + ": GLB version " + std::to_string(version) +
                                 " is not supported (only 2)");
  }
  const uint64_t length = ReadLe32(data + 8);
  if (length > file_bytes) {
    return core::InvalidArgument(name + ": GLB header claims " + std::to_string(length) +
                                 " bytes but the file has " + std::to_string(file_bytes));
  }
  uint64_t offset = kGlbHeaderBytes;
  for (int chunk = 0; offset < length; ++chunk) {
    if (length - offset < kGlbChunkHeaderBytes) {
      return core::InvalidArgument(name + ": GLB chunk " + std::to_string(chunk) +
                                   " header is truncated at byte " + std::to_string(offset));
    }
    const uint64_t chunk_bytes = ReadLe32(data + offset);
    const uint32_t type = ReadLe32(data + offset + 4);
    if (chunk == 0 && type != kGlbChunkJson) {
      return core::InvalidArgument(name + ": GLB chunk 0 is not JSON");
    }
    if (chunk_bytes > length - offset - kGlbChunkHeaderBytes) {
      return core::InvalidArgument(name + ": GLB chunk " + std::to_string(chunk) + " claims " +
                                   std::to_string(chunk_bytes) + " bytes at byte " +
                                   std::to_string(offset) + " but the file ends at byte " +
                                   std::to_string(length));
    }
    offset += kGlbChunkHeaderBytes + chunk_bytes;
  }
  if (offset == kGlbHeaderBytes) return core::InvalidArgument(name + ": GLB has no JSON chunk");
  return core::Status::Ok();
}

// What tinygltf may read besides the level file itself: regular files inside the glTF's own
// folder (after resolving symlinks), within the size limit, and never images.
struct ExternalFiles {
  fs::path base_dir;  // canonical
  uint64_t max_file_bytes = 0;
  std::string refusal;  // why an external file was refused, for the error message
  bool over_limit = false;
};

bool ExternalFileExists(const std::string& abs_filename, void* user) {
  auto* files = static_cast<ExternalFiles*>(user);
  std::error_code ec;
  const fs::path resolved = fs::weakly_canonical(fs::path(abs_filename), ec);
  if (ec || IsImageFileName(resolved) || !fs::is_regular_file(resolved, ec)) return false;
  if (!IsWithin(resolved, files->base_dir)) {
    files->refusal = "'" + QuoteInput(abs_filename) + "' lies outside the glTF's folder";
    return false;
  }
  return true;
}

std::string ExpandNothing(const std::string& path, void*) { return path; }

bool ReadExternalFile(std::vector<unsigned char>* out, std::string* err,
                      const std::string& filepath, void* user) {
  auto* files = static_cast<ExternalFiles*>(user);
  if (!ExternalFileExists(filepath, user)) {
    *err = "refused";
    return false;
  }
  const core::Status status =
      ReadFileBytes(filepath, QuoteInput(filepath), files->max_file_bytes, out);
  if (!status.ok()) {
    files->over_limit |= status.code() == core::StatusCode::kResourceExhausted;
    files->refusal = status.message();
    *err = status.message();
    return false;
  }
  return true;
}

bool RefuseWrite(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  *err = "writing is disabled";
  return false;
}

// Images are ignored, present or not: geometry only.
bool IgnoreImage(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                 const unsigned char*, int, void*) {
  return true;
}

// tinygltf's multi-line messages as one line.
std::string OneLine(std::string text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  std::string out;
  for (char c : text) {
    if (c == '\n') {
      out += "; ";
    } else {
      out += c;
    }
  }
  return out;
}

int ComponentBytes(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    default:
      return 0;
  }
}

bool IsIndexComponent(int component_type) {
  return component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
         component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
         component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
}

uint32_t ReadIndex(const unsigned char* p, int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return p[0];
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    default: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

// Walks a parsed model into MeshData, validating every accessor it reads.
class GltfGeometry {
 public:
  GltfGeometry(const tinygltf::Model& model, const std::string& name, const LoadLimits& limits)
      : model_(model),
        name_(name),
        max_triangles_(limits.max_triangles),
        // More vertices than 3 per triangle are never useful; the bound keeps instancing of a
        // huge vertex array from exhausting memory.
        max_vertices_(
            std::min<uint64_t>(3 * limits.max_triangles, std::numeric_limits<uint32_t>::max())) {}

  core::StatusOr<MeshData> Run() {
    std::vector<int> roots;
    if (model_.defaultScene >= 0) {
      if (static_cast<size_t>(model_.defaultScene) >= model_.scenes.size()) {
        return Error("scene " + std::to_string(model_.defaultScene) + " does not exist");
      }
      if (core::Status s = WalkScene(model_.scenes[model_.defaultScene].nodes); !s.ok()) return s;
    } else if (!model_.scenes.empty()) {
      for (const tinygltf::Scene& scene : model_.scenes) {
        if (core::Status s = WalkScene(scene.nodes); !s.ok()) return s;
      }
    } else {
      // No scenes at all: every node that is no other node's child is a root.
      std::vector<bool> is_child(model_.nodes.size());
      for (const tinygltf::Node& node : model_.nodes) {
        for (int child : node.children) {
          if (child >= 0 && static_cast<size_t>(child) < is_child.size()) is_child[child] = true;
        }
      }
      for (size_t i = 0; i < is_child.size(); ++i) {
        if (!is_child[i]) roots.push_back(static_cast<int>(i));
      }
      if (core::Status s = WalkScene(roots); !s.ok()) return s;
    }
    if (mesh_.indices.empty()) return core::InvalidArgument(name_ + ": no triangles");
    return std::move(mesh_);
  }

 private:
  // A validated accessor: element i starts at data + i * stride; data is null when the accessor
  // has no bufferView (all zeros unless sparse).
  struct View {
    const unsigned char* data = nullptr;
    size_t stride = 0;
    size_t count = 0;
    int component_type = 0;
  };

  core::Status Error(const std::string& what) const {
    return core::InvalidArgument(name_ + ": " + what);
  }

  static std::string AccessorName(int index) { return "accessor " + std::to_string(index); }

  // Checks that `bytes` bytes from `offset` of bufferView `view_index` lie inside the view and
  // the view inside its buffer; returns a pointer to them.
  core::StatusOr<const unsigned char*> ViewBytes(const std::string& who, int view_index,
                                                 uint64_t offset, uint64_t bytes) const {
    if (view_index < 0 || static_cast<size_t>(view_index) >= model_.bufferViews.size()) {
      return Error(who + ": bufferView " + std::to_string(view_index) + " does not exist");
    }
    const tinygltf::BufferView& view = model_.bufferViews[view_index];
    if (view.buffer < 0 || static_cast<size_t>(view.buffer) >= model_.buffers.size()) {
      return Error(who + ": bufferView " + std::to_string(view_index) + " names buffer " +
                   std::to_string(view.buffer) + ", which does not exist");
    }
    const uint64_t buffer_bytes = model_.buffers[view.buffer].data.size();
    if (view.byteOffset > buffer_bytes || view.byteLength > buffer_bytes - view.byteOffset) {
      return Error(who + ": bufferView " + std::to_string(view_index) + " spans bytes [" +
                   std::to_string(view.byteOffset) + ", " +
                   std::to_string(uint64_t{view.byteOffset} + view.byteLength) + ") of buffer " +
                   std::to_string(view.buffer) + ", which has " + std::to_string(buffer_bytes) +
                   " bytes");
    }
    if (offset > view.byteLength || bytes > view.byteLength - offset) {
      return Error(who + " needs bytes [" + std::to_string(offset) + ", " +
                   std::to_string(offset + bytes) + ") of bufferView " +
                   std::to_string(view_index) + ", which has " + std::to_string(view.byteLength) +
                   " bytes");
    }
    return model_.buffers[view.buffer].data.data() + view.byteOffset + offset;
  }

  core::StatusOr<View> ViewAccessor(int index, int want_type,
                                    bool (*component_ok)(int component_type),
                                    const char* want) const {
    if (index < 0 || static_cast<size_t>(index) >= model_.accessors.size()) {
      return Error(AccessorName(index) + " does not exist");
    }
    const tinygltf::Accessor& accessor = model_.accessors[index];
    const std::string who = AccessorName(index);
    if (accessor.type != want_type || !component_ok(accessor.componentType)) {
      return Error(who + ": expected " + want + " (type " + std::to_string(accessor.type) +
                   ", componentType " + std::to_string(accessor.componentType) + ")");
    }
    const int components = tinygltf::GetNumComponentsInType(accessor.type);
    const uint64_t element_bytes = uint64_t(ComponentBytes(accessor.componentType)) * components;
    View v;
    v.count = accessor.count;
    v.component_type = accessor.componentType;
    v.stride = element_bytes;
    if (accessor.bufferView >= 0 && accessor.count > 0) {
      if (static_cast<size_t>(accessor.bufferView) < model_.bufferViews.size()) {
        const size_t byte_stride = model_.bufferViews[accessor.bufferView].byteStride;
        if (byte_stride != 0) {
          if (byte_stride < element_bytes) {
            return Error(who + ": byteStride " + std::to_string(byte_stride) +
                         " is smaller than an element (" + std::to_string(element_bytes) +
                         " bytes)");
          }
          v.stride = byte_stride;
        }
      }
      uint64_t span = 0;  // bytes from the accessor's first element to the end of its last
      if (__builtin_mul_overflow(uint64_t{v.stride}, uint64_t{accessor.count - 1}, &span) ||
          __builtin_add_overflow(span, element_bytes, &span)) {
        return Error(who + ": " + std::to_string(accessor.count) +
                     " elements do not fit in any buffer");
      }
      auto bytes = ViewBytes(who, accessor.bufferView, accessor.byteOffset, span);
      if (!bytes.ok()) return bytes.status();
      v.data = *bytes;
    }
    // Checked after the bounds, so a count the buffer cannot hold is INVALID_ARGUMENT; an
    // accessor without a bufferView (zeros) is bounded only by this.
    if (accessor.count > max_vertices_) {
      return core::ResourceExhausted(name_ + ": " + who + ": " + std::to_string(accessor.count) +
                                     " elements is over the limit of " +
                                     std::to_string(max_vertices_));
    }
    return v;
  }

  // Applies a sparse FLOAT VEC3 accessor's substitutions to `positions` (x y z per element).
  core::Status ApplySparsePositions(int index, std::vector<float>* positions) const {
    const tinygltf::Accessor& accessor = model_.accessors[index];
    if (!accessor.sparse.isSparse) return core::Status::Ok();
    const std::string who = AccessorName(index) + ": sparse";
    const auto& sparse = accessor.sparse;
    if (sparse.count < 1 || static_cast<size_t>(sparse.count) > accessor.count) {
      return Error(who + " count " + std::to_string(sparse.count) + " is not in [1, " +
                   std::to_string(accessor.count) + "]");
    }
    if (!IsIndexComponent(sparse.indices.componentType)) {
      return Error(who + " indices componentType " + std::to_string(sparse.indices.componentType) +
                   " is not an unsigned integer");
    }
    if (sparse.indices.byteOffset < 0 || sparse.values.byteOffset < 0) {
      return Error(who + " byteOffset is negative");
    }
    const size_t index_bytes = ComponentBytes(sparse.indices.componentType);
    constexpr size_t kValueBytes = 3 * sizeof(float);
    const size_t count = static_cast<size_t>(sparse.count);
    auto indices = ViewBytes(who + " indices", sparse.indices.bufferView,
                             static_cast<uint64_t>(sparse.indices.byteOffset), index_bytes * count);
    if (!indices.ok()) return indices.status();
    auto values = ViewBytes(who + " values", sparse.values.bufferView,
                            static_cast<uint64_t>(sparse.values.byteOffset), kValueBytes * count);
    if (!values.ok()) return values.status();
    for (size_t i = 0; i < count; ++i) {
      const uint32_t target = ReadIndex(*indices + i * index_bytes, sparse.indices.componentType);
      if (target >= accessor.count) {
        return Error(who + " index " + std::to_string(target) + " is beyond " +
                     std::to_string(accessor.count) + " elements");
      }
      std::memcpy(positions->data() + 3 * size_t{target}, *values + i * kValueBytes, kValueBytes);
    }
    return core::Status::Ok();
  }

  // POSITION: FLOAT VEC3, finite, in the accessor's own (node-local) frame.
  core::StatusOr<std::vector<float>> ReadPositions(int index) const {
    auto view = ViewAccessor(
        index, TINYGLTF_TYPE_VEC3, [](int c) { return c == TINYGLTF_COMPONENT_TYPE_FLOAT; },
        "a FLOAT VEC3 POSITION");
    if (!view.ok()) return view.status();
    std::vector<float> positions(3 * view->count, 0.0f);
    if (view->data != nullptr) {
      for (size_t i = 0; i < view->count; ++i) {
        std::memcpy(&positions[3 * i], view->data + i * view->stride, 3 * sizeof(float));
      }
    }
    if (core::Status s = ApplySparsePositions(index, &positions); !s.ok()) return s;
    for (size_t i = 0; i < positions.size(); ++i) {
      if (!std::isfinite(positions[i])) {
        return Error(AccessorName(index) + ": position " + std::to_string(i / 3) + " is " +
                     (std::isnan(positions[i]) ? "NaN" : "Inf"));
      }
    }
    return positions;
  }

  // Indices: SCALAR UNSIGNED_BYTE/SHORT/INT, each below `vertex_count`.
  core::StatusOr<std::vector<uint32_t>> ReadIndices(int index, size_t vertex_count) const {
    auto view = ViewAccessor(index, TINYGLTF_TYPE_SCALAR, &IsIndexComponent,
                             "SCALAR unsigned byte, short or int indices");
    if (!view.ok()) return view.status();
    if (model_.accessors[index].sparse.isSparse) {
      return Error(AccessorName(index) + ": sparse index accessors are not supported");
    }
    std::vector<uint32_t> indices(view->count, 0);
    if (view->data != nullptr) {
      for (size_t i = 0; i < view->count; ++i) {
        indices[i] = ReadIndex(view->data + i * view->stride, view->component_type);
      }
    }
    for (uint32_t i : indices) {
      if (i >= vertex_count) {
        return Error(AccessorName(index) + ": index " + std::to_string(i) + " is beyond " +
                     std::to_string(vertex_count) + " vertices");
      }
    }
    return indices;
  }

  // Local transform: `matrix` (column-major) or T * R * S; rotation is x y z w.
  core::StatusOr<glm::dmat4> LocalTransform(int index) const {
    const tinygltf::Node& node = model_.nodes[index];
    const std::string who = "node " + std::to_string(index);
    glm::dmat4 m(1.0);
    if (!node.matrix.empty()) {
      if (node.matrix.size() != 16) {
        return Error(who + ": matrix has " + std::to_string(node.matrix.size()) +
                     " numbers, not 16");
      }
      for (int column = 0; column < 4; ++column) {
        for (int row = 0; row < 4; ++row) m[column][row] = node.matrix[4 * column + row];
      }
    } else {
      if (!node.translation.empty() && node.translation.size() != 3) {
        return Error(who + ": translation needs 3 numbers");
      }
      if (!node.rotation.empty() && node.rotation.size() != 4) {
        return Error(who + ": rotation needs 4 numbers (x y z w)");
      }
      if (!node.scale.empty() && node.scale.size() != 3) {
        return Error(who + ": scale needs 3 numbers");
      }
      if (!node.translation.empty()) {
        m = glm::translate(
            m, glm::dvec3(node.translation[0], node.translation[1], node.translation[2]));
      }
      if (!node.rotation.empty()) {
        glm::dquat q;
        q.x = node.rotation[0];
        q.y = node.rotation[1];
        q.z = node.rotation[2];
        q.w = node.rotation[3];
        const double length = glm::length(q);
        if (!(length > 0.0) || !std::isfinite(length)) {
          return Error(who + ": rotation is not a quaternion (length " + std::to_string(length) +
                       ")");
        }
        m = m * glm::mat4_cast(q / length);
      }
      if (!node.scale.empty()) {
        m = glm::scale(m, glm::dvec3(node.scale[0], node.scale[1], node.scale[2]));
      }
    }
    for (int column = 0; column < 4; ++column) {
      for (int row = 0; row < 4; ++row) {
        if (!std::isfinite(m[column][row])) return Error(who + ": transform is not finite");
      }
    }
    return m;
  }

  // Depth-first over a scene's node trees. A node reached twice (a cycle, or two parents) makes
  // the hierarchy invalid.
  core::Status WalkScene(const std::vector<int>& roots) {
    struct Pending {
      int node;
      glm::dmat4 parent_to_world;
    };
    std::vector<bool> visited(model_.nodes.size());
    std::vector<Pending> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it)
      stack.push_back({*it, glm::dmat4(1.0)});
    while (!stack.empty()) {
      const Pending pending = stack.back();
      stack.pop_back();
      const int index = pending.node;
      if (index < 0 || static_cast<size_t>(index) >= model_.nodes.size()) {
        return Error("node " + std::to_string(index) + " does not exist");
      }
      if (visited[index]) {
        return Error("node " + std::to_string(index) + " is reached twice (nodes must form trees)");
      }
      visited[index] = true;
      auto local = LocalTransform(index);
      if (!local.ok()) return local.status();
      const glm::dmat4 node_to_world = pending.parent_to_world * *local;
      const tinygltf::Node& node = model_.nodes[index];
      if (node.mesh >= 0) {
        if (static_cast<size_t>(node.mesh) >= model_.meshes.size()) {
          return Error("node " + std::to_string(index) + ": mesh " + std::to_string(node.mesh) +
                       " does not exist");
        }
        if (core::Status s = AddMesh(index, node_to_world); !s.ok()) return s;
      }
      for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) {
        stack.push_back({*it, node_to_world});
      }
    }
    return core::Status::Ok();
  }

  core::Status AddMesh(int node_index, const glm::dmat4& node_to_world) {
    const tinygltf::Node& node = model_.nodes[node_index];
    const tinygltf::Mesh& mesh = model_.meshes[node.mesh];
    // A negative determinant mirrors the mesh; swapping two corners keeps the winding
    // counter-clockwise as seen from the front.
    const bool mirrored = glm::determinant(glm::dmat3(node_to_world)) < 0.0;
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      const tinygltf::Primitive& primitive = mesh.primitives[p];
      const std::string who =
          "mesh " + std::to_string(node.mesh) + " primitive " + std::to_string(p);
      if (primitive.mode < 0 || primitive.mode > kModeTriangleFan) {
        return Error(who + ": mode " + std::to_string(primitive.mode) +
                     " is not a glTF primitive mode");
      }
      if (primitive.mode < kModeTriangles) continue;  // points and lines: no surface
      if (primitive.extensions.count("KHR_draco_mesh_compression") != 0) {
        return Error(who + ": KHR_draco_mesh_compression is not supported");
      }
      const auto position = primitive.attributes.find("POSITION");
      if (position == primitive.attributes.end()) continue;  // nothing to place feet on
      auto positions = ReadPositions(position->second);
      if (!positions.ok()) return positions.status();
      const size_t vertex_count = positions->size() / 3;
      std::vector<uint32_t> corners;
      if (primitive.indices >= 0) {
        auto indices = ReadIndices(primitive.indices, vertex_count);
        if (!indices.ok()) return indices.status();
        corners = std::move(*indices);
      } else {
        corners.resize(vertex_count);
        for (size_t i = 0; i < vertex_count; ++i) corners[i] = static_cast<uint32_t>(i);
      }
      std::vector<uint32_t> triangles;
      if (primitive.mode == kModeTriangles) {
        if (corners.size() % 3 != 0) {
          return Error(who + ": " + std::to_string(corners.size()) +
                       " vertices is not a whole number of triangles");
        }
        triangles = std::move(corners);
      } else if (corners.size() >= 3) {
        triangles.reserve(3 * (corners.size() - 2));
        for (size_t i = 0; i + 2 < corners.size(); ++i) {
          if (primitive.mode == kModeTriangleStrip) {  // every other triangle flips
            triangles.insert(triangles.end(),
                             {corners[i + i % 2], corners[i + 1 - i % 2], corners[i + 2]});
          } else {
            triangles.insert(triangles.end(), {corners[i + 1], corners[i + 2], corners[0]});
          }
        }
      }
      if (triangles.empty()) continue;
      if (core::Status s =
              Append(who, node_index, primitive, node_to_world, mirrored, *positions, triangles);
          !s.ok()) {
        return s;
      }
    }
    return core::Status::Ok();
  }

  core::Status Append(const std::string& who, int node_index, const tinygltf::Primitive& primitive,
                      const glm::dmat4& node_to_world, bool mirrored,
                      const std::vector<float>& positions, const std::vector<uint32_t>& triangles) {
    const size_t new_triangles = triangles.size() / 3;
    if (mesh_.triangle_count() + new_triangles > max_triangles_) {
      return core::ResourceExhausted(name_ + ": more than " + std::to_string(max_triangles_) +
                                     " triangles (the limit)");
    }
    if (mesh_.vertex_count() + positions.size() / 3 > max_vertices_) {
      return core::ResourceExhausted(name_ + ": more than " + std::to_string(max_vertices_) +
                                     " vertices (the limit)");
    }
    const uint32_t base = static_cast<uint32_t>(mesh_.vertex_count());
    for (size_t i = 0; i < positions.size(); i += 3) {
      const glm::dvec4 world =
          node_to_world * glm::dvec4(positions[i], positions[i + 1], positions[i + 2], 1.0);
      for (int axis = 0; axis < 3; ++axis) {
        const float value = static_cast<float>(world[axis]);
        if (!std::isfinite(value)) {
          return Error(who + ": vertex " + std::to_string(i / 3) + " under node " +
                       std::to_string(node_index) + " is not finite in world space");
        }
        mesh_.positions.push_back(value);
      }
    }
    for (size_t t = 0; t < triangles.size(); t += 3) {
      mesh_.indices.push_back(base + triangles[t]);
      mesh_.indices.push_back(base + triangles[t + (mirrored ? 2 : 1)]);
      mesh_.indices.push_back(base + triangles[t + (mirrored ? 1 : 2)]);
    }
    std::vector<std::string> names;
    const tinygltf::Node& node = model_.nodes[node_index];
    if (!node.name.empty()) names.push_back(node.name);
    if (!model_.meshes[node.mesh].name.empty()) names.push_back(model_.meshes[node.mesh].name);
    if (primitive.material >= 0 &&
        static_cast<size_t>(primitive.material) < model_.materials.size() &&
        !model_.materials[primitive.material].name.empty()) {
      names.push_back(model_.materials[primitive.material].name);
    }
    if (!mesh_.groups.empty() && mesh_.groups.back().names == names) {
      mesh_.groups.back().triangle_count += static_cast<uint32_t>(new_triangles);
    } else {
      MeshGroup group;
      group.names = std::move(names);
      group.first_triangle = static_cast<uint32_t>(mesh_.triangle_count() - new_triangles);
      group.triangle_count = static_cast<uint32_t>(new_triangles);
      mesh_.groups.push_back(std::move(group));
    }
    return core::Status::Ok();
  }

  const tinygltf::Model& model_;
  const std::string& name_;
  const uint64_t max_triangles_;
  const uint64_t max_vertices_;
  MeshData mesh_;
};

// `bytes` has passed CheckGltfHead; `base_dir` (canonical) bounds the external files it names.
core::StatusOr<tinygltf::Model> ParseModel(const std::string& bytes, bool glb_name,
                                           const fs::path& base_dir, const std::string& name,
                                           const LoadLimits& limits) {
  if (bytes.size() > std::numeric_limits<uint32_t>::max()) {
    return core::ResourceExhausted(name + ": glTF files over 4 GiB are not supported");
  }
  const bool binary = glb_name || (bytes.size() >= 4 && bytes.compare(0, 4, "glTF") == 0);
  if (binary) {
    if (core::Status s = ValidateGlb(bytes, name); !s.ok()) return s;
  }
  ExternalFiles files;
  files.base_dir = base_dir;
  files.max_file_bytes = limits.max_file_bytes;

  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&IgnoreImage, nullptr);
  loader.SetFsCallbacks(
      {&ExternalFileExists, &ExpandNothing, &ReadExternalFile, &RefuseWrite, &files});
  tinygltf::Model model;
  std::string err;
  std::string warn;
  bool ok = false;
  try {
    const std::string base_dir = files.base_dir.string();
    const auto size = static_cast<unsigned int>(bytes.size());
    ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn,
                                              reinterpret_cast<const unsigned char*>(bytes.data()),
                                              size, base_dir)
                : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), size, base_dir);
  } catch (const std::bad_alloc&) {
    return core::ResourceExhausted(name + ": out of memory while parsing");
  } catch (const std::exception& e) {
    return core::InvalidArgument(name + ": " + QuoteInput(e.what(), kMaxLibraryMessageChars));
  }
  if (!ok) {
    std::string message =
        name + ": " +
        (err.empty() ? "glTF parse failed" : QuoteInput(OneLine(err), kMaxLibraryMessageChars));
    if (!files.refusal.empty()) message += " (" + files.refusal + ")";
    return files.over_limit ? core::ResourceExhausted(message) : core::InvalidArgument(message);
  }
  if (!warn.empty() || !err.empty()) {
    spdlog::debug("{}: tinygltf: {} {}", name, QuoteInput(OneLine(err), kMaxLibraryMessageChars),
                  QuoteInput(OneLine(warn), kMaxLibraryMessageChars));
  }
  for (const std::string& required : model.extensionsRequired) {
    if (required == "KHR_draco_mesh_compression" || required == "EXT_meshopt_compression") {
      return core::InvalidArgument(name + ": requires " + required + ", which is not supported");
    }
  }
  return model;
}

core::StatusOr<MeshData> BuildGeometry(const std::string& bytes, bool glb_name,
                                       const fs::path& base_dir, const std::string& display_name,
                                       const LoadLimits& limits) {
  auto model = ParseModel(bytes, glb_name, base_dir, display_name, limits);
  if (!model.ok()) return model.status();
  try {
    return GltfGeometry(*model, display_name, limits).Run();
  } catch (const std::bad_alloc&) {
    return core::ResourceExhausted(display_name + ": out of memory while building geometry");
  }
}

}  // namespace

core::StatusOr<MeshData> LoadGltf(const std::filesystem::path& path,
                                  const std::string& display_name, const LoadLimits& limits) {
  std::string bytes;
  const bool glb_name = Lower(path.extension().string()) == ".glb";
  const ReadCheck check = [&](std::string_view read, size_t block_begin, uint64_t file_bytes) {
    if (block_begin > 0) return core::Status::Ok();
    return CheckGltfHead(read, glb_name, display_name, file_bytes);
  };
  if (core::Status s = ReadFileBytes(path, display_name, limits.max_file_bytes, &bytes, check);
      !s.ok()) {
    return s;
  }
  std::error_code ec;
  const fs::path base_dir = fs::canonical(path, ec).parent_path();
  if (ec) return core::NotFound(display_name + ": " + ec.message());
  return BuildGeometry(bytes, glb_name, base_dir, display_name, limits);
}

core::StatusOr<MeshData> LoadGltfBytes(const std::string& bytes, bool glb,
                                       const std::filesystem::path& base_dir,
                                       const std::string& display_name, const LoadLimits& limits) {
  if (bytes.size() > limits.max_file_bytes) {
    return core::ResourceExhausted(display_name + ": " + std::to_string(bytes.size()) +
                                   " bytes is over the limit of " +
                                   std::to_string(limits.max_file_bytes) + " bytes");
  }
  if (core::Status s = CheckGltfHead(bytes, glb, display_name, bytes.size()); !s.ok()) return s;
  std::error_code ec;
  const fs::path canonical_dir = fs::canonical(base_dir, ec);
  if (ec) return core::NotFound(display_name + ": base folder: " + ec.message());
  return BuildGeometry(bytes, glb, canonical_dir, display_name, limits);
}

}  // namespace footfall::level
