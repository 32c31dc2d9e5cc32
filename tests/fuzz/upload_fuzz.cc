// Fuzz target: bytes as the messages of one UploadLevel stream. The input is split into records
// (fuzz_checks.h SplitRecords), each a serialized footfall.v1.UploadLevelChunk; they go through
// what LevelService::UploadLevel does with them, without a server: the header first (level id,
// expected_triangle_count, layer_rules via FromProto), every later chunk through
// AppendMeshChunk under the byte and triangle limits, then LevelStore::Commit (AssignLayers +
// Level::Build) when the upload is complete. A committed level must hold exactly the triangles
// that arrived.
#include <google/protobuf/stubs/logging.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "footfall/v1/level.pb.h"
#include "server/level/embree_device.h"
#include "server/level/level_store.h"
#include "server/service/limits.h"
#include "server/service/proto_convert.h"
#include "tests/fuzz/fuzz_checks.h"

namespace {

namespace pb = ::footfall::v1;
using namespace footfall;

struct Fixture {
  level::EmbreeDevice device{"threads=1"};
  level::LevelStore store{device, 4};
};

Fixture& TheFixture() {
  static Fixture* fixture = new Fixture();  // lives for the process (libFuzzer never returns)
  return *fixture;
}

}  // namespace

// Protobuf logs every string field that is not UTF-8; at thousands of inputs a second that
// is all a run would print.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  service::Limits limits;
  limits.max_upload_bytes = 1 << 20;
  limits.max_triangles = 20'000;
  const auto records = fuzz::SplitRecords(data, size, 64);
  if (records.empty()) return 0;
  pb::UploadLevelChunk chunk;
  if (!chunk.ParseFromArray(records[0].data(), static_cast<int>(records[0].size())) ||
      !chunk.has_header()) {
    return 0;  // "the first UploadLevel message must be a header"
  }
  const pb::UploadLevelHeader header = chunk.header();
  if (header.level_id().empty() || header.level_id().size() > 256) return 0;
  const uint64_t expected = header.expected_triangle_count();
  if (expected > limits.max_triangles) return 0;
  auto rules = service::FromProto(header.layer_rules());
  if (!rules.ok()) {
    fuzz::RequireBoundedMessage(rules.status());
    return 0;
  }
  level::MeshData mesh;
  uint64_t bytes = 0;
  for (size_t i = 1; i < records.size(); ++i) {
    // A record that is not a message is what a broken stream would be: the upload ends there.
    if (!chunk.ParseFromArray(records[i].data(), static_cast<int>(records[i].size()))) return 0;
    if (!chunk.has_mesh()) return 0;
    bytes += chunk.ByteSizeLong();
    if (bytes > limits.max_upload_bytes) return 0;
    if (core::Status s = service::AppendMeshChunk(chunk.mesh(), i - 1, &mesh); !s.ok()) {
      fuzz::RequireBoundedMessage(s);
      return 0;
    }
    if (mesh.triangle_count() > limits.max_triangles) return 0;
    if (expected > 0 && mesh.triangle_count() > expected) return 0;
  }
  if (expected > 0 && mesh.triangle_count() != expected) return 0;
  Fixture& fixture = TheFixture();
  auto info = fixture.store.Commit(header.level_id(), mesh, *rules, "upload:fuzz");
  if (!info.ok()) {
    fuzz::RequireBoundedMessage(info.status());
    return 0;
  }
  fuzz::RequireValidMesh(mesh);
  fuzz::Require(info->triangle_count == mesh.triangle_count(), "committed a different mesh");
  fixture.store.Unload(header.level_id());
  return 0;
}
