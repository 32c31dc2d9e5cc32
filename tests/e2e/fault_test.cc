// Faults: the server process is killed (SIGKILL) mid-session and started again on the same port;
// the engine's calls never block, the last correction fades to weight 0, the session reconnects
// and answers resume. A client that vanishes mid-stream (its process killed, or its Session
// destroyed) frees its per-stream state on the server.
//
// The in-process server below and the client share one process, so this binary links the static
// build of the client (one copy of the generated protos).
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "footfall/client.h"
#include "footfall/v1/level.grpc.pb.h"
#include "server/service/server.h"
#include "tests/client/frames.h"
#include "tests/client/server_process.h"

namespace footfall::testing {
namespace {

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// The demo level's flat lane (z = 0, ground y = 0): always served by a fresh footfall-server.
PoseFrame DemoFrame() {
  PoseFrame frame = CrowdFrame("demo", 4, 0.0f, 100, 2.0f);
  return frame;
}

// An engine loop at 100 Hz whose every Submit and Latest is timed.
class EngineLoop {
 public:
  explicit EngineLoop(Session* session) : session_(session) {}

  // Runs frames until `done(latest)` is true or `timeout` passes; returns whether done was met.
  template <typename Done>
  bool RunUntil(Done done, milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      if (done(Step())) return true;
      std::this_thread::sleep_for(milliseconds(10));
    }
    return false;
  }
  LatestStatus Step() {
    frame_.time_s += 0.01;
    auto t0 = Clock::now();
    last_submitted_ = session_->Submit(frame_);
    auto t1 = Clock::now();
    const LatestStatus latest = session_->Latest(&answer_);
    auto t2 = Clock::now();
    max_submit_ms_ = std::max(max_submit_ms_, Ms(t1 - t0));
    max_latest_ms_ = std::max(max_latest_ms_, Ms(t2 - t1));
    return latest;
  }
  const CorrectionFrame& answer() const { return answer_; }
  uint64_t last_submitted() const { return last_submitted_; }
  double max_submit_ms() const { return max_submit_ms_; }
  double max_latest_ms() const { return max_latest_ms_; }

