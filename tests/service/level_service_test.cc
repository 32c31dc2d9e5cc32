// LevelService through a real server on a real port: loads, uploads, layers, raycasts, bad
// input (each refused with a named message while the server keeps serving), hot replace.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <thread>

#include "tests/service/test_server.h"
#include "tests/test_data.h"

namespace footfall::testing {
namespace {

using ::testing::HasSubstr;

// A square floor at height `y_m`, as OBJ text.
std::string FloorObj(float y_m, const std::string& name = "floor") {
  return "o " + name + "\n" + "v -10 " + std::to_string(y_m) + " -10\nv 10 " + std::to_string(y_m) +
         " -10\nv 10 " + std::to_string(y_m) + " 10\nv -10 " + std::to_string(y_m) +
         " 10\nf 1 2 3 4\n";
}

class LevelServiceTest : public ServerTest {};

TEST_F(LevelServiceTest, ServesTheDemoLevelWithoutBeingAsked) {
  pb::ListLevelsResponse levels = ListLevels();
  ASSERT_EQ(levels.levels_size(), 1);
  EXPECT_EQ(levels.levels(0).level_id(), "demo");
  EXPECT_EQ(levels.levels(0).version(), 1u);
  EXPECT_GT(levels.levels(0).triangle_count(), 1000u);
  EXPECT_GT(levels.levels(0).memory_bytes(), 0u);
}

TEST_F(LevelServiceTest, LoadsAnObjAndRaycastsIt) {
  assets_.Write("floor.obj", FloorObj(1.5f));
  pb::LevelInfo info;
  ASSERT_TRUE(Load("floor", "floor.obj", &info).ok());
  EXPECT_EQ(info.triangle_count(), 2u);
  EXPECT_EQ(info.vertex_count(), 4u);
  EXPECT_FLOAT_EQ(info.bounds_min().y(), 1.5f);
  pb::RayHit hit;
  ASSERT_TRUE(RaycastDown("floor", 0.3f, 4.0f, 0.2f, &hit).ok());
  ASSERT_TRUE(hit.hit());
  EXPECT_NEAR(hit.distance_m(), 2.5f, 1e-5);
  EXPECT_NEAR(hit.normal().y(), 1.0f, 1e-6);
}

class RealLevelTest : public ServerTest {
  void Configure(service::ServerOptions* options) override {
    options->asset_root = DataPath("levels");
  }
};

TEST_F(RealLevelTest, LoadsNavTestObjWithItsTriangleCount) {
  FOOTFALL_REQUIRE_DATA("levels/nav_test.obj");
  pb::LevelInfo info;
  grpc::Status status = Load("nav", "nav_test.obj", &info);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(info.triangle_count(), 1612u);
  EXPECT_EQ(info.vertex_count(), 884u);
}

TEST_F(RealLevelTest, LoadsTheJungleGltfWithItsTriangleCount) {
  FOOTFALL_REQUIRE_DATA("levels/jungle/scene.gltf");
  pb::LevelInfo info;
  grpc::Status status = Load("jungle", "jungle/scene.gltf", &info);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(info.triangle_count(), 18515u);
}

// One malformed file: it is refused with INVALID_ARGUMENT and a message naming the file and
// the line or accessor; the previous version of the level stays served.
struct MalformedCase {
  std::string label;
  std::string file;
  std::string contents;
  std::string message_part;  // besides the file name
};

class MalformedFileTest : public ServerTest, public ::testing::WithParamInterface<MalformedCase> {};

std::string Glb(uint32_t claimed_length) {
  std::string bytes(12, '\0');
  const uint32_t header[3] = {0x46546C67u, 2u, claimed_length};  // "glTF", version 2, length
  std::memcpy(bytes.data(), header, sizeof(header));
  return bytes;
}

TEST_P(MalformedFileTest, IsRefusedByNameAndThePreviousVersionStaysServed) {
  const MalformedCase& c = GetParam();
  assets_.Write("good.obj", FloorObj(0.5f));
  pb::LevelInfo info;
  ASSERT_TRUE(Load("level", "good.obj", &info).ok());
  ASSERT_EQ(info.version(), 1u);

  assets_.Write(c.file, c.contents);
  grpc::Status status = Load("level", c.file, &info);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
  EXPECT_THAT(status.error_message(), HasSubstr(c.file));
  EXPECT_THAT(status.error_message(), HasSubstr(c.message_part));

  // Still serving, still version 1, still the good floor.
  pb::ListLevelsResponse levels = ListLevels();
  ASSERT_EQ(levels.levels_size(), 2);
  pb::RayHit hit;
  uint64_t version = 0;
  ASSERT_TRUE(RaycastDown("level", 0, 2, 0, &hit, &version).ok());
  EXPECT_EQ(version, 1u);
  EXPECT_NEAR(hit.distance_m(), 1.5f, 1e-5);
}

INSTANTIATE_TEST_SUITE_P(
    EveryCase, MalformedFileTest,
    ::testing::Values(
        MalformedCase{"TruncatedObj", "truncated.obj", "v 0 0 0\nv 1 0 0\nv 1 0 1\nf 1 2", ":4:"},
        MalformedCase{"IndexOutOfRange", "index.obj", "v 0 0 0\nv 1 0 0\nv 1 0 1\nf 1 2 9\n",
                      ":4:"},
        MalformedCase{"NanVertex", "nan.obj", "v 0 0 0\nv nan 0 0\nv 1 0 1\nf 1 2 3\n", ":2:"},
        MalformedCase{"InfVertex", "inf.obj", "v 0 0 0\nv 1 inf 0\nv 1 0 1\nf 1 2 3\n", ":2:"},
        MalformedCase{"EmptyObj", "empty.obj", "", "no triangles"},
        MalformedCase{"BinaryGarbage", "garbage.obj",
                      std::string("\x7f\x45\x4c\x46\x02\x01\x01\0\0\0\xff\xfe", 12) +
                          std::string(200, '\x01'),
                      ":1:"},
        MalformedCase{"GlbClaimingTwoGigabytes", "huge.glb", Glb(0x80000000u), "huge.glb"},
        MalformedCase{"GltfAccessorBeyondBuffer", "accessor.gltf",
                      R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"scene":0,
                          "nodes":[{"mesh":0}],
                          "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
                          "buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAAAAAAIA/"}],
                          "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36}],
                          "accessors":[{"bufferView":0,"componentType":5126,"count":30,"type":"VEC3"}]})",
                      "accessor"}),
    [](const ::testing::TestParamInfo<MalformedCase>& info) { return info.param.label; });

