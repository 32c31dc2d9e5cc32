// Moving ground through a real server (issue 14): parts uploaded with MeshChunk.part_id, moved
// per stream by PoseFrame.parts, per call by Correct and Raycast; unknown part ids are a named
// INVALID_ARGUMENT on that frame only; a hot replace keeps the transforms of parts that remain.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "tests/service/test_server.h"

namespace footfall::testing {
namespace {

using ::testing::HasSubstr;

void Set(pb::Vec3* v, float x, float y, float z) {
  v->set_x(x);
  v->set_y(y);
  v->set_z(z);
}

// A horizontal square of half size h at height y around (x, z), as one chunk on `part`.
pb::UploadLevelChunk Square(float x, float y, float z, float h, uint32_t part) {
  pb::UploadLevelChunk chunk;
  pb::MeshChunk* mesh = chunk.mutable_mesh();
  mesh->set_name(part == 0 ? "floor" : "platform");
  for (const auto& [dx, dz] : {std::pair{-h, -h}, {-h, h}, {h, h}, {h, -h}}) {
    mesh->add_positions(x + dx);
    mesh->add_positions(y);
    mesh->add_positions(z + dz);
  }
  for (uint32_t v : {0u, 1u, 2u, 0u, 2u, 3u}) mesh->add_indices(v);
  mesh->set_part_id(part);
  return chunk;
}

pb::PartTransform Part(uint32_t id, float x, float y, float z) {
  pb::PartTransform part;
  part.set_part_id(id);
  Set(part.mutable_position(), x, y, z);
  part.mutable_rotation()->set_w(1.0f);
  return part;
}

// One character standing at (x, z) with its ankles 4 m up: the rays reach 0.6 m below the ankle
// and 0.5 m above it, so every test puts the ground it wants seen within that range.
pb::PoseFrame Standing(uint64_t frame_id, float x, float ankle_y, float z) {
  pb::PoseFrame frame;
  frame.set_level_id("ship");
  frame.set_frame_id(frame_id);
  frame.set_time_s(frame_id / 60.0);
  pb::CharacterPose* c = frame.add_characters();
  c->set_character_id(1);
  Set(c->mutable_root_position(), x, ankle_y - 0.08f, z);
  c->mutable_root_rotation()->set_w(1);
  for (float side : {-0.1f, 0.1f}) {
    pb::FootPose* foot = c->add_feet();
    Set(foot->mutable_ankle_position(), x + side, ankle_y, z);
    foot->mutable_ankle_rotation()->set_w(1);
    foot->set_contact_weight(1.0f);
  }
  return frame;
}

class MovingGroundTest : public ServerTest {
 protected:
  // A static floor at y = -0.2 and a 2 x 2 m platform (part 1) at the origin, y = 0, and part 2, a
  // square far away (x = 50).
  void SetUp() override {
    ServerTest::SetUp();
    pb::LevelInfo info;
    ASSERT_TRUE(Upload("ship",
                       {Square(0, -0.2f, 0, 40, 0), Square(0, 0, 0, 1, 1), Square(50, 0, 0, 1, 2)},
                       &info)
                    .ok());
    EXPECT_EQ(info.part_count(), 2u);
    EXPECT_THAT(info.part_ids(), ::testing::ElementsAre(1u, 2u));
  }

  grpc::Status Upload(const std::string& id, const std::vector<pb::UploadLevelChunk>& chunks,
                      pb::LevelInfo* info) {
    grpc::ClientContext context;
    SetDeadline(&context, 60000);
    auto writer = levels_->UploadLevel(&context, info);
    pb::UploadLevelChunk header;
    header.mutable_header()->set_level_id(id);
    writer->Write(header);
    for (const pb::UploadLevelChunk& chunk : chunks) writer->Write(chunk);
    writer->WritesDone();
    return writer->Finish();
  }