 private:
  Session* session_;
  PoseFrame frame_ = DemoFrame();
  CorrectionFrame answer_;
  double max_submit_ms_ = 0.0, max_latest_ms_ = 0.0;
  uint64_t last_submitted_ = 0;
};

TEST(Faults, AKilledServerFadesTheFeetOutAndARestartedOneIsReconnectedWithoutEverBlocking) {
  ServerProcess server;
  ASSERT_FALSE(server.address().empty()) << server.log();
  ClientOptions client_options = TestClientOptions();
  client_options.reconnect_min = milliseconds(50);
  client_options.reconnect_max = milliseconds(400);
  auto client = Client::Connect(server.address(), client_options);
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  SessionOptions options;
  options.fade_time = milliseconds(300);
  options.stale_after = milliseconds(100);
  options.reconnect_min = milliseconds(50);
  options.reconnect_max = milliseconds(400);
  auto session = (*client)->OpenSession(options);
  ASSERT_TRUE(session.ok());
  EngineLoop loop(session->get());

  // Live: answers at full weight.
  ASSERT_TRUE(loop.RunUntil(
      [](const LatestStatus& s) { return s.connected && s.available && s.weight_scale == 1.0f; },
      milliseconds(10000)));
  const float live_weight = loop.answer().characters.at(0).feet.at(0).position_weight;
  ASSERT_GT(live_weight, 0.5f);

  // Killed: Latest keeps answering with the last correction, fading to weight 0.
  const uint64_t submitted_before_kill = loop.last_submitted();
  server.Kill();
  const auto killed_at = Clock::now();
  float previous_scale = 1.0f;
  bool saw_partial_fade = false, saw_zero = false;
  while (Clock::now() - killed_at < milliseconds(700)) {
    const LatestStatus s = loop.Step();
    ASSERT_TRUE(s.available);
    // Answers already on their way may still land, but nothing submitted after the kill.
    ASSERT_LE(s.frame_id, submitted_before_kill);
    ASSERT_LE(s.weight_scale, previous_scale);  // never back up while the server is away
    previous_scale = s.weight_scale;
    const float weight = loop.answer().characters.at(0).feet.at(0).position_weight;
    EXPECT_NEAR(weight, live_weight * s.weight_scale, 1e-5f);
    if (s.weight_scale > 0.0f && s.weight_scale < 1.0f) saw_partial_fade = true;
    if (s.weight_scale == 0.0f) {
      saw_zero = true;
      EXPECT_FALSE(s.connected);
      EXPECT_GE(s.age_s, 0.3);  // at least the fade time after the last answer
    }
    std::this_thread::sleep_for(milliseconds(10));
  }
  EXPECT_TRUE(saw_partial_fade) << "the weights fade over fade_time, they do not pop";
  EXPECT_TRUE(saw_zero) << "weight 0 once the fade time has passed";

  // Restarted on the same port: the session reconnects and answers come again at full weight.
  ASSERT_TRUE(server.Restart()) << server.log();
  const uint64_t before_restart = loop.last_submitted();
  ASSERT_TRUE(loop.RunUntil(
      [&](const LatestStatus& s) {
        return s.connected && s.frame_id > before_restart && s.weight_scale == 1.0f;
      },
      milliseconds(15000)))
      << server.log();
  const SessionStats stats = (*session)->Stats();
  EXPECT_GE(stats.reconnects, 1u);
  EXPECT_GE(stats.streams_started, 2u);
  EXPECT_TRUE(stats.connected);

  // A bound on blocking, not a benchmark: neither call ever waits for the network.
  EXPECT_LT(loop.max_latest_ms(), 50.0);
  EXPECT_LT(loop.max_submit_ms(), 50.0);
  std::printf("max Latest %.3f ms, max Submit %.3f ms, %llu reconnects, %llu frames lost\n",
              loop.max_latest_ms(), loop.max_submit_ms(),
              static_cast<unsigned long long>(stats.reconnects),
              static_cast<unsigned long long>(stats.frames_lost));
}

// Correct on a dead server returns within its deadline (it never waits for a reconnect).
TEST(Faults, CorrectOnAKilledServerReturnsWithinItsDeadline) {
  ServerProcess server;
  ASSERT_FALSE(server.address().empty()) << server.log();
  auto client = Client::Connect(server.address(), TestClientOptions());
  ASSERT_TRUE(client.ok());
  auto session = (*client)->OpenSession({});
  ASSERT_TRUE(session.ok());
  CorrectionFrame answer;
  ASSERT_TRUE((*session)->Correct(DemoFrame(), milliseconds(5000), &answer).ok());
  server.Kill();
  const auto start = Clock::now();
  const Status status = (*session)->Correct(DemoFrame(), milliseconds(500), &answer);
  EXPECT_FALSE(status.ok());
  EXPECT_TRUE(status.code() == StatusCode::kUnavailable ||
              status.code() == StatusCode::kDeadlineExceeded)
      << status.ToString();
  EXPECT_LT(Ms(Clock::now() - start), 2000.0);
}

class InProcessServer : public ::testing::Test {
 protected:
  void SetUp() override {
    service::ServerOptions options;
    options.listen = "127.0.0.1:0";
    options.threads = 2;
    auto server = service::Server::Start(options);
    ASSERT_TRUE(server.ok()) << server.status().message();
    server_ = std::move(*server);
  }
  void TearDown() override {
    if (server_) server_->Shutdown();
  }
  // Waits (at most `timeout`) until the server has `count` streams open.
  bool WaitForStreams(int64_t count, milliseconds timeout = milliseconds(10000)) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      if (server_->placement_stats().active_streams.load() == count) return true;
      std::this_thread::sleep_for(milliseconds(10));
    }
    return false;
  }
  std::unique_ptr<service::Server> server_;
};

