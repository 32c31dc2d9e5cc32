// Backpressure: an engine that submits ten times faster than answers come back gets the newest
// frames, an exact account of the skipped ones, and neither it nor the server piles frames up.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "footfall/client.h"
#include "tests/client/frames.h"
#include "tests/client/server_process.h"

namespace footfall::testing {
namespace {

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

constexpr int kCharacters = 2000;  // packed; a few milliseconds of solving per frame
constexpr int kFrames = 1500;
constexpr uint64_t kMiB = 1u << 20;

TEST(Backpressure, SubmittingTenTimesFasterThanAnswersKeepsTheNewestAndCountsTheRest) {
  ServerProcess server;
  ASSERT_FALSE(server.address().empty()) << server.log();
  auto client = Client::Connect(server.address(), TestClientOptions());
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  ASSERT_TRUE((*client)->UploadLevel(FloorLevel("floor", 0.0f, 1500.0f)).ok());
  SessionOptions options;
  options.level_id = "floor";
  auto session = (*client)->OpenSession(options);
  ASSERT_TRUE(session.ok());

  // How fast answers come back when the client waits for each one.
  const PoseFrame frame = CrowdFrame("", kCharacters);
  CorrectionFrame answer;
  const auto measure_start = Clock::now();
  constexpr int kMeasured = 10;
  for (int i = 0; i < kMeasured; ++i) {
    ASSERT_TRUE((*session)->Correct(frame, milliseconds(10000), &answer).ok());
  }
  const auto answer_interval = (Clock::now() - measure_start) / kMeasured;
  const auto submit_interval = answer_interval / 10;
  const uint64_t client_before = ResidentBytes();
  const uint64_t server_before = ResidentBytes(server.pid());

  // Submit ten times faster, reading the newest answer every time as an engine would.
  uint64_t last_id = 0, newest_seen = 0;
  auto next = Clock::now();
  for (int i = 0; i < kFrames; ++i) {
    last_id = (*session)->Submit(frame);
    const LatestStatus latest = (*session)->Latest(&answer);
    ASSERT_GE(latest.frame_id, newest_seen);  // never an older answer after a newer one
    newest_seen = latest.frame_id;
    next += submit_interval;
    std::this_thread::sleep_until(next);
  }
  // The last frame is always sent (it is the newest) and answered.
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  while ((*session)->Latest(&answer).frame_id != last_id && Clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(5));
  }
  ASSERT_EQ(answer.frame_id, last_id);
  ASSERT_EQ(answer.characters.size(), static_cast<size_t>(kCharacters));

  const SessionStats stats = (*session)->Stats();
  const uint64_t submitted = kMeasured + kFrames;
  EXPECT_EQ(stats.frames_submitted, submitted);
  EXPECT_EQ(stats.frames_answered + stats.frames_skipped(), submitted);  // every frame accounted
  EXPECT_EQ(stats.frames_lost, 0u);
  EXPECT_GT(stats.frames_skipped(), 0u);
  EXPECT_EQ(stats.frames_sent, stats.frames_answered + stats.frames_skipped_server);
  // Memory: an unbounded queue of these frames (about 250 KiB each) would hold hundreds of MiB.
  const uint64_t client_growth = ResidentBytes() - std::min(ResidentBytes(), client_before);
  const uint64_t server_after = ResidentBytes(server.pid());
  const uint64_t server_growth = server_after - std::min(server_after, server_before);
#if !defined(__SANITIZE_ADDRESS__)  // AddressSanitizer keeps freed memory in quarantine
  EXPECT_LT(client_growth, 64 * kMiB);
#endif
  EXPECT_LT(server_growth, 64 * kMiB);
  std::printf(
      "answers every %.2f ms, submits every %.2f ms: %llu submitted, %llu answered, %llu "
      "skipped here, %llu skipped by the server; memory growth client %llu KiB, server "
      "%llu KiB\n",
      std::chrono::duration<double, std::milli>(answer_interval).count(),
      std::chrono::duration<double, std::milli>(submit_interval).count(),
      static_cast<unsigned long long>(submitted),
      static_cast<unsigned long long>(stats.frames_answered),
      static_cast<unsigned long long>(stats.frames_skipped_local),
      static_cast<unsigned long long>(stats.frames_skipped_server),
      static_cast<unsigned long long>(client_growth / 1024),
      static_cast<unsigned long long>(server_growth / 1024));
}

}  // namespace
}  // namespace footfall::testing
