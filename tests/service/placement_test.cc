// FootPlacementService/Correct through a real server: answers on real geometry, the packed form,
// statelessness, and every invalid-input case with its status or per-character error.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "tests/service/test_server.h"
#include "tests/test_data.h"

namespace footfall::testing {
namespace {

using ::testing::HasSubstr;

void Set(pb::Vec3* v, float x, float y, float z) {
  v->set_x(x);
  v->set_y(y);
  v->set_z(z);
}

// A character standing at (x, z) with two feet whose ankles are `ankle_y_m` high, planted.
pb::CharacterPose Standing(uint64_t id, float x, float ankle_y_m, float z) {
  pb::CharacterPose c;
  c.set_character_id(id);
  Set(c.mutable_root_position(), x, ankle_y_m - 0.08f, z);
  c.mutable_root_rotation()->set_w(1.0f);
  for (float side : {-0.1f, 0.1f}) {
    pb::FootPose* foot = c.add_feet();
    Set(foot->mutable_ankle_position(), x + side, ankle_y_m, z);
    foot->mutable_ankle_rotation()->set_w(1.0f);
    Set(foot->mutable_toe_position(), x + side, ankle_y_m - 0.05f, z + 0.12f);
    foot->set_contact_weight(1.0f);
  }
  return c;
}

class CorrectTest : public ServerTest {
 protected:
  void SetUp() override {
    ServerTest::SetUp();
    // A floor at y = 0.5 m over [-10, 10]^2.
    assets_.Write("floor.obj",
                  "v -10 0.5 -10\nv 10 0.5 -10\nv 10 0.5 10\nv -10 0.5 10\nf 1 2 3 4\n");
    pb::LevelInfo info;
    ASSERT_TRUE(Load("floor", "floor.obj", &info).ok());
  }