TEST_F(InProcessServer, AClientProcessKilledMidStreamFreesItsSessionOnTheServer) {
  ScratchDir dir;
  ChildProcess demo(BinDir() / "footfall-demo",
                    {"--server", server_->address(), "--seconds", "60", "--characters", "4"},
                    dir.path() / "demo.log");
  ASSERT_TRUE(WaitForStreams(1)) << demo.Output();
  // Answers flow before the client vanishes.
  const uint64_t answered = server_->placement_stats().frames_answered.load();
  std::this_thread::sleep_for(milliseconds(100));
  EXPECT_GT(server_->placement_stats().frames_answered.load(), answered);
  demo.Kill();
  EXPECT_TRUE(WaitForStreams(0)) << "the server still holds the vanished client's stream";
}

TEST_F(InProcessServer, ADestroyedSessionFreesItsStreamOnTheServer) {
  auto client = Client::Connect(server_->address(), TestClientOptions());
  ASSERT_TRUE(client.ok());
  auto session = (*client)->OpenSession({});
  ASSERT_TRUE(session.ok());
  CorrectionFrame answer;
  ASSERT_TRUE((*session)->Correct(DemoFrame(), milliseconds(5000), &answer).ok());
  ASSERT_TRUE(WaitForStreams(1));
  session->reset();  // mid-stream, no goodbye
  EXPECT_TRUE(WaitForStreams(0));
}

// A 20 m square floor at height `y_m`: two triangles.
Mesh Floor(float y_m) {
  Mesh mesh;
  mesh.positions = {-10, y_m, -10, 10, y_m, -10, 10, y_m, 10, -10, y_m, 10};
  mesh.indices = {0, 2, 1, 0, 3, 2};
  return mesh;
}

// The version ListLevels shows for `level_id` (0: not listed).
uint64_t ListedVersion(Client& client, const std::string& level_id) {
  auto levels = client.ListLevels(milliseconds(5000));
  EXPECT_TRUE(levels.ok()) << levels.status().ToString();
  if (!levels.ok()) return 0;
  for (const LevelInfo& info : levels.value()) {
    if (info.level_id == level_id) return info.version;
  }
  return 0;
}

// The open files of process `pid`.
size_t OpenFds(pid_t pid) {
  size_t count = 0;
  for ([[maybe_unused]] const auto& entry :
       std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd")) {
    ++count;
  }
  return count;
}

TEST_F(InProcessServer, AClientProcessKilledMidUploadCommitsNothingAndFreesItsUploadAtOnce) {
  auto client = Client::Connect(server_->address(), TestClientOptions());
  ASSERT_TRUE(client.ok());
  UploadLevelRequest good;
  good.level_id = "lvl";
  good.meshes.push_back(Floor(1.0f));
  auto v1 = (*client)->UploadLevel(good);
  ASSERT_TRUE(v1.ok()) << v1.status().ToString();
  ASSERT_EQ(v1.value().version, 1u);

  // A second client replaces "lvl" with a floor at 5 m, and is killed before it finishes.
  ScratchDir dir;
  ChildProcess child(BinDir() / "footfall-test-upload-child",
                     {"--server", server_->address(), "--level", "lvl", "--chunks", "20"},
                     dir.path() / "upload.log");
  const service::LevelStats& stats = server_->level_stats();
  const auto until = [](auto done) {
    const auto deadline = Clock::now() + milliseconds(10000);
    while (!done() && Clock::now() < deadline) std::this_thread::sleep_for(milliseconds(5));
    return done();
  };
  // 20 chunks of 200 triangles have arrived (at least 48 KB of indices and positions).
  ASSERT_TRUE(until([&] { return stats.upload_bytes_held.load() >= 20 * 200 * 12; }))
      << child.Output();
  ASSERT_EQ(stats.active_uploads.load(), 1);
  child.Kill();

  EXPECT_TRUE(until([&] { return stats.active_uploads.load() == 0; }))
      << "the server still holds the killed client's upload";
  EXPECT_EQ(stats.upload_bytes_held.load(), 0);
  EXPECT_EQ(stats.uploads_abandoned.load(), 1u);
  EXPECT_EQ(stats.uploads_committed.load(), 1u);  // only the good one
  EXPECT_EQ(ListedVersion(**client, "lvl"), 1u);
  auto hit = (*client)->Raycast("lvl", {Ray{{0.5f, 50.0f, 0.5f}, {0, -1, 0}, 100.0f, {}}});
  ASSERT_TRUE(hit.ok()) << hit.status().ToString();
  EXPECT_EQ(hit.value().level_version, 1u);
  ASSERT_TRUE(hit.value().hits.at(0).hit);
  EXPECT_NEAR(hit.value().hits.at(0).distance_m, 49.0f, 1e-4f);  // the old floor at 1 m
}

