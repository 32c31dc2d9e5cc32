// Many sessions at once against one real server: 50 concurrent sessions of 20 characters for a
// bounded time, all answered without errors, and per-stream state kept apart even though every
// session uses the same character ids.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "footfall/client.h"
#include "tests/client/frames.h"
#include "tests/client/server_process.h"

namespace footfall::testing {
namespace {

using std::chrono::milliseconds;

constexpr int kSessions = 50;
constexpr int kCharacters = 20;
constexpr auto kRunTime = std::chrono::seconds(2);

struct SessionReport {
  uint64_t frames = 0;
  uint64_t failures = 0;
  uint64_t character_errors = 0;
  uint64_t unlocked_after_first = 0;
  uint64_t misplaced = 0;  // a foot pinned away from this session's own spot
  std::string first_failure;
  SessionStats stats;
};

// Session k stands its characters 100..119 at x = 3 k: the same ids on every stream, different
// spots. The animated feet drift slowly (2 cm over the run, under the release distance), so a
// locked foot shows the pin it took: if streams shared per-character state, a session's feet
// would be pinned at another session's spot, metres away.
void RunSession(Client* client, int k, std::chrono::steady_clock::time_point until,
                SessionReport* report) {
  SessionOptions options;
  options.level_id = "floor";
  auto session = client->OpenSession(options);
  if (!session.ok()) {
    report->failures = 1;
    report->first_failure = session.status().ToString();
    return;
  }
  const float spot_x = 3.0f * static_cast<float>(k);
  CorrectionFrame answer;
  for (uint64_t id = 1; std::chrono::steady_clock::now() < until; ++id) {
    PoseFrame frame = CrowdFrame("", kCharacters, 0.0f, 100, spot_x);
    frame.frame_id = id;
    frame.time_s = static_cast<double>(id) / 60.0;
    const float drift = std::min(0.02f, 0.0001f * static_cast<float>(id));
    for (CharacterPose& c : frame.characters) {
      for (FootPose& f : c.feet) f.ankle_position.x += drift;
    }
    const Status status = (*session)->Correct(frame, milliseconds(10000), &answer);
    ++report->frames;
    if (!status.ok() || answer.frame_id != id || answer.characters.size() != kCharacters) {
      if (report->failures++ == 0) report->first_failure = status.ToString();
      continue;
    }
    for (const CharacterCorrection& c : answer.characters) {
      report->character_errors += !c.error.empty();
      for (const FootCorrection& f : c.feet) {
        if (id > 1 && !f.locked) ++report->unlocked_after_first;
        if (std::abs(f.ik_position.x - spot_x) > 0.05f) ++report->misplaced;
      }
    }
  }
  report->stats = (*session)->Stats();
}

TEST(Concurrency, FiftySessionsOfTwentyCharactersAreAllAnsweredAndKeepTheirOwnState) {
  ServerProcess server;
  ASSERT_FALSE(server.address().empty()) << server.log();
  auto client = Client::Connect(server.address(), TestClientOptions());
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  ASSERT_TRUE((*client)->UploadLevel(FloorLevel("floor", 0.0f, 200.0f)).ok());

  std::vector<SessionReport> reports(kSessions);
  std::vector<std::thread> threads;
  const auto until = std::chrono::steady_clock::now() + kRunTime;
  for (int k = 0; k < kSessions; ++k) {
    threads.emplace_back(RunSession, client->get(), k, until, &reports[k]);
  }
  for (std::thread& t : threads) t.join();

  uint64_t total = 0;
  for (int k = 0; k < kSessions; ++k) {
    const SessionReport& r = reports[k];
    SCOPED_TRACE("session " + std::to_string(k));
    EXPECT_GT(r.frames, 1u);
    EXPECT_EQ(r.failures, 0u) << r.first_failure;
    EXPECT_EQ(r.character_errors, 0u);
    EXPECT_EQ(r.unlocked_after_first, 0u);
    EXPECT_EQ(r.misplaced, 0u);
    EXPECT_EQ(r.stats.frames_answered, r.frames);
    EXPECT_EQ(r.stats.frames_skipped() + r.stats.frames_lost, 0u);
    total += r.frames;
  }
  std::printf("%d sessions x %d characters: %llu frames answered in %lld ms\n", kSessions,
              kCharacters, static_cast<unsigned long long>(total),
              static_cast<long long>(std::chrono::duration_cast<milliseconds>(kRunTime).count()));
}

}  // namespace
}  // namespace footfall::testing
