// Hardening (issue 11) through a real server on a real port: messages quote bounded input, a
// path with a NUL is refused, and a level file that is not what its name says is refused from
// its first bytes.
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

class HardeningTest : public ServerTest {
 protected:
  // The version ListLevels shows for `level_id`, 0 when it is not listed.
  uint64_t ListedVersion(const std::string& level_id) {
    const pb::ListLevelsResponse levels = ListLevels();
    for (const pb::LevelInfo& info : levels.levels()) {
      if (info.level_id() == level_id) return info.version();
    }
    return 0;
  }
};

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
