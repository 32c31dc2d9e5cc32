// Hardening (issue 11) through a real server on a real port: an upload commits only when it is
// complete (never when cancelled, past its deadline or short of its declared triangle count),
// memory follows what has arrived rather than what a header claims, messages quote bounded
// input, a path with a NUL is refused, and a level file that is not what its name says is
// refused from its first bytes.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "tests/service/test_server.h"

namespace footfall::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using Clock = std::chrono::steady_clock;

// A flat square of `cells` x `cells` quads (2 triangles each) at height `y_m`, centred on the
// origin, `size_m` wide, as one mesh chunk.
pb::UploadLevelChunk FloorChunk(float y_m, int cells = 10, float size_m = 20.0f) {
  pb::UploadLevelChunk chunk;
  pb::MeshChunk* mesh = chunk.mutable_mesh();
  const int n = cells + 1;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      mesh->add_positions(-size_m / 2 + size_m * i / cells);
      mesh->add_positions(y_m);
      mesh->add_positions(-size_m / 2 + size_m * j / cells);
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

pb::UploadLevelChunk Header(const std::string& level_id, uint64_t expected_triangles = 0) {
  pb::UploadLevelChunk chunk;
  chunk.mutable_header()->set_level_id(level_id);
  chunk.mutable_header()->set_expected_triangle_count(expected_triangles);
  return chunk;
}

// Reads a "Vm...:  123 kB" line of /proc/self/status, bytes; 0 when absent.
uint64_t ProcStatusBytes(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) return std::stoull(line.substr(key.size() + 1)) * 1024;
  }
  return 0;
}

class HardeningTest : public ServerTest {
 protected:
  // Uploads a whole floor at `y_m` as `level_id` and returns its version.
  uint64_t UploadFloor(const std::string& level_id, float y_m) {
    grpc::ClientContext context;
    SetDeadline(&context, 30000);
    pb::LevelInfo info;
    auto writer = levels_->UploadLevel(&context, &info);
    EXPECT_TRUE(writer->Write(Header(level_id)));
    EXPECT_TRUE(writer->Write(FloorChunk(y_m)));
    writer->WritesDone();
    const grpc::Status status = writer->Finish();
    EXPECT_TRUE(status.ok()) << status.error_message();
    return info.version();
  }

  // The version ListLevels shows for `level_id`, 0 when it is not listed.
  uint64_t ListedVersion(const std::string& level_id) {
    const pb::ListLevelsResponse levels = ListLevels();
    for (const pb::LevelInfo& info : levels.levels()) {
      if (info.level_id() == level_id) return info.version();
    }
    return 0;
  }

  // The ground height under (0.3, 0.2) as a ray from y = 50 sees it.
  float GroundY(const std::string& level_id) {
    pb::RayHit hit;
    uint64_t version = 0;
    const grpc::Status status = RaycastDown(level_id, 0.3f, 50.0f, 0.2f, &hit, &version);
    EXPECT_TRUE(status.ok()) << status.error_message();
    EXPECT_TRUE(hit.hit());
    return 50.0f - hit.distance_m();
  }

