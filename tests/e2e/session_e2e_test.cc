// Sessions end to end against a real footfall-server process: every frame answered once and in
// order, locks carried across frames, large frames through the packed form, bad frames answered
// with their errors, sticky settings, and a level replaced under a running session.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <thread>

#include "footfall/client.h"
#include "tests/client/frames.h"
#include "tests/client/server_process.h"

namespace footfall::testing {
namespace {

using std::chrono::milliseconds;
using ::testing::HasSubstr;

constexpr milliseconds kDeadline{10000};

class SessionE2eTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(server_.address().empty()) << server_.log();
    auto client = Client::Connect(server_.address(), TestClientOptions());
    ASSERT_TRUE(client.ok()) << client.status().ToString();
    client_ = std::move(*client);
    auto floor = client_->UploadLevel(FloorLevel("floor", 0.0f));
    ASSERT_TRUE(floor.ok()) << floor.status().ToString();
  }
  std::unique_ptr<Session> Open(SessionOptions options = {}) {
    if (options.level_id.empty()) options.level_id = "floor";
    auto session = client_->OpenSession(options);
    EXPECT_TRUE(session.ok()) << session.status().ToString();
    return session.ok() ? std::move(*session) : nullptr;
  }

  ServerProcess server_;
  std::unique_ptr<Client> client_;
};

TEST_F(SessionE2eTest, AThousandFramesOfTenCharactersAreEachAnsweredOnceInOrderAndALockHolds) {
  auto session = Open();
  ASSERT_TRUE(session);
  CorrectionFrame answer;
  std::optional<Vec3> pin;
  constexpr float kSlidePerFrameM = 0.00005f;  // 5 cm over the run: below the 15 cm release
  for (uint64_t id = 1; id <= 1000; ++id) {
    PoseFrame frame = CrowdFrame("", 10);
    frame.frame_id = id;
    frame.time_s = static_cast<double>(id) / 60.0;
    // Character 100's left foot stays planted while its animation slides slowly along +X.
    frame.characters[0].feet[0].ankle_position.x += kSlidePerFrameM * static_cast<float>(id);
    const Status status = session->Correct(frame, kDeadline, &answer);
    ASSERT_TRUE(status.ok()) << "frame " << id << ": " << status.ToString();
    ASSERT_EQ(answer.frame_id, id);
    ASSERT_EQ(answer.characters.size(), 10u);
    for (size_t i = 0; i < 10; ++i) {
      ASSERT_EQ(answer.characters[i].character_id, 100u + i);
      ASSERT_TRUE(answer.characters[i].error.empty()) << answer.characters[i].error;
      ASSERT_EQ(answer.characters[i].feet.size(), 2u);
    }
    const FootCorrection& foot = answer.characters[0].feet[0];
    if (id < 2) continue;  // a lock is taken on a planted foot's first frame on the stream
    ASSERT_TRUE(foot.locked) << "frame " << id;
    if (!pin) pin = foot.ik_position;
    // Pinned: the target stays where the lock was taken while the animation slides away.
    ASSERT_NEAR(foot.ik_position.x, pin->x, 1e-3f) << "frame " << id;
    ASSERT_NEAR(foot.ik_position.z, pin->z, 1e-3f) << "frame " << id;
  }
  const SessionStats stats = session->Stats();
  EXPECT_EQ(stats.frames_submitted, 1000u);
  EXPECT_EQ(stats.frames_answered, 1000u);
  EXPECT_EQ(stats.frames_skipped(), 0u);
  EXPECT_EQ(stats.frames_lost, 0u);
  EXPECT_EQ(stats.reconnects, 0u);
  EXPECT_GT(stats.rtt_p50_ms, 0.0);
  EXPECT_GE(stats.rtt_p99_ms, stats.rtt_p50_ms);
}

