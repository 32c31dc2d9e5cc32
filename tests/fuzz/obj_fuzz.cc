// Fuzz target: bytes as the text of an OBJ level file (level::ParseObj, what LoadLevel runs on
// a .obj). A refusal has a bounded message; an accepted mesh is self-consistent.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "server/level/obj_loader.h"
#include "tests/fuzz/fuzz_checks.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace footfall;
  level::LoadLimits limits;
  limits.max_file_bytes = 1 << 20;
  limits.max_triangles = 100'000;  // small: RESOURCE_EXHAUSTED is a path worth reaching
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto mesh = level::ParseObj(text, "fuzz.obj", limits);
  if (!mesh.ok()) {
    fuzz::RequireBoundedMessage(mesh.status());
    return 0;
  }
  fuzz::RequireValidMesh(*mesh);
  fuzz::Require(mesh->triangle_count() <= limits.max_triangles, "over max_triangles");
  return 0;
}
