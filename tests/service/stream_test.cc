// StreamCorrections through a real server: order, per-stream state, latest-wins backpressure,
// bad frames that do not end the stream, and a level replaced mid-stream.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/service/test_server.h"

namespace footfall::testing {
namespace {

using ::testing::HasSubstr;

void Set(pb::Vec3* v, float x, float y, float z) {
  v->set_x(x);
  v->set_y(y);
  v->set_z(z);
}

pb::PoseFrame WalkFrame(const std::string& level, uint64_t frame_id, int characters) {
  pb::PoseFrame frame;
  frame.set_level_id(level);
  frame.set_frame_id(frame_id);
  frame.set_time_s(frame_id / 60.0);
  for (int i = 0; i < characters; ++i) {
    pb::CharacterPose* c = frame.add_characters();
    c->set_character_id(100 + i);
    Set(c->mutable_root_position(), i * 0.6f, 0.5f, 0);
    c->mutable_root_rotation()->set_w(1);
    for (float side : {-0.1f, 0.1f}) {
      pb::FootPose* foot = c->add_feet();
      Set(foot->mutable_ankle_position(), i * 0.6f + side, 0.6f, 0);
      foot->mutable_ankle_rotation()->set_w(1);
      foot->set_contact_weight(1.0f);
    }
  }
  return frame;
}

class StreamTest : public ServerTest {
 protected:
  void SetUp() override {
    ServerTest::SetUp();
    assets_.Write("floor.obj",
                  "v -20 0.5 -20\nv 20 0.5 -20\nv 20 0.5 20\nv -20 0.5 20\nf 1 2 3 4\n");
    pb::LevelInfo info;
    ASSERT_TRUE(Load("floor", "floor.obj", &info).ok());
  }
};

TEST_F(StreamTest, AnswersEveryFrameOnceInOrderAndKeepsLocksAcrossFrames) {
  grpc::ClientContext context;
  SetDeadline(&context, 60000);
  auto stream = placement_->StreamCorrections(&context);
  int locked_after_first = 0;
  for (uint64_t id = 1; id <= 1000; ++id) {
    ASSERT_TRUE(stream->Write(WalkFrame("floor", id, 10)));
    pb::CorrectionFrame answer;
    ASSERT_TRUE(stream->Read(&answer));
    ASSERT_EQ(answer.frame_id(), id);
    ASSERT_TRUE(answer.error().empty()) << answer.error();
    ASSERT_EQ(answer.characters_size(), 10);
    EXPECT_EQ(answer.level_version(), 1u);
    for (int i = 0; i < 10; ++i) {
      ASSERT_EQ(answer.characters(i).character_id(), 100u + i);
      ASSERT_EQ(answer.characters(i).feet_size(), 2);
      if (id > 1 && answer.characters(i).feet(0).locked()) ++locked_after_first;
    }
  }
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_GT(locked_after_first, 0);  // planted feet lock on the stream (never on Correct)
}

TEST_F(StreamTest, AClientThatSendsFasterThanItReadsGetsTheNewestFramesAndASkipCount) {
  grpc::ClientContext context;
  SetDeadline(&context, 60000);
  auto stream = placement_->StreamCorrections(&context);
  constexpr uint64_t kFrames = 400;
  // 200 characters a frame; under TSan a tenth (kWaitScale), so that each frame costs the
  // server about what it does uninstrumented: the writer still outruns the paused reader (at
  // load 12 under TSan, 400 frames of 200 took 631 s, past even the scaled deadline).
  constexpr int kCharacters = 200 / kWaitScale;
  std::thread writer([&] {
    for (uint64_t id = 1; id <= kFrames; ++id) stream->Write(WalkFrame("floor", id, kCharacters));
    stream->WritesDone();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // do not read for a while
  uint64_t answered = 0, skipped = 0, last = 0;
  pb::CorrectionFrame answer;
  while (stream->Read(&answer)) {
    EXPECT_GT(answer.frame_id(), last);  // in order, never repeated
    last = answer.frame_id();
    skipped += answer.skipped_frames();
    ++answered;
  }
  writer.join();
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_EQ(last, kFrames);                // the newest frame is always answered
  EXPECT_EQ(answered + skipped, kFrames);  // every frame is answered or counted as skipped
  EXPECT_GT(skipped, 0u);
}

TEST_F(StreamTest, ABadFrameIsAnsweredWithItsErrorAndTheStreamGoesOn) {
  grpc::ClientContext context;
  SetDeadline(&context);
  auto stream = placement_->StreamCorrections(&context);
  pb::PoseFrame unknown = WalkFrame("nope", 1, 1);
  pb::PoseFrame bad_character = WalkFrame("floor", 2, 2);
  bad_character.mutable_characters(1)->mutable_feet(0)->mutable_ankle_position()->set_x(NAN);
  pb::PoseFrame bad_settings = WalkFrame("floor", 3, 1);
  bad_settings.mutable_settings()->set_probe_count(4);
  pb::CorrectionFrame answer;
  ASSERT_TRUE(stream->Write(unknown));
  ASSERT_TRUE(stream->Read(&answer));
  EXPECT_THAT(answer.error(), HasSubstr("nope"));
  EXPECT_EQ(answer.error_code(), static_cast<int>(grpc::StatusCode::NOT_FOUND));
  ASSERT_TRUE(stream->Write(bad_character));
  ASSERT_TRUE(stream->Read(&answer));
  EXPECT_TRUE(answer.error().empty());
  EXPECT_THAT(answer.characters(1).error(),
              HasSubstr("characters[1].feet[0].ankle_position.x is NaN"));
  EXPECT_EQ(answer.characters(0).feet_size(), 2);
  ASSERT_TRUE(stream->Write(bad_settings));
  ASSERT_TRUE(stream->Read(&answer));
  EXPECT_THAT(answer.error(), HasSubstr("settings.probe_count"));
  ASSERT_TRUE(stream->Write(WalkFrame("floor", 4, 1)));
  ASSERT_TRUE(stream->Read(&answer));
  EXPECT_TRUE(answer.error().empty());
  EXPECT_EQ(answer.characters(0).feet_size(), 2);
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}

TEST_F(StreamTest, ALevelReplacedMidStreamIsPickedUpAtTheNextFrame) {
  grpc::ClientContext context;
  SetDeadline(&context);
  auto stream = placement_->StreamCorrections(&context);
  pb::CorrectionFrame answer;
  ASSERT_TRUE(stream->Write(WalkFrame("floor", 1, 1)));
  ASSERT_TRUE(stream->Read(&answer));
  EXPECT_EQ(answer.level_version(), 1u);
  assets_.Write("floor.obj",
                "v -20 0.45 -20\nv 20 0.45 -20\nv 20 0.45 20\nv -20 0.45 20\nf 1 2 3 4\n");
  pb::LevelInfo info;
  ASSERT_TRUE(Load("floor", "floor.obj", &info).ok());
  ASSERT_TRUE(stream->Write(WalkFrame("floor", 2, 1)));
  ASSERT_TRUE(stream->Read(&answer));
  EXPECT_EQ(answer.frame_id(), 2u);
  EXPECT_EQ(answer.level_version(), 2u);
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}

}  // namespace
}  // namespace footfall::testing
