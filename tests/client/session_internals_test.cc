// The small pure pieces behind a Session, and the proto conversion, without a server: backoff,
// fade, round-trip percentiles, the packed form (API.md) both ways, and self-contained upload
// chunks. Links the static build of the client (its internals are hidden in the shared one).
#include "client/src/session_internals.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "client/src/proto_convert.h"

namespace footfall::client {
namespace {

using std::chrono::milliseconds;
using ::testing::HasSubstr;

TEST(Backoff, DoublesFromTheMinimumUpToTheMaximumWithinTwentyPercentJitter) {
  Backoff backoff(milliseconds(100), milliseconds(1000), 7);
  const double expected[] = {100, 200, 400, 800, 1000, 1000, 1000};
  for (double base : expected) {
    const double ms = static_cast<double>(backoff.Next().count());
    EXPECT_GE(ms, 0.8 * base - 1);
    EXPECT_LE(ms, std::min(1.2 * base, 1000.0) + 1);
  }
  EXPECT_EQ(backoff.attempts(), 7);
}

TEST(Backoff, StartsAgainFromTheMinimumAfterAReset) {
  Backoff backoff(milliseconds(50), milliseconds(2000), 1);
  for (int i = 0; i < 6; ++i) backoff.Next();
  backoff.Reset();
  EXPECT_LE(backoff.Next().count(), 60);
}

TEST(FadeScale, IsOneBeforeTheFadeFallsLinearlyAndIsZeroAfter) {
  const auto fade = milliseconds(300);
  EXPECT_EQ(FadeScale(-milliseconds(5), fade), 1.0f);
  EXPECT_EQ(FadeScale(milliseconds(0), fade), 1.0f);
  EXPECT_NEAR(FadeScale(milliseconds(75), fade), 0.75f, 1e-6f);
  EXPECT_NEAR(FadeScale(milliseconds(150), fade), 0.5f, 1e-6f);
  EXPECT_EQ(FadeScale(milliseconds(300), fade), 0.0f);
  EXPECT_EQ(FadeScale(milliseconds(5000), fade), 0.0f);
  EXPECT_EQ(FadeScale(milliseconds(1), milliseconds(0)), 0.0f);  // no fade: at once
}

TEST(ScaleWeights, ScalesBothWeightsAndThePelvisOffset) {
  CorrectionFrame frame;
  CharacterCorrection& c = frame.characters.emplace_back();
  c.pelvis_offset = {0, -0.2f, 0.1f};
  FootCorrection& f = c.feet.emplace_back();
  f.position_weight = 1.0f;
  f.rotation_weight = 0.5f;
  f.ik_position = {1, 2, 3};
  ScaleWeights(0.5f, &frame);
  EXPECT_FLOAT_EQ(c.pelvis_offset.y, -0.1f);
  EXPECT_FLOAT_EQ(c.pelvis_offset.z, 0.05f);
  EXPECT_FLOAT_EQ(f.position_weight, 0.5f);
  EXPECT_FLOAT_EQ(f.rotation_weight, 0.25f);
  EXPECT_FLOAT_EQ(f.ik_position.y, 2.0f);  // targets stay where they are: only the blend fades
}

TEST(RttWindow, KeepsTheLastSamplesAndGivesNearestRankPercentiles) {
  RttWindow window(100);
  for (int i = 1; i <= 250; ++i) window.Add(i);  // keeps 151..250
  std::vector<double> samples = window.samples();
  ASSERT_EQ(samples.size(), 100u);
  EXPECT_EQ(RttWindow::Percentile(&samples, 50), 200.0);
  EXPECT_EQ(RttWindow::Percentile(&samples, 99), 249.0);
  EXPECT_EQ(RttWindow::Percentile(&samples, 100), 250.0);
  std::vector<double> empty;
  EXPECT_EQ(RttWindow::Percentile(&empty, 50), 0.0);
}

PoseFrame TwoCharacters() {
  PoseFrame frame;
  frame.level_id = "lvl";
  frame.frame_id = 9;
  frame.time_s = 1.5;
  CharacterPose& a = frame.characters.emplace_back();
  a.character_id = 1;
  a.root_position = {1, 2, 3};
  a.root_rotation = {0, 0, 0, 1};
  a.root_velocity = {0.5f, 0, 0};
  FootPose& f0 = a.feet.emplace_back();
  f0.ankle_position = {1.1f, 0.08f, 3};
  f0.toe_position = Vec3{1.2f, 0.03f, 3};
  f0.contact_weight = 0.75f;
  a.feet.emplace_back().ankle_position = {0.9f, 0.08f, 3};  // no toe, no weight
  CharacterPose& b = frame.characters.emplace_back();
  b.character_id = 2;
  b.feet.resize(3);
  return frame;
}

TEST(ProtoConvert, ThePackedFormLaysOutTenRootAndElevenFootFloatsWithNanForUnset) {
  pb::PoseFrame proto;
  EncodePoseFrame(TwoCharacters(), EngineFrame::kCanonical, /*packed=*/true, &proto);
  EXPECT_EQ(proto.characters_size(), 0);
  ASSERT_TRUE(proto.has_packed());
  const pb::PackedPoses& p = proto.packed();
  EXPECT_THAT(p.character_ids(), ::testing::ElementsAre(1, 2));
  EXPECT_THAT(p.feet_counts(), ::testing::ElementsAre(2, 3));
  ASSERT_EQ(p.roots_size(), 20);
  EXPECT_EQ(p.roots(0), 1.0f);
  EXPECT_EQ(p.roots(6), 1.0f);  // rotation w
  EXPECT_EQ(p.roots(7), 0.5f);  // velocity x
  ASSERT_EQ(p.feet_size(), 5 * 11);
  EXPECT_EQ(p.feet(7), 1.2f);                // toe x
  EXPECT_EQ(p.feet(10), 0.75f);              // contact weight
  EXPECT_TRUE(std::isnan(p.feet(11 + 7)));   // second foot: no toe
  EXPECT_TRUE(std::isnan(p.feet(11 + 10)));  // and no weight
  EXPECT_EQ(proto.frame_id(), 9u);
  EXPECT_EQ(proto.level_id(), "lvl");
}

TEST(ProtoConvert, TheNestedFormKeepsUnsetFieldsUnset) {
  pb::PoseFrame proto;
  EncodePoseFrame(TwoCharacters(), EngineFrame::kCanonical, /*packed=*/false, &proto);
  ASSERT_EQ(proto.characters_size(), 2);
  EXPECT_FALSE(proto.has_packed());
  EXPECT_TRUE(proto.characters(0).feet(0).has_toe_position());
  EXPECT_FALSE(proto.characters(0).feet(1).has_toe_position());
  EXPECT_FALSE(proto.characters(0).feet(1).has_contact_weight());
  EXPECT_EQ(proto.characters(1).feet_size(), 3);
  // Reusing the message for a smaller frame leaves nothing of the larger one behind.
  PoseFrame small;
  small.characters.emplace_back().character_id = 5;
  EncodePoseFrame(small, EngineFrame::kCanonical, false, &proto);
  ASSERT_EQ(proto.characters_size(), 1);
  EXPECT_EQ(proto.characters(0).feet_size(), 0);
}

TEST(ProtoConvert, PoseFramesAreConvertedToCanonicalOnTheWayOut) {
  PoseFrame frame;
  CharacterPose& c = frame.characters.emplace_back();
  c.root_position = {100, 200, 300};  // Unreal centimeters
  c.root_velocity = {100, 0, 0};
  c.feet.emplace_back().ankle_position = {0, 0, 8};
  pb::PoseFrame proto;
  EncodePoseFrame(frame, EngineFrame::kUnreal, false, &proto);
  const pb::CharacterPose& p = proto.characters(0);
  EXPECT_FLOAT_EQ(p.root_position().y(), 3.0f);
  EXPECT_FLOAT_EQ(p.root_position().z(), 2.0f);
  EXPECT_FLOAT_EQ(p.root_velocity().x(), 1.0f);
  EXPECT_FLOAT_EQ(p.feet(0).ankle_position().y(), 0.08f);
  // Identity in Unreal faces canonical +X: +90 degrees about +Y.
  EXPECT_NEAR(p.root_rotation().y(), std::sqrt(0.5f), 1e-6f);
  EXPECT_NEAR(p.root_rotation().w(), std::sqrt(0.5f), 1e-6f);
}

pb::CorrectionFrame PackedAnswer() {
  pb::CorrectionFrame answer;
  answer.set_frame_id(4);
  answer.set_level_version(2);
  pb::PackedCorrections* p = answer.mutable_packed();
  p->add_character_ids(1);
  p->add_character_ids(2);
  for (float v : {0.0f, -0.05f, 0.0f, 0.0f, 0.0f, 0.0f}) p->add_pelvis_offsets(v);
  for (int foot = 0; foot < 3; ++foot) {
    const float answer_floats[15] = {1, 0.08f, 3, 0, 0, 0, 1, 1, 0.5f, 1, 0, 3, 0, 1, 0};
    for (float v : answer_floats) p->add_feet(v);
    p->add_foot_flags(foot == 0 ? (1u | 2u | (3u << 8)) : 0u);
    p->add_contact_weight(0.9f);
    for (float v : {1.5f, 0.0f, 3.0f, 0.2f}) p->add_plant(v);
  }
  for (int c = 0; c < 2; ++c) {
    p->add_ground_height_m(0.25f);
    p->add_slope_deg(10);
    p->add_step_height_m(0);
    p->add_ground_flags(1u | (2u << 8));
  }
  (*p->mutable_errors())[1] = "characters[1].feet[0].ankle_position.x is NaN";
  return answer;
}

TEST(ProtoConvert, APackedAnswerIsUnpackedWithTheRequestsFeetCounts) {
  CorrectionFrame out;
  const uint32_t counts[] = {1, 2};
  ASSERT_TRUE(DecodeCorrectionFrame(PackedAnswer(), EngineFrame::kCanonical, counts, &out).ok());
  EXPECT_EQ(out.frame_id, 4u);
  ASSERT_EQ(out.characters.size(), 2u);
  const CharacterCorrection& a = out.characters[0];
  EXPECT_EQ(a.character_id, 1u);
  EXPECT_FLOAT_EQ(a.pelvis_offset.y, -0.05f);
  ASSERT_EQ(a.feet.size(), 1u);
  EXPECT_TRUE(a.feet[0].grounded);
  EXPECT_TRUE(a.feet[0].locked);
  EXPECT_EQ(a.feet[0].ground_layer, 3u);
  EXPECT_FLOAT_EQ(a.feet[0].rotation_weight, 0.5f);
  EXPECT_FLOAT_EQ(a.feet[0].ground_normal.y, 1.0f);
  EXPECT_FLOAT_EQ(a.feet[0].plant_time_s, 0.2f);
  EXPECT_EQ(a.ground.surface, SurfaceClass::kSlope);
  EXPECT_FLOAT_EQ(a.ground.ground_height_m, 0.25f);
  // The errored character has its message and no feet, like a nested answer.
  EXPECT_THAT(out.characters[1].error, HasSubstr("is NaN"));
  EXPECT_TRUE(out.characters[1].feet.empty());
}

TEST(ProtoConvert, APackedAnswerThatDoesNotFitTheRequestIsDataLoss) {
  CorrectionFrame out;
  const uint32_t counts[] = {2, 2};  // four feet; the answer has three
  const Status s = DecodeCorrectionFrame(PackedAnswer(), EngineFrame::kCanonical, counts, &out);
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_TRUE(out.characters.empty());
}

TEST(ProtoConvert, AnswersAreConvertedBackToTheEngineFrame) {
  pb::CorrectionFrame answer;
  pb::FootCorrection* f = answer.add_characters()->add_feet();
  f->mutable_ik_position()->set_y(0.5f);  // canonical up, meters
  f->mutable_ground_normal()->set_y(1.0f);
  f->mutable_ik_rotation()->set_w(1.0f);
  answer.mutable_characters(0)->mutable_ground()->set_ground_height_m(0.42f);
  CorrectionFrame out;
  ASSERT_TRUE(DecodeCorrectionFrame(answer, EngineFrame::kUnreal, {}, &out).ok());
  const FootCorrection& foot = out.characters[0].feet[0];
  EXPECT_FLOAT_EQ(foot.ik_position.z, 50.0f);  // Unreal up, centimeters
  EXPECT_FLOAT_EQ(foot.ground_normal.z, 1.0f);
  EXPECT_FLOAT_EQ(out.characters[0].ground.ground_height_m, 42.0f);
}

Mesh Quad() {
  Mesh mesh;
  mesh.name = "quad";
  mesh.positions = {0, 0, 0, 1, 0, 0, 1, 0, 1, 0, 0, 1, 5, 5, 5};  // vertex 4 unused
  mesh.indices = {0, 3, 2, 0, 2, 1};
  return mesh;
}

TEST(ProtoConvert, AnUploadChunkIsSelfContainedAndCarriesOnlyTheVerticesItUses) {
  const Mesh mesh = Quad();
  std::vector<uint32_t> remap(5, std::numeric_limits<uint32_t>::max());
  pb::MeshChunk chunk;
  EncodeMeshChunk(mesh, 1, 1, EngineFrame::kCanonical, &remap, &chunk);  // triangle 0 2 1
  EXPECT_THAT(chunk.indices(), ::testing::ElementsAre(0, 1, 2));
  EXPECT_THAT(chunk.positions(), ::testing::ElementsAre(0, 0, 0, 1, 0, 1, 1, 0, 0));
  EXPECT_EQ(chunk.name(), "quad");
  EXPECT_FALSE(chunk.has_layer());
  for (uint32_t r : remap) EXPECT_EQ(r, std::numeric_limits<uint32_t>::max());
}

TEST(ProtoConvert, AMirroringFrameKeepsTheWindingCounterClockwiseFromTheFront) {
  const Mesh mesh = Quad();
  std::vector<uint32_t> remap(5, std::numeric_limits<uint32_t>::max());
  pb::MeshChunk chunk;
  EncodeMeshChunk(mesh, 0, 1, EngineFrame::kUnity, &remap, &chunk);  // triangle 0 3 2
  // Corners 0 2 3 (two swapped), positions mirrored in x.
  EXPECT_THAT(chunk.indices(), ::testing::ElementsAre(0, 1, 2));
  EXPECT_THAT(chunk.positions(), ::testing::ElementsAre(0, 0, 0, -1, 0, 1, 0, 0, 1));
}

TEST(ProtoConvert, AMalformedMeshIsRefusedNamingTheMeshAndIndex) {
  Mesh mesh = Quad();
  mesh.indices[4] = 9;
  EXPECT_THAT(ValidateMesh(mesh, 2).message(),
              HasSubstr("meshes[2].indices[4] is 9 (beyond 5 vertices)"));
  mesh = Quad();
  mesh.positions[1] = std::numeric_limits<float>::infinity();
  EXPECT_THAT(ValidateMesh(mesh, 0).message(), HasSubstr("meshes[0].positions[1]"));
  mesh = Quad();
  mesh.layer = 40;
  EXPECT_EQ(ValidateMesh(mesh, 0).code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(ValidateMesh(Quad(), 0).ok());
}

TEST(ProtoConvert, SettingsSurviveTheRoundTripFieldByField) {
  SolverSettings s;
  s.algorithm = Algorithm::kAnkle;
  s.foot_height_m = 0.1f;
  s.foot_lock = false;
  s.ik_layer_mask = 3;
  s.leg_length_m = 0.9f;
  s.planted_max_speed_mps = 2.5f;
  pb::SolverSettings proto;
  ToProto(s, &proto);
  EXPECT_TRUE(proto.has_foot_lock());
  EXPECT_FALSE(proto.foot_lock());
  EXPECT_FALSE(proto.has_toe_height_m());
  SolverSettings back;
  FromProto(proto, &back);
  EXPECT_EQ(back.algorithm, Algorithm::kAnkle);
  EXPECT_EQ(back.foot_height_m, 0.1f);
  EXPECT_EQ(back.foot_lock, false);
  EXPECT_EQ(back.ik_layer_mask, 3u);
  EXPECT_EQ(back.leg_length_m, 0.9f);
  EXPECT_EQ(back.planted_max_speed_mps, 2.5f);
  EXPECT_FALSE(back.toe_height_m.has_value());
}

}  // namespace
}  // namespace footfall::client