// 200 characters go packed (SessionOptions::packed_min_characters 64) and 200 through a session
// that never packs: the corrections are the same, character by character and foot by foot.
TEST_F(SessionE2eTest, LargeFramesTravelPackedAndComeBackLikeNestedOnes) {
  auto packed = Open();
  SessionOptions never;
  never.packed_min_characters = 0;
  auto nested = Open(never);
  ASSERT_TRUE(packed && nested);
  PoseFrame frame = CrowdFrame("", 200);
  frame.characters[7].feet[1].toe_position = Vec3{0.13f, 0.03f, 4.3f};
  frame.characters[9].feet[0].contact_weight.reset();  // derived by the server
  CorrectionFrame a, b;
  ASSERT_TRUE(packed->Correct(frame, kDeadline, &a).ok());
  ASSERT_TRUE(nested->Correct(frame, kDeadline, &b).ok());
  ASSERT_EQ(a.characters.size(), 200u);
  ASSERT_EQ(b.characters.size(), 200u);
  for (size_t i = 0; i < 200; ++i) {
    ASSERT_EQ(a.characters[i].character_id, b.characters[i].character_id);
    ASSERT_EQ(a.characters[i].feet.size(), 2u);
    EXPECT_NEAR(a.characters[i].pelvis_offset.y, b.characters[i].pelvis_offset.y, 1e-6f);
    EXPECT_EQ(a.characters[i].ground.grounded, b.characters[i].ground.grounded);
    for (size_t f = 0; f < 2; ++f) {
      const FootCorrection& x = a.characters[i].feet[f];
      const FootCorrection& y = b.characters[i].feet[f];
      EXPECT_NEAR(x.ik_position.x, y.ik_position.x, 1e-6f);
      EXPECT_NEAR(x.ik_position.y, y.ik_position.y, 1e-6f);
      EXPECT_NEAR(x.ik_position.z, y.ik_position.z, 1e-6f);
      EXPECT_NEAR(x.ik_rotation.w, y.ik_rotation.w, 1e-6f);
      EXPECT_EQ(x.position_weight, y.position_weight);
      EXPECT_EQ(x.grounded, y.grounded);
      EXPECT_EQ(x.locked, y.locked);
      EXPECT_EQ(x.contact_weight, y.contact_weight);
    }
  }
  EXPECT_NEAR(a.characters[0].feet[0].ik_position.y, kAnkleHeightM, 1e-3f);
}

TEST_F(SessionE2eTest, InvalidFramesAreAnsweredWithTheirErrorsAndTheSessionGoesOn) {
  auto session = Open();
  ASSERT_TRUE(session);
  CorrectionFrame answer;

  PoseFrame bad_character = CrowdFrame("", 3);
  bad_character.characters[1].feet[0].ankle_position.x = std::nanf("");
  ASSERT_TRUE(session->Correct(bad_character, kDeadline, &answer).ok());
  EXPECT_THAT(answer.characters[1].error,
              HasSubstr("characters[1].feet[0].ankle_position.x is NaN"));
  EXPECT_TRUE(answer.characters[1].feet.empty());
  EXPECT_TRUE(answer.characters[0].error.empty());
  EXPECT_EQ(answer.characters[2].feet.size(), 2u);

  PoseFrame unknown_level = CrowdFrame("nowhere", 1);
  Status status = session->Correct(unknown_level, kDeadline, &answer);
  EXPECT_EQ(status.code(), StatusCode::kNotFound);
  EXPECT_THAT(status.message(), HasSubstr("nowhere"));

  PoseFrame bad_settings = CrowdFrame("", 1);
  bad_settings.settings = SolverSettings{};
  bad_settings.settings->probe_count = 4;
  status = session->Correct(bad_settings, kDeadline, &answer);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("probe_count"));

  // The stream is still the same one, and the refused settings were dropped.
  PoseFrame good = CrowdFrame("", 2);
  ASSERT_TRUE(session->Correct(good, kDeadline, &answer).ok());
  ASSERT_EQ(answer.characters.size(), 2u);
  EXPECT_TRUE(answer.error.empty());
  EXPECT_EQ(answer.characters[0].feet.size(), 2u);
  const SessionStats stats = session->Stats();
  EXPECT_EQ(stats.frame_errors, 2u);
  EXPECT_EQ(stats.character_errors, 1u);
  EXPECT_EQ(stats.streams_started, 1u);
}

