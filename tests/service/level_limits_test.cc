// The level limits: --max-concurrent-uploads, --max-concurrent-loads, --upload-max-open-s,
// --upload-max-idle-s and --max-level-bytes. Over a limit a call is refused (or ended) with
// RESOURCE_EXHAUSTED naming the limit and its value, nothing of it is committed, the old version
// of its level stays served, and once the call has ended its place is free again.
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "tests/service/test_server.h"

namespace footfall::testing {
namespace {

using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

// A flat square of `cells` x `cells` quads (2 triangles each) at height `y_m`, 20 m wide,
// centred on the origin, as one mesh chunk.
pb::UploadLevelChunk FloorChunk(float y_m, int cells = 10) {
  pb::UploadLevelChunk chunk;
  pb::MeshChunk* mesh = chunk.mutable_mesh();
  const int n = cells + 1;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      mesh->add_positions(-10.0f + 20.0f * i / cells);
      mesh->add_positions(y_m);
      mesh->add_positions(-10.0f + 20.0f * j / cells);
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

// The same floor as OBJ text.
std::string FloorObj(int cells) {
  std::string obj;
  const int n = cells + 1;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      obj += "v " + std::to_string(-10.0f + 20.0f * i / cells) + " 0 " +
             std::to_string(-10.0f + 20.0f * j / cells) + "\n";
    }
  }
  for (int i = 0; i < cells; ++i) {
    for (int j = 0; j < cells; ++j) {
      // OBJ indices count from 1.
      const int a = i * n + j + 1, b = (i + 1) * n + j + 1, c = (i + 1) * n + j + 2,
                d = i * n + j + 2;
      obj += "f " + std::to_string(a) + " " + std::to_string(b) + " " + std::to_string(c) + "\n";
      obj += "f " + std::to_string(a) + " " + std::to_string(c) + " " + std::to_string(d) + "\n";
    }
  }
  return obj;
}

pb::UploadLevelChunk Header(const std::string& level_id) {
  pb::UploadLevelChunk chunk;
  chunk.mutable_header()->set_level_id(level_id);
  return chunk;
}

// An upload in progress: its header has been sent.
struct OpenUpload {
  grpc::ClientContext context;
  pb::LevelInfo info;
  std::unique_ptr<grpc::ClientWriter<pb::UploadLevelChunk>> writer;
};

class LevelLimitsTest : public ServerTest {
 protected:
  void Configure(service::ServerOptions* options) override {
    options->demo_level = false;
    options->limits.max_concurrent_uploads = 2;
    options->limits.max_concurrent_loads = 1;
    options->limits.upload_max_idle_s = 30.0;
    options->limits.upload_max_open_s = 600.0;
    options->limits.max_level_bytes = kMaxLevelBytes;
  }

  // Far more than a 10-cell floor (some tens of kB), far less than a 300-cell one (some MB).
  static constexpr uint64_t kMaxLevelBytes = 2 << 20;

  std::unique_ptr<OpenUpload> Open(const std::string& level_id) {
    auto open = std::make_unique<OpenUpload>();
    SetDeadline(&open->context, 30000);
    open->writer = levels_->UploadLevel(&open->context, &open->info);
    open->writer->Write(Header(level_id));
    return open;
  }