  pb::CorrectionFrame Exchange(grpc::ClientReaderWriter<pb::PoseFrame, pb::CorrectionFrame>* s,
                               const pb::PoseFrame& frame) {
    EXPECT_TRUE(s->Write(frame));
    pb::CorrectionFrame answer;
    EXPECT_TRUE(s->Read(&answer));
    return answer;
  }
};

TEST_F(MovingGroundTest, RaycastSeesPartsWhereTheRequestPutsThemAndNamesThePart) {
  grpc::ClientContext context;
  SetDeadline(&context);
  pb::RaycastRequest request;
  request.set_level_id("ship");
  pb::Ray* ray = request.add_rays();
  Set(ray->mutable_origin(), 10.3f, 10.0f, 0.2f);
  Set(ray->mutable_direction(), 0, -1, 0);
  *request.add_parts() = Part(1, 10.0f, 2.5f, 0.0f);
  pb::RaycastResponse response;
  ASSERT_TRUE(levels_->Raycast(&context, request, &response).ok());
  ASSERT_TRUE(response.hits(0).hit());
  EXPECT_NEAR(response.hits(0).point().y(), 2.5f, 1e-5f);
  EXPECT_EQ(response.hits(0).part_id(), 1u);

  pb::RayHit hit;  // without parts: at identity, the floor under (10.3, 0.2)
  ASSERT_TRUE(RaycastDown("ship", 10.3f, 10.0f, 0.2f, &hit).ok());
  EXPECT_NEAR(hit.point().y(), -0.2f, 1e-6f);
  EXPECT_EQ(hit.part_id(), 0u);

  grpc::ClientContext bad_context;
  SetDeadline(&bad_context);
  request.mutable_parts(0)->set_part_id(9);
  grpc::Status status = levels_->Raycast(&bad_context, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("parts[0].part_id 9 is not a part of level"));
}

TEST_F(MovingGroundTest, TwoStreamsOnOneLevelEachSeeTheirOwnPlatform) {
  grpc::ClientContext a_context, b_context;
  SetDeadline(&a_context, 60000);
  SetDeadline(&b_context, 60000);
  auto a = placement_->StreamCorrections(&a_context);
  auto b = placement_->StreamCorrections(&b_context);
  for (uint64_t id = 1; id <= 30; ++id) {
    pb::PoseFrame on_a = Standing(id, 0.0f, 1.08f, 0.0f);  // platform raised to 1 m on A
    if (id == 1) *on_a.add_parts() = Part(1, 0, 1.0f, 0);
    pb::PoseFrame on_b = Standing(id, 0.0f, 1.38f, 0.0f);  // and to 1.3 m on B
    if (id == 1) *on_b.add_parts() = Part(1, 0, 1.3f, 0);
    const pb::CorrectionFrame answer_a = Exchange(a.get(), on_a);
    const pb::CorrectionFrame answer_b = Exchange(b.get(), on_b);
    ASSERT_TRUE(answer_a.error().empty()) << answer_a.error();
    ASSERT_TRUE(answer_b.error().empty()) << answer_b.error();
    const pb::FootCorrection& foot_a = answer_a.characters(0).feet(0);
    const pb::FootCorrection& foot_b = answer_b.characters(0).feet(0);
    ASSERT_TRUE(foot_a.grounded());
    ASSERT_TRUE(foot_b.grounded());
    EXPECT_NEAR(foot_a.ground_point().y(), 1.0f, 1e-4f);  // kept from frame 1 on
    EXPECT_NEAR(foot_b.ground_point().y(), 1.3f, 1e-4f);
    EXPECT_EQ(foot_a.ground_part_id(), 1u);
    EXPECT_EQ(foot_b.ground_part_id(), 1u);
  }
  a->WritesDone();
  b->WritesDone();
  EXPECT_TRUE(a->Finish().ok());
  EXPECT_TRUE(b->Finish().ok());
}

TEST_F(MovingGroundTest, AnUnknownPartIsThatFramesErrorAndTheStreamKeepsItsTransforms) {
  grpc::ClientContext context;
  SetDeadline(&context, 60000);
  auto stream = placement_->StreamCorrections(&context);
  pb::PoseFrame first = Standing(1, 0.0f, 0.58f, 0.0f);
  *first.add_parts() = Part(1, 0, 0.5f, 0);
  ASSERT_TRUE(Exchange(stream.get(), first).error().empty());

  pb::PoseFrame bad = Standing(2, 0.0f, 0.58f, 0.0f);
  *bad.add_parts() = Part(2, 0, 0.4f, 0);  // a real part, but the frame is refused as a whole
  *bad.add_parts() = Part(7, 0, 0.0f, 0);
  const pb::CorrectionFrame refused = Exchange(stream.get(), bad);
  EXPECT_EQ(refused.error_code(), static_cast<int32_t>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_THAT(refused.error(), HasSubstr("parts[1].part_id 7 is not a part of level 'ship'"));

  const pb::CorrectionFrame next = Exchange(stream.get(), Standing(3, 0.0f, 0.58f, 0.0f));
  ASSERT_TRUE(next.error().empty()) << next.error();
  EXPECT_NEAR(next.characters(0).feet(0).ground_point().y(), 0.5f, 1e-4f);
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());

  pb::CorrectionFrame answer;  // Correct: the call's status names the field
  grpc::Status status = Correct(bad, &answer);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("parts[1].part_id 7"));
}

TEST_F(MovingGroundTest, AHotReplaceKeepsTheTransformsOfPartsThatStillExist) {
  grpc::ClientContext context;
  SetDeadline(&context, 60000);
  auto stream = placement_->StreamCorrections(&context);
  pb::PoseFrame first = Standing(1, 0.0f, 0.68f, 0.0f);
  *first.add_parts() = Part(1, 0, 0.6f, 0);
  *first.add_parts() = Part(2, -50.0f, 0.3f, 5.0f);  // part 2 brought to (0, 0.3, 5)
  pb::CorrectionFrame answer = Exchange(stream.get(), first);
  ASSERT_TRUE(answer.error().empty()) << answer.error();
  EXPECT_EQ(answer.level_version(), 1u);
  EXPECT_NEAR(answer.characters(0).feet(0).ground_point().y(), 0.6f, 1e-4f);

  // Version 2 keeps part 1 and drops part 2 (its square is static now, at x = 50).
  pb::LevelInfo info;
  ASSERT_TRUE(Upload("ship", {Square(0, -0.2f, 0, 40, 0), Square(0, 0, 0, 1, 1)}, &info).ok());
  EXPECT_EQ(info.version(), 2u);
  EXPECT_EQ(info.part_count(), 1u);

  answer = Exchange(stream.get(), Standing(2, 0.0f, 0.68f, 0.0f));
  ASSERT_TRUE(answer.error().empty()) << answer.error();
  EXPECT_EQ(answer.level_version(), 2u);
  EXPECT_NEAR(answer.characters(0).feet(0).ground_point().y(), 0.6f, 1e-4f);
  EXPECT_EQ(answer.characters(0).feet(0).ground_part_id(), 1u);
  // Part 2 is gone: naming it now is an error, as for any id the level does not have.
  pb::PoseFrame stale = Standing(3, 0.0f, 0.68f, 0.0f);
  *stale.add_parts() = Part(2, 0, 0, 0);
  EXPECT_THAT(Exchange(stream.get(), stale).error(), HasSubstr("parts[0].part_id 2"));
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}

TEST_F(MovingGroundTest, CorrectAnswersTheGroundVelocityOfTheParts) {
  pb::PoseFrame frame = Standing(1, 0.5f, 0.08f, 0.0f);
  pb::PartTransform part = Part(1, 0, 0, 0);
  Set(part.mutable_velocity(), 0.0f, 0.75f, 0.0f);
  Set(part.mutable_angular_velocity(), 0.0f, 0.5f, 0.0f);
  *frame.add_parts() = part;
  pb::CorrectionFrame answer;
  ASSERT_TRUE(Correct(frame, &answer).ok());
  const pb::FootCorrection& foot = answer.characters(0).feet(1);  // at x = 0.6
  ASSERT_TRUE(foot.grounded());
  EXPECT_EQ(foot.ground_part_id(), 1u);
  // v + w x r: w = 0.5 rad/s about +Y at r = (0.6, 0, ~z): -0.5 * 0.6 along z.
  EXPECT_NEAR(foot.ground_velocity().y(), 0.75f, 1e-4f);
  EXPECT_NEAR(foot.ground_velocity().z(), -0.5f * foot.ground_point().x(), 1e-3f);

  frame.mutable_characters(0)->mutable_root_position()->set_x(20.0f);  // on the static floor
  for (pb::FootPose& f : *frame.mutable_characters(0)->mutable_feet()) {
    f.mutable_ankle_position()->set_x(20.0f);
  }
  ASSERT_TRUE(Correct(frame, &answer).ok());
  EXPECT_EQ(answer.characters(0).feet(0).ground_part_id(), 0u);
  EXPECT_FALSE(answer.characters(0).feet(0).has_ground_velocity());
}

TEST_F(MovingGroundTest, LoadLevelDeclaresPartsByGlobOverObjObjects) {
  assets_.Write("tower.obj",
                "o floor\nv -9 0 -9\nv 9 0 -9\nv 9 0 9\nv -9 0 9\nf 1 2 3 4\n"
                "o lift_a\nv -1 0.5 -1\nv 1 0.5 -1\nv 1 0.5 1\nv -1 0.5 1\nf 5 6 7 8\n"
                "o lift_b\nv 4 0.5 -1\nv 6 0.5 -1\nv 6 0.5 1\nv 4 0.5 1\nf 9 10 11 12\n");
  grpc::ClientContext context;
  SetDeadline(&context, 60000);
  pb::LoadLevelRequest request;
  request.set_level_id("tower");
  request.set_path("tower.obj");
  pb::PartRule* rule = request.add_part_rules();
  rule->set_pattern("lift_b");
  rule->set_part_id(20);
  rule = request.add_part_rules();
  rule->set_pattern("lift_*");
  rule->set_part_id(10);
  pb::LevelInfo info;
  ASSERT_TRUE(levels_->LoadLevel(&context, request, &info).ok());
  EXPECT_THAT(info.part_ids(), ::testing::ElementsAre(10u, 20u));  // first matching rule wins

  grpc::ClientContext ray_context;
  SetDeadline(&ray_context);
  pb::RaycastRequest rays;
  rays.set_level_id("tower");
  for (float x : {0.0f, 5.0f}) {
    pb::Ray* ray = rays.add_rays();
    Set(ray->mutable_origin(), x, 10.0f, 0.0f);
    Set(ray->mutable_direction(), 0, -1, 0);
  }
  *rays.add_parts() = Part(20, 0.0f, 2.0f, 0.0f);  // lift_b up 2 m (it stays where it was at x=5)
  pb::RaycastResponse response;
  ASSERT_TRUE(levels_->Raycast(&ray_context, rays, &response).ok());
  EXPECT_EQ(response.hits(0).part_id(), 10u);
  EXPECT_NEAR(response.hits(0).point().y(), 0.5f, 1e-5f);
  EXPECT_EQ(response.hits(1).part_id(), 20u);
  EXPECT_NEAR(response.hits(1).point().y(), 2.5f, 1e-5f);

  grpc::ClientContext bad_context;
  SetDeadline(&bad_context);
  request.mutable_part_rules(0)->set_part_id(0);
  grpc::Status status = levels_->LoadLevel(&bad_context, request, &info);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("part_rules[0].part_id is 0"));
}

}  // namespace
}  // namespace footfall::testing
