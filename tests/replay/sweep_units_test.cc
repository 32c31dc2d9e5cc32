// The sweep's pieces without a server: joint and unit detection over the naming schemes of the
// common BVH conversions, the inserted T-pose frame, the generated terrains, contact agreement.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "tests/replay/bvh.h"
#include "tests/replay/clip.h"
#include "tests/replay/sweep.h"
#include "tests/replay/terrain_gen.h"

namespace footfall::replay {
namespace {

// A two-legged skeleton with the given names, leg offsets in `units` per meter, two frames.
std::string Skeleton(const std::string& hips, const std::string& l_hip, const std::string& l_knee,
                     const std::string& l_ankle, const std::string& l_toe,
                     const std::string& r_prefix_ankle, const std::string& r_toe, float units,
                     const std::string& frame0) {
  const auto leg = [&](const std::string& hip, const std::string& knee, const std::string& ankle,
                       const std::string& toe, float side) {
    return "JOINT " + hip + " { OFFSET " + std::to_string(side * 0.1f * units) +
           " 0 0 CHANNELS 3 Zrotation Yrotation Xrotation JOINT " + knee + " { OFFSET 0 " +
           std::to_string(-0.42f * units) + " 0 CHANNELS 3 Zrotation Yrotation Xrotation JOINT " +
           ankle + " { OFFSET 0 " + std::to_string(-0.42f * units) +
           " 0 CHANNELS 3 Zrotation Yrotation Xrotation JOINT " + toe + " { OFFSET 0 " +
           std::to_string(-0.05f * units) + " " + std::to_string(0.13f * units) +
           " CHANNELS 3 Zrotation Yrotation Xrotation End Site { OFFSET 0 0 " +
           std::to_string(0.05f * units) + " } } } } }\n";
  };
  return "HIERARCHY\nROOT " + hips +
         " { OFFSET 0 0 0 CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation "
         "Xrotation\n" +
         leg(l_hip, l_knee, l_ankle, l_toe, 1.0f) +
         leg("RightUpLeg", "RightLeg", r_prefix_ankle, r_toe, -1.0f) +
         "}\nMOTION\nFrames: 2\nFrame Time: 0.0083333\n" + frame0 + "\n" + "0 " +
         std::to_string(0.9f * units) +
         " 0 1.5 2.5 0.5 3.1 0.2 1.1 2.2 0.1 1.3 0.4 0.2 0.3 0.1 0.5 1.2 0.3 0.6 1.4 0.2 0.8 "
         "0.1 0.9 0.4 0.3 0.6 0.7 0.2\n";
}

std::string Zeros(float units) {
  std::string s = "0 " + std::to_string(0.9f * units) + " 0";
  for (int i = 0; i < 27; ++i) s += " 0";
  return s;
}

TEST(SweepUnitsTest, DetectsTheCgspeedNamesAndUnit) {
  const float units = 1.0f / 0.056444f;
  auto bvh = ParseBvh(Skeleton("Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase",
                               "RightFoot", "RightToeBase", units, Zeros(units)),
                      "cgspeed.bvh");
  ASSERT_TRUE(bvh.ok()) << bvh.status().message();
  auto joints = DetectClipJoints(*bvh, "cgspeed.bvh");
  ASSERT_TRUE(joints.ok()) << joints.status().message();
  EXPECT_EQ(joints->hips, "Hips");
  EXPECT_EQ(joints->left_ankle, "LeftFoot");
  EXPECT_EQ(joints->left_toe, "LeftToeBase");
  EXPECT_EQ(joints->right_ankle, "RightFoot");
  EXPECT_EQ(joints->right_toe, "RightToeBase");
  EXPECT_FLOAT_EQ(DetectUnitScale(*bvh, *joints), 0.056444f);
  // Frame 0 is all zeros (integers) and frame 1 is not: an inserted pose.
  EXPECT_TRUE(FirstFrameIsInsertedPose(*bvh, *joints, 0.056444f));
}

TEST(SweepUnitsTest, DetectsMixamoAndSuffixedNamesInCentimeters) {
  auto bvh =
      ParseBvh(Skeleton("mixamorig:Hips", "mixamorig:LeftUpLeg", "mixamorig:LeftLeg",
                        "mixamorig:LeftFoot", "mixamorig:LeftToeBase", "foot.R", "toes.R", 100.0f,
                        "0 90 0 0.5 0.1 0.2 0.3 0.1 0.1 0.2 0.1 0.3 0.4 0.2 0.3 0.1 "
                        "0.5 1.2 0.3 0.6 1.4 0.2 0.8 0.1 0.9 0.4 0.3 0.6 0.7 0.2"),
               "mixamo.bvh");
  ASSERT_TRUE(bvh.ok()) << bvh.status().message();
  auto joints = DetectClipJoints(*bvh, "mixamo.bvh");
  ASSERT_TRUE(joints.ok()) << joints.status().message();
  EXPECT_EQ(joints->hips, "mixamorig:Hips");
  EXPECT_EQ(joints->left_ankle, "mixamorig:LeftFoot");
  EXPECT_EQ(joints->left_toe, "mixamorig:LeftToeBase");
  EXPECT_EQ(joints->right_ankle, "foot.R");
  EXPECT_EQ(joints->right_toe, "toes.R");
  EXPECT_FLOAT_EQ(DetectUnitScale(*bvh, *joints), 0.01f);
  EXPECT_FALSE(FirstFrameIsInsertedPose(*bvh, *joints, 0.01f));
}

TEST(SweepUnitsTest, AClipWithoutAnklesNamesWhatIsMissing) {
  auto bvh = ParseBvh(Skeleton("Hips", "LeftUpLeg", "LeftLeg", "LeftShin2", "LeftToeBase",
                               "RightFoot", "RightToeBase", 1.0f, Zeros(1.0f)),
                      "odd.bvh");
  ASSERT_TRUE(bvh.ok());
  auto joints = DetectClipJoints(*bvh, "odd.bvh");
  ASSERT_FALSE(joints.ok());
  EXPECT_NE(joints.status().message().find("no left ankle"), std::string::npos);
  EXPECT_NE(joints.status().message().find("LeftShin2"), std::string::npos);
}

// Every generated terrain: up-facing ground where a foot can stand, inside its square, and the
// heights the spec asks for.
TEST(SweepUnitsTest, GeneratedTerrainsHaveTheirShapes) {
  ASSERT_GE(SweepTerrains().size(), 12u);
  for (const TerrainSpec& t : SweepTerrains()) {
    SCOPED_TRACE(t.name);
    const level::MeshData mesh = MakeTerrainMesh(t);
    ASSERT_GT(mesh.triangle_count(), 0u);
    float lo = 1e9f, hi = -1e9f;
    double up_area = 0.0;  // horizontal area of the up-facing triangles
    for (size_t i = 0; i < mesh.triangle_count(); ++i) {
      glm::vec3 p[3];
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = mesh.indices[3 * i + static_cast<size_t>(k)];
        p[k] = {mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]};
        lo = std::min(lo, p[k].y);
        hi = std::max(hi, p[k].y);
        EXPECT_LE(std::abs(p[k].x - t.origin_m.x), 0.5f * t.size_m + 1e-2f);
      }
      const glm::vec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
      EXPECT_GE(n.y, -1e-6f) << "triangle " << i << " faces down";
      if (n.y > 0.0f) up_area += 0.5 * n.y;
    }
    EXPECT_GE(up_area, 0.99 * t.size_m * t.size_m);  // ground over the whole square
    switch (t.kind) {
      case TerrainKind::kNoise:
        EXPECT_LE(hi - t.origin_m.y, t.amplitude_m * 1.01f);
        EXPECT_GE(hi - lo, 0.5f * t.amplitude_m);
        break;
      case TerrainKind::kStairs:
        EXPECT_NEAR(hi - lo, t.rise_m * std::max(3.0f, std::floor(0.5f * t.size_m / t.tread_m)),
                    1e-3f);
        break;
      case TerrainKind::kSlope:
        EXPECT_NEAR(hi - lo,
                    t.size_m * std::tan(t.angle_deg * 3.14159265f / 180.0f) *
                        (std::abs(std::cos(t.heading_deg * 3.14159265f / 180.0f)) +
                         std::abs(std::sin(t.heading_deg * 3.14159265f / 180.0f))),
                    0.05f);
        break;
      default:
        break;
    }
  }
  EXPECT_FALSE(FindTerrain("nope").ok());
  EXPECT_TRUE(FindTerrain("stairs_r15_t30").ok());
}

