// Fuzz target: bytes as a glTF level file (level::LoadGltfBytes, the parse LoadLevel runs on a
// .gltf or .glb). The first byte picks the name's extension (bit 0: .glb); the rest is the file.
// External buffers resolve in an empty folder, so a URI never reads a real file.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <system_error>

#include "server/level/gltf_loader.h"
#include "tests/fuzz/fuzz_checks.h"

namespace {

const std::filesystem::path& EmptyDir() {
  static const std::filesystem::path dir = [] {
    std::error_code ec;
    std::filesystem::path d = std::filesystem::temp_directory_path(ec) / "footfall-gltf-fuzz";
    std::filesystem::create_directories(d, ec);
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace footfall;
  if (size < 1) return 0;
  const bool glb = (data[0] & 1) != 0;
  const std::string bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  level::LoadLimits limits;
  limits.max_file_bytes = 1 << 20;
  limits.max_triangles = 100'000;
  auto mesh = level::LoadGltfBytes(bytes, glb, EmptyDir(), glb ? "fuzz.glb" : "fuzz.gltf", limits);
  if (!mesh.ok()) {
    fuzz::RequireBoundedMessage(mesh.status());
    return 0;
  }
  fuzz::RequireValidMesh(*mesh);
  fuzz::Require(mesh->triangle_count() <= limits.max_triangles, "over max_triangles");
  return 0;
}