  pb::PoseFrame Frame(const std::string& level, int characters) {
    pb::PoseFrame frame;
    frame.set_level_id(level);
    frame.set_frame_id(7);
    for (int i = 0; i < characters; ++i)
      *frame.add_characters() = Standing(i + 1, i * 0.5f, 0.6f, 0);
    return frame;
  }
};

TEST_F(CorrectTest, PlantsBothAlgorithmsOnTheFloorAtFootHeight) {
  for (pb::Algorithm algorithm : {pb::ALGORITHM_ANKLE, pb::ALGORITHM_TOES}) {
    pb::PoseFrame frame = Frame("floor", 3);
    frame.mutable_settings()->set_algorithm(algorithm);
    pb::CorrectionFrame answer;
    grpc::Status status = Correct(frame, &answer);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(answer.frame_id(), 7u);
    EXPECT_EQ(answer.level_version(), 1u);
    ASSERT_EQ(answer.characters_size(), 3);
    for (int i = 0; i < 3; ++i) {
      const pb::CharacterCorrection& c = answer.characters(i);
      EXPECT_EQ(c.character_id(), static_cast<uint64_t>(i + 1));
      EXPECT_TRUE(c.error().empty()) << c.error();
      ASSERT_EQ(c.feet_size(), 2);
      for (const pb::FootCorrection& foot : c.feet()) {
        EXPECT_TRUE(foot.grounded());
        EXPECT_NEAR(foot.ik_position().y(), 0.5f + 0.08f, 2e-3) << algorithm;
        EXPECT_NEAR(foot.ground_normal().y(), 1.0f, 1e-4);
        EXPECT_FLOAT_EQ(foot.position_weight(), 1.0f);
        EXPECT_FALSE(foot.locked());  // Correct is stateless
      }
    }
  }
}

TEST_F(CorrectTest, AFootOverNothingGetsWeightZero) {
  pb::PoseFrame frame;
  frame.set_level_id("floor");
  *frame.add_characters() = Standing(1, 50.0f, 0.6f, 0);  // beyond the floor's edge
  pb::CorrectionFrame answer;
  ASSERT_TRUE(Correct(frame, &answer).ok());
  for (const pb::FootCorrection& foot : answer.characters(0).feet()) {
    EXPECT_FALSE(foot.grounded());
    EXPECT_EQ(foot.position_weight(), 0.0f);
    EXPECT_EQ(foot.rotation_weight(), 0.0f);
  }
}

TEST_F(CorrectTest, IsStatelessTheSameFrameTwiceGivesTheSameAnswer) {
  pb::PoseFrame frame = Frame("floor", 2);
  pb::CorrectionFrame first, second;
  ASSERT_TRUE(Correct(frame, &first).ok());
  ASSERT_TRUE(Correct(frame, &second).ok());
  first.clear_server_time_us();
  second.clear_server_time_us();
  EXPECT_EQ(first.SerializeAsString(), second.SerializeAsString());
}

TEST_F(CorrectTest, ThePackedFormAnswersWhatTheNestedFormAnswers) {
  pb::PoseFrame nested = Frame("floor", 4);
  pb::PoseFrame packed;
  packed.set_level_id("floor");
  pb::PackedPoses* p = packed.mutable_packed();
  for (const pb::CharacterPose& c : nested.characters()) {
    p->add_character_ids(c.character_id());
    p->add_feet_counts(c.feet_size());
    for (float v : {c.root_position().x(), c.root_position().y(), c.root_position().z(),
                    c.root_rotation().x(), c.root_rotation().y(), c.root_rotation().z(),
                    c.root_rotation().w(), c.root_velocity().x(), c.root_velocity().y(),
                    c.root_velocity().z()}) {
      p->add_roots(v);
    }
    for (const pb::FootPose& f : c.feet()) {
      for (float v : {f.ankle_position().x(), f.ankle_position().y(), f.ankle_position().z(),
                      f.ankle_rotation().x(), f.ankle_rotation().y(), f.ankle_rotation().z(),
                      f.ankle_rotation().w(), f.toe_position().x(), f.toe_position().y(),
                      f.toe_position().z(), f.contact_weight()}) {
        p->add_feet(v);
      }
    }
  }
  pb::CorrectionFrame a, b;
  ASSERT_TRUE(Correct(nested, &a).ok());
  ASSERT_TRUE(Correct(packed, &b).ok());
  ASSERT_TRUE(b.has_packed());
  ASSERT_EQ(b.packed().feet_size(), 8 * 15);
  int foot = 0;
  for (const pb::CharacterCorrection& c : a.characters()) {
    for (const pb::FootCorrection& f : c.feet()) {
      const float* q = b.packed().feet().data() + foot * 15;
      EXPECT_FLOAT_EQ(q[0], f.ik_position().x());
      EXPECT_FLOAT_EQ(q[1], f.ik_position().y());
      EXPECT_FLOAT_EQ(q[2], f.ik_position().z());
      EXPECT_FLOAT_EQ(q[6], f.ik_rotation().w());
      EXPECT_FLOAT_EQ(q[7], f.position_weight());
      EXPECT_FLOAT_EQ(q[13], f.ground_normal().y());
      EXPECT_EQ(b.packed().foot_flags(foot) & 1u, f.grounded() ? 1u : 0u);
      ++foot;
    }
  }
}

// One bad value in one character: that character gets its own error naming the field; the
// others are answered.
struct BadCharacterCase {
  std::string label;
  std::function<void(pb::CharacterPose*)> spoil;
  std::string message;
};

class BadCharacterTest : public CorrectTest,
                         public ::testing::WithParamInterface<BadCharacterCase> {};

TEST_P(BadCharacterTest, GetsItsOwnErrorAndTheFrameGoesOn) {
  pb::PoseFrame frame = Frame("floor", 3);
  GetParam().spoil(frame.mutable_characters(1));
  pb::CorrectionFrame answer;
  grpc::Status status = Correct(frame, &answer);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(answer.characters_size(), 3);
  EXPECT_THAT(answer.characters(1).error(), HasSubstr(GetParam().message));
  EXPECT_EQ(answer.characters(1).feet_size(), 0);
  for (int i : {0, 2}) {
    EXPECT_TRUE(answer.characters(i).error().empty());
    EXPECT_EQ(answer.characters(i).feet_size(), 2);
  }
}

INSTANTIATE_TEST_SUITE_P(
    EveryField, BadCharacterTest,
    ::testing::Values(
        BadCharacterCase{"NanAnkle",
                         [](pb::CharacterPose* c) {
                           c->mutable_feet(1)->mutable_ankle_position()->set_y(std::nanf(""));
                         },
                         "characters[1].feet[1].ankle_position.y is NaN"},
        BadCharacterCase{"InfRoot",
                         [](pb::CharacterPose* c) { c->mutable_root_position()->set_x(INFINITY); },
                         "characters[1].root_position.x is +Inf"},
        BadCharacterCase{
            "NonUnitQuaternion",
            [](pb::CharacterPose* c) { c->mutable_feet(0)->mutable_ankle_rotation()->set_w(2.0f); },
            "characters[1].feet[0].ankle_rotation is not a unit quaternion"},
        BadCharacterCase{"MissingRotation",
                         [](pb::CharacterPose* c) { c->mutable_feet(0)->clear_ankle_rotation(); },
                         "characters[1].feet[0].ankle_rotation is not a unit quaternion"},
        BadCharacterCase{
            "AbsurdCoordinate",
            [](pb::CharacterPose* c) { c->mutable_feet(0)->mutable_toe_position()->set_z(1e9f); },
            "characters[1].feet[0].toe_position.z is 1000000000 (beyond the limit"},
        BadCharacterCase{"ContactWeightOutOfRange",
                         [](pb::CharacterPose* c) { c->mutable_feet(0)->set_contact_weight(1.5f); },
                         "characters[1].feet[0].contact_weight is 1.5"},
        BadCharacterCase{"TooManyFeet",
                         [](pb::CharacterPose* c) {
                           for (int i = 0; i < 20; ++i) *c->add_feet() = c->feet(0);
                         },
                         "characters[1].feet has 22 feet (limit 16)"},
        BadCharacterCase{
            "BadOverrideSettings",
            [](pb::CharacterPose* c) { c->mutable_settings()->set_foot_height_m(-1.0f); },
            "characters[1].settings.foot_height_m"}),
    [](const ::testing::TestParamInfo<BadCharacterCase>& info) { return info.param.label; });

TEST_F(CorrectTest, AnUnknownLevelIsNotFound) {
  pb::CorrectionFrame answer;
  EXPECT_EQ(Correct(Frame("nope", 1), &answer).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(CorrectTest, InvalidFrameSettingsAreInvalidArgumentNamingTheField) {
  pb::PoseFrame frame = Frame("floor", 1);
  frame.mutable_settings()->set_ray_length_below_m(-2.0f);
  pb::CorrectionFrame answer;
  grpc::Status status = Correct(frame, &answer);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("settings.ray_length_below_m"));
}

TEST_F(CorrectTest, TooManyCharactersIsResourceExhausted) {
  pb::PoseFrame frame;
  frame.set_level_id("floor");
  pb::PackedPoses* p = frame.mutable_packed();
  for (int i = 0; i < 20001; ++i) {
    p->add_character_ids(i);
    p->add_feet_counts(0);
    for (float v : {0.f, 0.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f}) p->add_roots(v);
  }
  pb::CorrectionFrame answer;
  EXPECT_EQ(Correct(frame, &answer).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
}

TEST_F(CorrectTest, InconsistentPackedArraysAreInvalidArgument) {
  pb::PoseFrame frame;
  frame.set_level_id("floor");
  frame.mutable_packed()->add_character_ids(1);
  frame.mutable_packed()->add_feet_counts(2);
  for (int i = 0; i < 10; ++i) frame.mutable_packed()->add_roots(i == 6 ? 1.f : 0.f);
  frame.mutable_packed()->add_feet(0.0f);  // 1 float for 2 feet
  pb::CorrectionFrame answer;
  grpc::Status status = Correct(frame, &answer);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("packed.feet"));
}

TEST_F(CorrectTest, BothFormsAtOnceIsInvalidArgument) {
  pb::PoseFrame frame = Frame("floor", 1);
  frame.mutable_packed()->add_character_ids(9);
  pb::CorrectionFrame answer;
  EXPECT_EQ(Correct(frame, &answer).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(CorrectTest, LargeFramesAreSolvedOnThePoolAndFullyAnswered) {
  pb::PoseFrame frame;
  frame.set_level_id("floor");
  for (int i = 0; i < 2000; ++i) {
    *frame.add_characters() = Standing(i, -9.0f + (i % 40) * 0.45f, 0.6f, -9.0f + (i / 40) * 0.35f);
  }
  pb::CorrectionFrame answer;
  ASSERT_TRUE(Correct(frame, &answer).ok());
  ASSERT_EQ(answer.characters_size(), 2000);
  for (int i = 0; i < 2000; ++i) {
    ASSERT_EQ(answer.characters(i).character_id(), static_cast<uint64_t>(i));
    ASSERT_EQ(answer.characters(i).feet_size(), 2);
    EXPECT_TRUE(answer.characters(i).feet(0).grounded());
  }
}

class CorrectOnNavTest : public ServerTest {
  void Configure(service::ServerOptions* options) override {
    options->asset_root = DataPath("levels");
  }
};

TEST_F(CorrectOnNavTest, GroundsFeetOnNavTestObj) {
  FOOTFALL_REQUIRE_DATA("levels/nav_test.obj");
  pb::LevelInfo info;
  ASSERT_TRUE(Load("nav", "nav_test.obj", &info).ok());
  // Characters on a grid over the level; every foot whose ray finds ground (checked against a
  // raycast of its own) is grounded with its target above the ground point.
  pb::PoseFrame frame;
  frame.set_level_id("nav");
  const pb::Vec3& lo = info.bounds_min();
  const pb::Vec3& hi = info.bounds_max();
  int id = 0;
  for (float x = lo.x() + 1; x < hi.x() - 1; x += 3.0f) {
    for (float z = lo.z() + 1; z < hi.z() - 1; z += 3.0f) {
      pb::RayHit hit;
      ASSERT_TRUE(RaycastDown("nav", x, hi.y() + 1, z, &hit).ok());
      if (!hit.hit()) continue;
      *frame.add_characters() = Standing(id++, x, hit.point().y() + 0.1f, z);
    }
  }
  ASSERT_GT(frame.characters_size(), 10);
  pb::CorrectionFrame answer;
  ASSERT_TRUE(Correct(frame, &answer).ok());
  int grounded = 0;
  for (const pb::CharacterCorrection& c : answer.characters()) {
    ASSERT_TRUE(c.error().empty());
    for (const pb::FootCorrection& f : c.feet()) {
      if (!f.grounded()) continue;
      ++grounded;
      EXPECT_GT(f.ik_position().y(), f.ground_point().y());
      EXPECT_NEAR(std::hypot(f.ground_normal().x(), f.ground_normal().y(), f.ground_normal().z()),
                  1.0f, 1e-4);
    }
  }
  EXPECT_GT(grounded, frame.characters_size());  // most of the 2 feet each
}

}  // namespace
}  // namespace footfall::testing