TEST(SweepUnitsTest, ContactAgreementCountsFramesAndPhaseOffsets) {
  ClipContacts contacts;
  WalkerTrack track;
  const size_t n = 40;
  track.feet.resize(n);
  for (FootContacts& c : contacts.feet) {
    c.contact.assign(n, 0);
    for (size_t f = 10; f < 30; ++f) c.contact[f] = 1;
    c.phases = {{10, 30}};
  }
  // The server's left foot plants 1 frame late, the right 5 frames early.
  for (size_t f = 0; f < n; ++f) {
    track.feet[f][kLeft].contact_weight = f >= 11 && f < 30 ? 1.0f : 0.0f;
    track.feet[f][kRight].contact_weight = f >= 5 && f < 30 ? 1.0f : 0.0f;
  }
  const ContactAgreement a = MeasureContactAgreement(contacts, track);
  EXPECT_EQ(a.foot_frames, 2 * n);
  EXPECT_NEAR(a.recall, 39.0f / 40.0f, 1e-6f);
  EXPECT_NEAR(a.precision, 39.0f / 44.0f, 1e-6f);
  EXPECT_EQ(a.phases, 2u);
  EXPECT_FLOAT_EQ(a.phases_within_2, 0.5f);
}

}  // namespace
}  // namespace footfall::replay