  // Waits (at most 10 s) until `done()` holds.
  template <typename Done>
  bool WaitUntil(Done done) {
    const auto deadline = Clock::now() + std::chrono::seconds(10);
    while (Clock::now() < deadline) {
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return done();
  }

  const service::LevelStats& stats() { return server_->level_stats(); }
};

TEST_F(HardeningTest, AnUploadCancelledMidwayCommitsNothingAndTheOldLevelStaysServed) {
  ASSERT_EQ(UploadFloor("lvl", 1.0f), 1u);
  grpc::ClientContext context;
  SetDeadline(&context, 30000);
  pb::LevelInfo info;
  auto writer = levels_->UploadLevel(&context, &info);
  ASSERT_TRUE(writer->Write(Header("lvl")));
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(writer->Write(FloorChunk(5.0f)));
  // The server holds the partial mesh before the client goes away.
  ASSERT_TRUE(WaitUntil([&] { return stats().upload_bytes_held.load() > 0; }));
  context.TryCancel();
  EXPECT_EQ(writer->Finish().error_code(), grpc::StatusCode::CANCELLED);

  // Freed at once, and nothing of it is committed.
  EXPECT_TRUE(WaitUntil([&] { return stats().active_uploads.load() == 0; }));
  EXPECT_EQ(stats().upload_bytes_held.load(), 0);
  EXPECT_TRUE(WaitUntil([&] { return stats().uploads_abandoned.load() == 1; }));
  EXPECT_EQ(ListedVersion("lvl"), 1u);
  EXPECT_NEAR(GroundY("lvl"), 1.0f, 1e-4f);
  // The next complete upload is version 2: the abandoned one used up no version.
  EXPECT_EQ(UploadFloor("lvl", 2.0f), 2u);
}

TEST_F(HardeningTest, AnUploadPastItsDeadlineCommitsNothing) {
  ASSERT_EQ(UploadFloor("lvl", 1.0f), 1u);
  grpc::ClientContext context;
  SetDeadline(&context, 2000);
  pb::LevelInfo info;
  auto writer = levels_->UploadLevel(&context, &info);
  ASSERT_TRUE(writer->Write(Header("lvl")));
  ASSERT_TRUE(writer->Write(FloorChunk(5.0f)));
  ASSERT_TRUE(WaitUntil([&] { return stats().upload_bytes_held.load() > 0; }));
  // No WritesDone: the deadline passes with the upload open.
  EXPECT_EQ(writer->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_TRUE(WaitUntil([&] { return stats().active_uploads.load() == 0; }));
  EXPECT_EQ(stats().uploads_abandoned.load(), 1u);
  EXPECT_EQ(ListedVersion("lvl"), 1u);
  EXPECT_NEAR(GroundY("lvl"), 1.0f, 1e-4f);
}

// expected_triangle_count, when given, must be met exactly: INVALID_ARGUMENT (the input
// contradicts its own header; FAILED_PRECONDITION is for server state), nothing committed.
TEST_F(HardeningTest, AnUploadShortOfItsExpectedTriangleCountIsRefusedAndNothingIsCommitted) {
  ASSERT_EQ(UploadFloor("lvl", 1.0f), 1u);
  const uint64_t floor_triangles = 10 * 10 * 2;
  struct Case {
    uint64_t expected;
    int chunks;
    std::string message;
  };
  for (const Case& c :
       {Case{3 * floor_triangles, 2,
             "the upload ended with 400 triangles but header.expected_triangle_count is 600"},
        Case{floor_triangles, 2,
             "chunks[1] brings the upload to 400 triangles, more than "
             "header.expected_triangle_count 200"}}) {
    grpc::ClientContext context;
    SetDeadline(&context, 30000);
    pb::LevelInfo info;
    auto writer = levels_->UploadLevel(&context, &info);
    writer->Write(Header("lvl", c.expected));
    for (int i = 0; i < c.chunks; ++i) writer->Write(FloorChunk(5.0f));
    writer->WritesDone();
    const grpc::Status status = writer->Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << c.expected;
    EXPECT_THAT(status.error_message(), HasSubstr(c.message));
    EXPECT_THAT(status.error_message(), HasSubstr("nothing was committed"));
  }
  EXPECT_EQ(ListedVersion("lvl"), 1u);
  EXPECT_NEAR(GroundY("lvl"), 1.0f, 1e-4f);

  // Met exactly: committed as the next version.
  grpc::ClientContext context;
  SetDeadline(&context, 30000);
  pb::LevelInfo info;
  auto writer = levels_->UploadLevel(&context, &info);
  writer->Write(Header("lvl", 2 * floor_triangles));
  writer->Write(FloorChunk(5.0f));
  writer->Write(FloorChunk(5.0f));
  writer->WritesDone();
  ASSERT_TRUE(writer->Finish().ok());
  EXPECT_EQ(info.version(), 2u);
  EXPECT_EQ(info.triangle_count(), 2 * floor_triangles);
  EXPECT_NEAR(GroundY("lvl"), 5.0f, 1e-4f);
}

// Ten open uploads that each claim 50M triangles (600 MB of indices apiece if reserved from the
// claim) hold only what they sent. Generous bounds: the claims together are 6 GB.
TEST_F(HardeningTest, OpenUploadsClaimingHugeTriangleCountsReserveOnlyWhatHasArrived) {
  const uint64_t vm_before = ProcStatusBytes("VmSize");
  const uint64_t rss_before = ProcStatusBytes("VmRSS");
  ASSERT_GT(vm_before, 0u);
  constexpr int kUploads = 10;
  struct Open {
    grpc::ClientContext context;
    pb::LevelInfo info;
    std::unique_ptr<grpc::ClientWriter<pb::UploadLevelChunk>> writer;
  };
  std::vector<std::unique_ptr<Open>> uploads;
  for (int i = 0; i < kUploads; ++i) {
    auto open = std::make_unique<Open>();
    SetDeadline(&open->context, 60000);
    open->writer = levels_->UploadLevel(&open->context, &open->info);
    ASSERT_TRUE(open->writer->Write(Header("huge" + std::to_string(i), 50'000'000)));
    ASSERT_TRUE(open->writer->Write(FloorChunk(0.0f)));
    uploads.push_back(std::move(open));
  }
  ASSERT_TRUE(WaitUntil([&] { return stats().active_uploads.load() == kUploads; }));
  // Every upload has received its chunk: bytes held by ten uploads of 200 triangles each.
  ASSERT_TRUE(WaitUntil([&] {
    return stats().upload_bytes_held.load() >= kUploads * static_cast<int64_t>(200 * 3 * 4);
  }));
  EXPECT_LT(stats().upload_bytes_held.load(), 1 << 20);
  const uint64_t vm_after = ProcStatusBytes("VmSize");
  const uint64_t rss_after = ProcStatusBytes("VmRSS");
  std::printf("VmSize %+.1f MB, VmRSS %+.1f MB with %d open uploads claiming 50M triangles\n",
              (static_cast<double>(vm_after) - vm_before) / 1e6,
              (static_cast<double>(rss_after) - rss_before) / 1e6, kUploads);
  // Slack for the server's ten handler threads (stacks, malloc arenas).
  EXPECT_LT(vm_after, vm_before + (2ull << 30)) << "virtual memory follows the claims";
  EXPECT_LT(rss_after, rss_before + (256ull << 20));
  for (auto& open : uploads) open->context.TryCancel();
  for (auto& open : uploads) open->writer->Finish();
  EXPECT_TRUE(WaitUntil([&] { return stats().active_uploads.load() == 0; }));
  EXPECT_EQ(stats().upload_bytes_held.load(), 0);
  EXPECT_EQ(ListLevels().levels_size(), 1);  // only the demo level
}

TEST_F(HardeningTest, AHundredThousandCharacterPathGivesABoundedMessageThatQuotesItsStart) {
  std::string path;
  while (path.size() < 100'000) path += "very-long-folder-name/";
  path += "floor.obj";
  pb::LevelInfo info;
  const grpc::Status status = Load("long", path, &info);
  EXPECT_NE(status.error_code(), grpc::StatusCode::OK);
  EXPECT_LE(status.error_message().size(), 1024u);
  EXPECT_THAT(status.error_message(), HasSubstr("'very-long-folder-name/very-long-folder-name/"));
  EXPECT_THAT(status.error_message(), HasSubstr("more bytes)"));
}

TEST_F(HardeningTest, AHundredThousandCharacterLevelIdGivesABoundedMessage) {
  const std::string id(100'000, 'x');
  pb::RayHit hit;
  const grpc::Status raycast = RaycastDown(id, 0, 1, 0, &hit);
  EXPECT_EQ(raycast.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_LE(raycast.error_message().size(), 1024u);
  EXPECT_THAT(raycast.error_message(), StartsWith("level 'xxxxxxxxxx"));

  grpc::ClientContext context;
  SetDeadline(&context);
  pb::UnloadLevelRequest request;
  request.set_level_id(id);
  pb::UnloadLevelResponse response;
  const grpc::Status unload = levels_->UnloadLevel(&context, request, &response);
  EXPECT_EQ(unload.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_LE(unload.error_message().size(), 1024u);
}

TEST_F(HardeningTest, AnObjWithAHugeNumberGivesABoundedMessageNamingTheLine) {
  // A 10 MB number: far beyond the float range, and beyond any client's metadata limit if the
  // message repeated it.
  assets_.Write("huge.obj", "v 0 0 0\nv 1" + std::string(10'000'000, '0') + " 0 0\nv 0 0 1\n");
  pb::LevelInfo info;
  const grpc::Status status = Load("huge", "huge.obj", &info);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_LE(status.error_message().size(), 1024u);
  EXPECT_THAT(status.error_message(), StartsWith("huge.obj:2: vertex 2 coordinate '10000"));
  EXPECT_THAT(status.error_message(), HasSubstr("more bytes)' is beyond the float range"));

  assets_.Write("bad.obj",
                "v 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 " + std::string(1'000'000, '7') + "x\n");
  const grpc::Status bad = Load("bad", "bad.obj", &info);
  EXPECT_EQ(bad.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_LE(bad.error_message().size(), 1024u);
  EXPECT_THAT(bad.error_message(), StartsWith("bad.obj:4: bad vertex reference '777"));
}

TEST_F(HardeningTest, APathWithANulIsRefusedRatherThanCutAtTheNul) {
  assets_.Write("floor.obj", "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nf 1 2 3\n");
  pb::LevelInfo info;
  const grpc::Status status = Load("nul", std::string("floor.obj\0.glb", 14), &info);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("'floor.obj\\0.glb' holds a NUL byte at offset 9"));
  EXPECT_EQ(ListedVersion("nul"), 0u);
  ASSERT_TRUE(Load("nul", "floor.obj", &info).ok());  // the same file by its real name loads
}

// Files of zeros tens of MB long (sparse, so the disk is not filled) are refused from their
// first bytes: the message says how little of the file was read.
TEST_F(HardeningTest, AFileOfZerosIsRefusedFromItsFirstBytes) {
  constexpr uint64_t kBytes = 48ull << 20;
  for (const char* name : {"zeros.obj", "zeros.glb", "zeros.gltf"}) {
    const std::filesystem::path file = assets_.Write(name, "");
    std::filesystem::resize_file(file, kBytes);
    pb::LevelInfo info;
    const grpc::Status status = Load("zeros", name, &info);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << name;
    EXPECT_THAT(status.error_message(), StartsWith(name));
    EXPECT_THAT(status.error_message(),
                HasSubstr("(refused after reading its first 65536 of 50331648 bytes)"));
  }
  EXPECT_EQ(ListedVersion("zeros"), 0u);
}

// A text head followed by zeros: refused at the block where the zeros begin, the rest unread.
TEST_F(HardeningTest, AnObjThatTurnsIntoZerosIsRefusedWhereTheyBegin) {
  std::string head;
  size_t lines = 0;
  for (; head.size() < 100'000; ++lines) head += "# a comment line that is plain text\n";
  const std::filesystem::path file = assets_.Write("late.obj", head);
  constexpr uint64_t kBytes = 48ull << 20;
  std::filesystem::resize_file(file, kBytes);
  pb::LevelInfo info;
  const grpc::Status status = Load("late", "late.obj", &info);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(),
              StartsWith("late.obj:" + std::to_string(lines + 1) +
                         ": binary data, not OBJ text (NUL byte at file offset " +
                         std::to_string(head.size())));
  // The first block (64 KiB) and one more (4 MiB): far less than the file.
  EXPECT_THAT(status.error_message(),
              HasSubstr("(refused after reading its first " + std::to_string(65536 + (4 << 20)) +
                        " of 50331648 bytes)"));
}

}  // namespace
}  // namespace footfall::testing