TEST_F(LevelServiceTest, PathsThatLeaveTheAssetRootAreDenied) {
  TempDir outside;
  outside.Write("secret.obj", FloorObj(0));
  std::filesystem::create_symlink(outside.path() / "secret.obj", assets_.path() / "link.obj");
  for (const std::string& path :
       {std::string("../secret.obj"), std::string("a/../../x.obj"),
        (outside.path() / "secret.obj").string(), std::string("link.obj")}) {
    pb::LevelInfo info;
    grpc::Status status = Load("x", path, &info);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::PERMISSION_DENIED) << path;
  }
  EXPECT_EQ(ListLevels().levels_size(), 1);
}

TEST_F(LevelServiceTest, UnknownFilesAndLevelsAreNotFound) {
  pb::LevelInfo info;
  EXPECT_EQ(Load("x", "missing.obj", &info).error_code(), grpc::StatusCode::NOT_FOUND);
  pb::RayHit hit;
  EXPECT_EQ(RaycastDown("nope", 0, 1, 0, &hit).error_code(), grpc::StatusCode::NOT_FOUND);
  grpc::ClientContext context;
  SetDeadline(&context);
  pb::UnloadLevelRequest request;
  request.set_level_id("nope");
  pb::UnloadLevelResponse response;
  EXPECT_EQ(levels_->UnloadLevel(&context, request, &response).error_code(),
            grpc::StatusCode::NOT_FOUND);
}