  // Sends a floor at `y_m`, half-closes and returns the final status.
  grpc::Status Complete(OpenUpload* open, float y_m, int cells = 10) {
    open->writer->Write(FloorChunk(y_m, cells));
    open->writer->WritesDone();
    return open->writer->Finish();
  }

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
    const grpc::Status status = RaycastDown(level_id, 0.3f, 50.0f, 0.2f, &hit);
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

TEST_F(LevelLimitsTest, AnUploadBeyondMaxConcurrentUploadsIsRefusedAndEndingOneFreesItsPlace) {
  auto first = Open("a");
  auto second = Open("b");
  ASSERT_TRUE(WaitUntil([&] { return stats().active_uploads.load() == 2; }));

  auto third = Open("c");
  const grpc::Status refused = Complete(third.get(), 1.0f);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(refused.error_message(), HasSubstr("max_concurrent_uploads 2"));
  EXPECT_EQ(ListedVersion("c"), 0u);

  const grpc::Status done = Complete(first.get(), 1.0f);
  ASSERT_TRUE(done.ok()) << done.error_message();
  ASSERT_TRUE(WaitUntil([&] { return stats().active_uploads.load() == 1; }));
  auto fourth = Open("c");
  const grpc::Status admitted = Complete(fourth.get(), 2.0f);
  EXPECT_TRUE(admitted.ok()) << admitted.error_message();
  EXPECT_NEAR(GroundY("c"), 2.0f, 1e-3f);
  EXPECT_TRUE(Complete(second.get(), 1.0f).ok());
}

TEST_F(LevelLimitsTest, ALoadBeyondMaxConcurrentLoadsIsRefusedAndTheSlotFreesWhenItEnds) {
  // A floor large enough that its load (parse and build) lasts well beyond one more call.
  assets_.Write("large.obj", FloorObj(800));
  assets_.Write("small.obj", FloorObj(2));
  auto large = std::async(std::launch::async, [&] {
    pb::LevelInfo info;
    return Load("large", "large.obj", &info);
  });
  ASSERT_TRUE(WaitUntil([&] { return stats().active_loads.load() == 1; }));
  pb::LevelInfo info;
  const grpc::Status refused = Load("small", "small.obj", &info);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << refused.error_message();
  EXPECT_THAT(refused.error_message(), HasSubstr("max_concurrent_loads 1"));

  // The large floor is over --max-level-bytes: refused too, and that frees its slot as well.
  const grpc::Status large_status = large.get();
  EXPECT_EQ(large_status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(large_status.error_message(), HasSubstr("max_level_bytes"));
  ASSERT_TRUE(WaitUntil([&] { return stats().active_loads.load() == 0; }));
  const grpc::Status admitted = Load("small", "small.obj", &info);
  EXPECT_TRUE(admitted.ok()) << admitted.error_message();
  EXPECT_EQ(ListedVersion("large"), 0u);
}

class UploadMaxIdleTest : public LevelLimitsTest {
 protected:
  void Configure(service::ServerOptions* options) override {
    LevelLimitsTest::Configure(options);
    options->limits.upload_max_idle_s = 1.0;
  }
};

TEST_F(UploadMaxIdleTest, AnUploadThatSendsNothingForUploadMaxIdleSIsEndedAndCommitsNothing) {
  auto good = Open("lvl");
  ASSERT_TRUE(Complete(good.get(), 1.0f).ok());

  const auto start = Clock::now();
  auto idle = Open("lvl");
  idle->writer->Write(FloorChunk(5.0f));
  // No half-close: the client holds the stream open and sends nothing more.
  const grpc::Status ended = idle->writer->Finish();
  const double waited_s = std::chrono::duration<double>(Clock::now() - start).count();
  EXPECT_EQ(ended.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(ended.error_message(), HasSubstr("upload_max_idle_s 1"));
  // Generous bounds: ended by the idle limit, not by the 30 s deadline.
  EXPECT_LT(waited_s, 15.0);

  ASSERT_TRUE(WaitUntil([&] { return stats().active_uploads.load() == 0; }));
  EXPECT_EQ(ListedVersion("lvl"), 1u);
  EXPECT_NEAR(GroundY("lvl"), 1.0f, 1e-3f);
  // Its place is free: the next upload commits.
  auto next = Open("lvl");
  EXPECT_TRUE(Complete(next.get(), 2.0f).ok());
  EXPECT_EQ(ListedVersion("lvl"), 2u);
}

TEST_F(LevelLimitsTest, AnUploadOverMaxLevelBytesIsRefusedAndTheOldLevelStaysServed) {
  auto good = Open("lvl");
  ASSERT_TRUE(Complete(good.get(), 1.0f).ok());
  ASSERT_EQ(ListedVersion("lvl"), 1u);

  auto large = Open("lvl");
  const grpc::Status refused = Complete(large.get(), 3.0f, /*cells=*/300);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(refused.error_message(),
              HasSubstr("max_level_bytes " + std::to_string(kMaxLevelBytes)));
  EXPECT_EQ(ListedVersion("lvl"), 1u);
  EXPECT_NEAR(GroundY("lvl"), 1.0f, 1e-3f);

  // A replace of the same size fits (it counts the difference, not the sum).
  auto replace = Open("lvl");
  EXPECT_TRUE(Complete(replace.get(), 2.0f).ok());
  EXPECT_EQ(ListedVersion("lvl"), 2u);
}

class UploadMaxOpenTest : public LevelLimitsTest {
 protected:
  void Configure(service::ServerOptions* options) override {
    LevelLimitsTest::Configure(options);
    options->limits.upload_max_open_s = 1.0;
  }
};

TEST_F(UploadMaxOpenTest, AnUploadStillSendingAfterUploadMaxOpenSIsEndedAndCommitsNothing) {
  auto good = Open("lvl");
  ASSERT_TRUE(Complete(good.get(), 1.0f).ok());

  auto slow = Open("lvl");
  // One small chunk every 100 ms (never idle) until the server ends the call (at most 10 s).
  const auto give_up = Clock::now() + std::chrono::seconds(10);
  while (Clock::now() < give_up && slow->writer->Write(FloorChunk(5.0f, 1))) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const grpc::Status ended = slow->writer->Finish();
  EXPECT_EQ(ended.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(ended.error_message(), HasSubstr("upload_max_open_s 1"));
  ASSERT_TRUE(WaitUntil([&] { return stats().active_uploads.load() == 0; }));
  EXPECT_EQ(ListedVersion("lvl"), 1u);
  EXPECT_NEAR(GroundY("lvl"), 1.0f, 1e-3f);
}

}  // namespace
}  // namespace footfall::testing
