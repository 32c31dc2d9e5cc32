// The BVH reader: grammar, channel orders, forward kinematics, errors with line numbers; and the
// clip built from the real CMU file (skipped when ../shared/data is absent).
#include "tests/replay/bvh.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>
#include <string>

#include "tests/replay/clip.h"
#include "tests/replay/clip_contact.h"
#include "tests/test_data.h"

namespace footfall::replay {
namespace {

// A root with position channels, a child whose rotation channels come in X Z Y order, and an
// End Site; two frames.
constexpr const char* kTiny = R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Leg
  {
    OFFSET 0 -10 0
    CHANNELS 3 Xrotation Zrotation Yrotation
    End Site
    {
      OFFSET 0 0 5
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
1 2 3 0 0 0 0 0 0
0 100 0 90 0 0
  0 90 0
)";

TEST(BvhTest, ParsesJointsChannelsAndFrameValuesAcrossLines) {
  auto clip = ParseBvh(kTiny, "tiny.bvh");
  ASSERT_TRUE(clip.ok()) << clip.status().message();
  ASSERT_EQ(clip->joints.size(), 3u);
  EXPECT_EQ(clip->joints[0].name, "Hips");
  EXPECT_EQ(clip->joints[1].name, "Leg");
  EXPECT_EQ(clip->joints[1].parent, 0);
  EXPECT_TRUE(clip->joints[2].end_site);
  EXPECT_EQ(clip->joints[2].name, "Leg/End");
  EXPECT_EQ(clip->channel_count, 9u);
  EXPECT_EQ(clip->joints[1].first_channel, 6u);
  EXPECT_EQ(clip->joints[1].channels[0], BvhChannel::kXrotation);
  EXPECT_EQ(clip->joints[1].channels[1], BvhChannel::kZrotation);
  EXPECT_EQ(clip->frame_count, 2u);
  EXPECT_DOUBLE_EQ(clip->frame_time_s, 0.5);
  // The second frame's values span two lines.
  EXPECT_FLOAT_EQ(clip->FrameValues(1)[1], 100.0f);
  EXPECT_FLOAT_EQ(clip->FrameValues(1)[7], 90.0f);
  EXPECT_EQ(clip->FindJoint("Leg"), 1);
  EXPECT_EQ(clip->FindJoint("leg"), -1);
}

TEST(BvhTest, ForwardKinematicsAddsPositionChannelsAndScalesToMeters) {
  auto clip = ParseBvh(kTiny, "tiny.bvh");
  ASSERT_TRUE(clip.ok());
  BvhPose pose;
  ComputePose(*clip, 0, 0.01f, &pose);  // centimeters
  EXPECT_NEAR(pose.positions_m[0].x, 0.01f, 1e-6f);
  EXPECT_NEAR(pose.positions_m[0].y, 0.02f, 1e-6f);
  EXPECT_NEAR(pose.positions_m[1].y, 0.02f - 0.10f, 1e-6f);
  EXPECT_NEAR(pose.positions_m[2].z, 0.03f + 0.05f, 1e-6f);
}

TEST(BvhTest, RotationChannelsComposeInTheOrderListed) {
  // Frame 1: root Zrotation 90 (listed first, so it is the outermost); Leg Zrotation 90 after
  // an Xrotation of 0. Root: Rz(90) maps the leg's offset (0, -10, 0) to (10, 0, 0).
  auto clip = ParseBvh(kTiny, "tiny.bvh");
  ASSERT_TRUE(clip.ok());
  BvhPose pose;
  ComputePose(*clip, 1, 1.0f, &pose);
  EXPECT_NEAR(pose.positions_m[1].x, 10.0f, 1e-4f);
  EXPECT_NEAR(pose.positions_m[1].y, 100.0f, 1e-4f);
  // The end site (0, 0, 5) under Rz(90) * Rz(90) (a z offset is unchanged by z rotations).
  EXPECT_NEAR(pose.positions_m[2].z, 5.0f, 1e-4f);
  // Order matters: X then Y is not Y then X.
  constexpr const char* kXy = R"(HIERARCHY
ROOT A
{
  OFFSET 0 0 0
  CHANNELS 2 Xrotation Yrotation
  End Site
  {
    OFFSET 0 0 1
  }
}
MOTION
Frames: 1
Frame Time: 1
90 90
)";
  auto xy = ParseBvh(kXy, "xy.bvh");
  ASSERT_TRUE(xy.ok()) << xy.status().message();
  ComputePose(*xy, 0, 1.0f, &pose);
  // R = Rx(90) * Ry(90): Ry(90) takes +Z to +X first, then Rx(90) leaves +X alone.
  EXPECT_NEAR(pose.positions_m[1].x, 1.0f, 1e-5f);
  EXPECT_NEAR(pose.positions_m[1].y, 0.0f, 1e-5f);
}

struct BadBvh {
  const char* name;
  std::string text;
  std::string message;  // expected substring, with the line number
};

class BvhErrorTest : public ::testing::TestWithParam<BadBvh> {};

TEST_P(BvhErrorTest, NamesTheLine) {
  auto clip = ParseBvh(GetParam().text, "bad.bvh");
  ASSERT_FALSE(clip.ok());
  EXPECT_NE(clip.status().message().find(GetParam().message), std::string::npos)
      << clip.status().message();
}

INSTANTIATE_TEST_SUITE_P(
    Malformed, BvhErrorTest,
    ::testing::Values(
        BadBvh{"NoHierarchy", "ROOT A\n{\n}\n", "bad.bvh:1: expected HIERARCHY"},
        BadBvh{"MissingOffset", "HIERARCHY\nROOT A\n{\n  CHANNELS 1 Xrotation\n}\n",
               "bad.bvh:4: expected OFFSET, found 'CHANNELS'"},
        BadBvh{"UnknownChannel",
               "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 2 Xrotation Wrotation\n}\n",
               "bad.bvh:5: joint 'A' channel 2 of 2 is 'Wrotation'"},
        BadBvh{"NotANumber", "HIERARCHY\nROOT A\n{\n OFFSET 0 zero 0\n}\n",
               "bad.bvh:4: expected a number for an OFFSET coordinate, found 'zero'"},
        BadBvh{"MissingBrace",
               "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\nMOTION\nFrames: 0\nFrame Time: 1\n",
               "bad.bvh:5: in joint 'A': expected JOINT, End Site or '}', found 'MOTION'"},
        BadBvh{"ZeroFrameTime",
               "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n}\nMOTION\nFrames: 0\nFrame Time: 0\n",
               "bad.bvh:8: Frame Time: 0 must be > 0"},
        BadBvh{"TooFewValues",
               "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 2 Xrotation Yrotation\n}\n"
               "MOTION\nFrames: 2\nFrame Time: 1\n1 2\n3\n",
               "frame 1 has 1 of 2 values: the file ends early"},
        BadBvh{"TooManyValues",
               "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 1 Xrotation\n}\n"
               "MOTION\nFrames: 1\nFrame Time: 1\n1\n2\n",
               "bad.bvh:11: '2' after the last of 1 frames"}),
    [](const ::testing::TestParamInfo<BadBvh>& info) { return std::string(info.param.name); });

TEST(FootClipTest, MissingJointIsNamedWithTheJointsThatExist) {
  auto bvh = ParseBvh(kTiny, "tiny.bvh");
  ASSERT_TRUE(bvh.ok());
  auto clip = MakeFootClip(*bvh, "tiny.bvh", {});
  ASSERT_FALSE(clip.ok());
  EXPECT_NE(clip.status().message().find("no joint 'LeftAnkle' for the left ankle (joints: "
                                         "Hips, Leg)"),
            std::string::npos)
      << clip.status().message();
}

TEST(FootClipTest, TheCmuWalkHasItsFeetOnItsOwnFloor) {
  FOOTFALL_REQUIRE_DATA("mocap/cmu_131_01_walk.bvh");
  auto bvh = LoadBvhFile(testing::DataPath("mocap/cmu_131_01_walk.bvh"));
  ASSERT_TRUE(bvh.ok()) << bvh.status().message();
  EXPECT_EQ(bvh->frame_count, 995u);
  EXPECT_NEAR(bvh->frame_time_s, 1.0 / 120.0, 1e-5);
  auto clip = MakeFootClip(*bvh, "cmu_131_01_walk.bvh", {});
  ASSERT_TRUE(clip.ok()) << clip.status().message();
  // Thigh + shin of the CMU skeleton (bone offsets in the file): about 0.80 m.
  EXPECT_NEAR(clip->leg_length_m[kLeft], 0.802f, 0.002f);
  EXPECT_NEAR(clip->leg_length_m[kRight], 0.800f, 0.002f);
  // The ankle sits 2-4 cm above the toe base on a flat foot; the floor is near y = 0.
  EXPECT_GT(clip->foot_height_m, clip->toe_height_m + 0.02f);
  EXPECT_LT(clip->foot_height_m, clip->toe_height_m + 0.04f);
  EXPECT_NEAR(clip->floor_y_m, 0.0f, 0.04f);
  // A flat, still foot's canonical up is world up.
  const ClipContacts contacts = AnalyzeContacts(*clip);
  for (size_t foot = 0; foot < kFeet; ++foot) {
    EXPECT_GE(contacts.feet[foot].phases.size(), 4u) << "foot " << foot;
    int flat = 0, counted = 0;
    for (size_t f = 0; f < clip->frames.size(); ++f) {
      if (!contacts.feet[foot].heel_down[f] || !contacts.feet[foot].ball_down[f]) continue;
      ++counted;
      const glm::vec3 up = clip->frames[f].feet[foot].rotation * glm::vec3(0, 1, 0);
      if (up.y > std::cos(glm::radians(30.0f))) ++flat;
    }
    EXPECT_GT(flat, counted * 8 / 10) << "foot " << foot;
  }
}

}  // namespace
}  // namespace footfall::replay