// foot_height_m 0.15 set once stays in force for the frames after it; a later refused setting
// does not undo it.
TEST_F(SessionE2eTest, StickySettingsHoldForLaterFramesAndSurviveARefusedChange) {
  SessionOptions options;
  options.settings = SolverSettings{};
  options.settings->smoothing_hz = 0.0f;  // no smoothing: heights are exact from frame one
  auto session = Open(options);
  ASSERT_TRUE(session);
  CorrectionFrame answer;
  PoseFrame frame = CrowdFrame("", 1);
  frame.settings = SolverSettings{};
  frame.settings->foot_height_m = 0.15f;
  ASSERT_TRUE(session->Correct(frame, kDeadline, &answer).ok());
  EXPECT_NEAR(answer.characters[0].feet[0].ik_position.y, 0.15f, 1e-3f);

  frame.settings.reset();
  ASSERT_TRUE(session->Correct(frame, kDeadline, &answer).ok());
  EXPECT_NEAR(answer.characters[0].feet[0].ik_position.y, 0.15f, 1e-3f);

  frame.settings = SolverSettings{};
  frame.settings->max_foot_angle_deg = 95.0f;  // out of range: refused
  EXPECT_EQ(session->Correct(frame, kDeadline, &answer).code(), StatusCode::kInvalidArgument);
  frame.settings.reset();
  ASSERT_TRUE(session->Correct(frame, kDeadline, &answer).ok());
  EXPECT_NEAR(answer.characters[0].feet[0].ik_position.y, 0.15f, 1e-3f);
}

// The level is replaced by a floor 0.2 m higher (uploaded from another thread) while frames
// stream: every frame is answered, the version goes from 1 to 2 and never back, and every answer
// stands on the floor of the version it names.
TEST_F(SessionE2eTest, AHotReplacedLevelLosesNoFrameAndAdvancesItsVersion) {
  SessionOptions options;
  options.settings = SolverSettings{};
  options.settings->smoothing_hz = 0.0f;
  options.settings->foot_lock = false;  // a pinned foot would stay on the old floor
  auto session = Open(options);
  ASSERT_TRUE(session);
  std::atomic<bool> replaced{false};
  std::thread replacer([&] {
    std::this_thread::sleep_for(milliseconds(100));
    auto info = client_->UploadLevel(FloorLevel("floor", 0.2f));
    EXPECT_TRUE(info.ok()) << info.status().ToString();
    if (info.ok()) {
      EXPECT_EQ(info->version, 2u);
    }
    replaced = true;
  });
  CorrectionFrame answer;
  uint64_t last_version = 1, frames = 0;
  int frames_after_replace = 0;
  for (uint64_t id = 1; frames_after_replace < 20; ++id) {
    if (replaced) ++frames_after_replace;
    PoseFrame frame = CrowdFrame("", 4);
    frame.frame_id = id;
    frame.time_s = static_cast<double>(id) / 60.0;
    const Status status = session->Correct(frame, kDeadline, &answer);
    ASSERT_TRUE(status.ok()) << "frame " << id << ": " << status.ToString();
    ASSERT_EQ(answer.frame_id, id);
    ASSERT_GE(answer.level_version, last_version) << "frame " << id;
    ASSERT_LE(answer.level_version, 2u);
    last_version = answer.level_version;
    const float floor_y = answer.level_version == 2 ? 0.2f : 0.0f;
    ASSERT_NEAR(answer.characters[0].feet[0].ik_position.y, floor_y + kAnkleHeightM, 1e-3f)
        << "frame " << id << " v" << answer.level_version;
    ++frames;
    std::this_thread::sleep_for(milliseconds(2));
  }
  replacer.join();
  EXPECT_EQ(last_version, 2u);
  const SessionStats stats = session->Stats();
  EXPECT_EQ(stats.frames_answered, frames);
  EXPECT_EQ(stats.frames_lost + stats.frames_skipped(), 0u);
}

}  // namespace
}  // namespace footfall::testing