TEST_F(LevelServiceTest, LayerRulesAtLoadTimeSplitAFileIntoLayers) {
  // Two stacked floors: "ramp" at 1 m above "steps_a" at 0.5 m.
  assets_.Write("two.obj", FloorObj(0.5f, "steps_a") +
                               "o ramp\nv -10 1 -10\nv 10 1 -10\n"
                               "v 10 1 10\nv -10 1 10\nf 5 6 7 8\n");
  grpc::ClientContext context;
  SetDeadline(&context);
  pb::LoadLevelRequest request;
  request.set_level_id("two");
  request.set_path("two.obj");
  auto* steps = request.add_layer_rules();
  steps->set_pattern("steps*");
  steps->set_layer(1);
  auto* ramp = request.add_layer_rules();
  ramp->set_pattern("ramp");
  ramp->set_layer(2);
  pb::LevelInfo info;
  ASSERT_TRUE(levels_->LoadLevel(&context, request, &info).ok());
  EXPECT_EQ(info.layer_triangle_counts(1), 2u);
  EXPECT_EQ(info.layer_triangle_counts(2), 2u);
  pb::RayHit hit;
  ASSERT_TRUE(RaycastDown("two", 0, 3, 0, &hit, nullptr, 1u << 1).ok());
  EXPECT_NEAR(hit.distance_m(), 2.5f, 1e-5);
  EXPECT_EQ(hit.layer(), 1u);
  ASSERT_TRUE(RaycastDown("two", 0, 3, 0, &hit, nullptr, 1u << 2).ok());
  EXPECT_NEAR(hit.distance_m(), 2.0f, 1e-5);
  EXPECT_EQ(hit.layer(), 2u);
}

TEST_F(LevelServiceTest, ALayerRuleBeyond31IsRefused) {
  assets_.Write("floor.obj", FloorObj(0));
  grpc::ClientContext context;
  SetDeadline(&context);
  pb::LoadLevelRequest request;
  request.set_level_id("f");
  request.set_path("floor.obj");
  auto* rule = request.add_layer_rules();
  rule->set_pattern("*");
  rule->set_layer(32);
  pb::LevelInfo info;
  grpc::Status status = levels_->LoadLevel(&context, request, &info);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("layer_rules[0].layer is 32"));
}

// A grid of `cells` x `cells` quads at height y, as one chunk.
pb::UploadLevelChunk GridChunk(int cells, float x0, float z0, float size_m, float y_m,
                               std::optional<uint32_t> layer = {}) {
  pb::UploadLevelChunk chunk;
  pb::MeshChunk* mesh = chunk.mutable_mesh();
  if (layer) mesh->set_layer(*layer);
  mesh->set_name("grid");
  const int n = cells + 1;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      mesh->add_positions(x0 + size_m * i / cells);
      mesh->add_positions(y_m);
      mesh->add_positions(z0 + size_m * j / cells);
    }
  }
  for (int i = 0; i < cells; ++i) {
    for (int j = 0; j < cells; ++j) {
      const uint32_t a = i * n + j, b = (i + 1) * n + j, c = (i + 1) * n + j + 1, d = i * n + j + 1;
      for (uint32_t v : {a, b, c, a, c, d}) mesh->add_indices(v);
    }
  }
  return chunk;
}

grpc::Status Upload(pb::LevelService::Stub* stub, const std::string& id,
                    const std::vector<pb::UploadLevelChunk>& chunks, pb::LevelInfo* info) {
  grpc::ClientContext context;
  SetDeadline(&context, 120000);
  auto writer = stub->UploadLevel(&context, info);
  pb::UploadLevelChunk header;
  header.mutable_header()->set_level_id(id);
  writer->Write(header);
  for (const pb::UploadLevelChunk& chunk : chunks) {
    if (!writer->Write(chunk)) break;
  }
  writer->WritesDone();
  return writer->Finish();
}

TEST_F(LevelServiceTest, UploadsAFiftyMegabyteMeshInChunks) {
  // 48 chunks of 200 x 200 cells: 3.84M triangles, about 53 MB on the wire.
  std::vector<pb::UploadLevelChunk> chunks;
  size_t bytes = 0;
  for (int c = 0; c < 48; ++c) {
    chunks.push_back(GridChunk(200, (c % 8) * 20.0f, (c / 8) * 20.0f, 20.0f, 0.0f));
    bytes += chunks.back().ByteSizeLong();
  }
  ASSERT_GE(bytes, 50u << 20);
  pb::LevelInfo info;
  grpc::Status status = Upload(levels_.get(), "big", chunks, &info);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(info.triangle_count(), 48u * 200 * 200 * 2);
  pb::RayHit hit;
  ASSERT_TRUE(RaycastDown("big", 155.5f, 3.0f, 95.5f, &hit).ok());
  EXPECT_TRUE(hit.hit());
  EXPECT_NEAR(hit.distance_m(), 3.0f, 1e-5);
}