// SIGTERM while uploads are open: the server cancels them (nothing committed) and exits 0
// within 2 s instead of waiting for clients that are still sending.
TEST(Faults, SigtermWithUploadsOpenExitsZeroWithinTwoSecondsAndCommitsNothing) {
  ServerProcess server;
  ASSERT_FALSE(server.address().empty()) << server.log();
  std::vector<std::unique_ptr<ChildProcess>> uploads;
  ScratchDir dir;
  for (const char* id : {"demo", "new-a", "new-b"}) {
    uploads.push_back(std::make_unique<ChildProcess>(
        BinDir() / "footfall-test-upload-child",
        std::vector<std::string>{"--server", server.address(), "--level", id, "--chunks", "5"},
        dir.path() / (std::string(id) + ".log")));
  }
  // Each child has sent its chunks (it says so once Write returned for all of them).
  const auto deadline = Clock::now() + milliseconds(10000);
  for (auto& upload : uploads) {
    while (upload->Output().find("sent 5 chunks") == std::string::npos && Clock::now() < deadline) {
      std::this_thread::sleep_for(milliseconds(10));
    }
    ASSERT_NE(upload->Output().find("sent 5 chunks"), std::string::npos) << upload->Output();
  }
  std::this_thread::sleep_for(milliseconds(200));  // for the last chunks to reach the server

  const auto signalled = Clock::now();
  server.Signal(SIGTERM);
  const std::optional<int> exit_code = server.WaitForExit(milliseconds(2000));
  const std::string log = server.log();
  ASSERT_TRUE(exit_code.has_value()) << "still running 2 s after SIGTERM\n" << log;
  EXPECT_EQ(*exit_code, 0) << log;
  std::printf("exited %.0f ms after SIGTERM\n", Ms(Clock::now() - signalled));
  EXPECT_EQ(log.find("uploaded"), std::string::npos) << log;
  size_t abandoned = 0;
  for (size_t at = log.find("abandoned"); at != std::string::npos;
       at = log.find("abandoned", at + 1)) {
    ++abandoned;
  }
  EXPECT_EQ(abandoned, 3u) << log;
}

// 1,000 connections opened, used once and closed: the server still answers and holds no more
// file descriptors than before (slack for its own housekeeping).
TEST(Faults, AThousandConnectionsOpenedAndClosedLeakNoFileDescriptors) {
  ServerProcess server;
  ASSERT_FALSE(server.address().empty()) << server.log();
  const auto list = [&](const std::shared_ptr<grpc::Channel>& channel) {
    auto stub = ::footfall::v1::LevelService::NewStub(channel);
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    ::footfall::v1::ListLevelsResponse response;
    return stub->ListLevels(&context, {}, &response);
  };
  // One connection first, so the baseline holds whatever the first call allocates for good.
  ASSERT_TRUE(list(grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials())).ok());
  const size_t fds_before = OpenFds(server.pid());
  for (int i = 0; i < 1000; ++i) {
    // A local subchannel pool: every channel opens its own TCP connection.
    grpc::ChannelArguments args;
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
    auto channel =
        grpc::CreateCustomChannel(server.address(), grpc::InsecureChannelCredentials(), args);
    const grpc::Status status = list(channel);
    ASSERT_TRUE(status.ok()) << "connection " << i << ": " << status.error_message();
  }
  // The server closes each connection when it sees the client's close; give it a moment.
  size_t fds_after = OpenFds(server.pid());
  const auto deadline = Clock::now() + milliseconds(10000);
  while (fds_after > fds_before + 16 && Clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(50));
    fds_after = OpenFds(server.pid());
  }
  std::printf("server fds: %zu before, %zu after 1000 connections\n", fds_before, fds_after);
  EXPECT_LE(fds_after, fds_before + 16);
  EXPECT_TRUE(list(grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials())).ok());
}

}  // namespace
}  // namespace footfall::testing