TEST_F(LevelServiceTest, AnUploadChunkLayerPutsItsTrianglesOnThatLayer) {
  pb::LevelInfo info;
  ASSERT_TRUE(Upload(levels_.get(), "layered", {GridChunk(2, -5, -5, 10, 0, 5)}, &info).ok());
  pb::RayHit hit;
  ASSERT_TRUE(RaycastDown("layered", 0, 1, 0, &hit, nullptr, 1u << 5).ok());
  EXPECT_TRUE(hit.hit());
  EXPECT_EQ(hit.layer(), 5u);
  ASSERT_TRUE(RaycastDown("layered", 0, 1, 0, &hit, nullptr, 1u << 0).ok());
  EXPECT_FALSE(hit.hit());
}

TEST_F(LevelServiceTest, BadUploadChunksAreNamedAndNothingIsCommitted) {
  pb::UploadLevelChunk bad_index = GridChunk(1, 0, 0, 1, 0);
  bad_index.mutable_mesh()->set_indices(4, 99);
  pb::UploadLevelChunk nan = GridChunk(1, 0, 0, 1, 0);
  nan.mutable_mesh()->set_positions(7, std::nanf(""));
  pb::UploadLevelChunk bad_layer = GridChunk(1, 0, 0, 1, 0, 40);
  struct Case {
    pb::UploadLevelChunk chunk;
    std::string message;
  };
  for (const Case& c :
       {Case{bad_index, "chunks[1].indices[4] is 99"}, Case{nan, "chunks[1].positions[7] is NaN"},
        Case{bad_layer, "chunks[1].layer is 40"}}) {
    pb::LevelInfo info;
    grpc::Status status = Upload(levels_.get(), "bad", {GridChunk(1, 0, 0, 1, 0), c.chunk}, &info);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(status.error_message(), HasSubstr(c.message));
  }
  EXPECT_EQ(ListLevels().levels_size(), 1);  // only the demo level
}

TEST_F(LevelServiceTest, AnUploadWithoutHeaderIsRefused) {
  grpc::ClientContext context;
  SetDeadline(&context);
  pb::LevelInfo info;
  auto writer = levels_->UploadLevel(&context, &info);
  writer->Write(GridChunk(1, 0, 0, 1, 0));
  writer->WritesDone();
  grpc::Status status = writer->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("header"));
}

TEST_F(LevelServiceTest, UnloadRemovesTheLevel) {
  pb::LevelInfo info;
  ASSERT_TRUE(Upload(levels_.get(), "tmp", {GridChunk(1, 0, 0, 1, 0)}, &info).ok());
  grpc::ClientContext context;
  SetDeadline(&context);
  pb::UnloadLevelRequest request;
  request.set_level_id("tmp");
  pb::UnloadLevelResponse response;
  ASSERT_TRUE(levels_->UnloadLevel(&context, request, &response).ok());
  pb::RayHit hit;
  EXPECT_EQ(RaycastDown("tmp", 0.5f, 1, 0.5f, &hit).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(LevelServiceTest, HotReplaceUnderRaycastsShowsOnlyCompleteVersions) {
  // Version v is a floor at height v * 0.01 m; an answer's distance must match its version.
  pb::LevelInfo info;
  ASSERT_TRUE(Upload(levels_.get(), "hot", {GridChunk(4, -5, -5, 10, 0.01f)}, &info).ok());
  std::atomic<bool> stop{false};
  std::atomic<int> answers{0}, errors{0}, torn{0};
  std::thread reader([&] {
    while (!stop.load()) {
      pb::RayHit hit;
      uint64_t version = 0;
      grpc::Status status = RaycastDown("hot", 0.1f, 5.0f, 0.1f, &hit, &version);
      if (!status.ok() || !hit.hit()) {
        ++errors;
        continue;
      }
      if (std::fabs(hit.distance_m() - (5.0f - version * 0.01f)) > 1e-4f) ++torn;
      ++answers;
    }
  });
  for (int v = 2; v <= 101; ++v) {
    ASSERT_TRUE(Upload(levels_.get(), "hot", {GridChunk(4, -5, -5, 10, v * 0.01f)}, &info).ok());
    ASSERT_EQ(info.version(), static_cast<uint64_t>(v));
  }
  stop = true;
  reader.join();
  EXPECT_GT(answers.load(), 0);
  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(torn.load(), 0);
}

}  // namespace
}  // namespace footfall::testing
