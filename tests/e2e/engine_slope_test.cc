// A slope that rises to the character's right, described in Unity's frame and in Unreal's, uploaded
// and solved through sessions in those frames: the returned foot tilts the same, correct way in
// each engine's own frame (its up leans to the character's left, downhill, by the slope angle),
// and just as a canonical baseline does.
//
//   Seen from behind the character (it faces into the page):
//
//        foot up  world up
//              \  |                                 ___---
//               \ |                          ___---   the ground rises to the right
//                \|                   ___---
//   left  --------+-------- right ---
//
//   foot up . right = -sin(slope), foot up . world up = cos(slope): perpendicular to the ground.
#include <gtest/gtest.h>

#include <cmath>
#include <tuple>
#include <utility>

#include "footfall/client.h"
#include "footfall/engine_frame.h"
#include "tests/client/frames.h"
#include "tests/client/server_process.h"

namespace footfall::testing {
namespace {

using std::chrono::milliseconds;

constexpr float kSlopeDeg = 20.0f;
const float kTan = std::tan(kSlopeDeg * 3.14159265f / 180.0f);
const float kSin = std::sin(kSlopeDeg * 3.14159265f / 180.0f);
const float kCos = std::cos(kSlopeDeg * 3.14159265f / 180.0f);

float Dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 Scale(const Vec3& v, float s) { return {v.x * s, v.y * s, v.z * s}; }
Vec3 Add(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }

// A plane through the origin rising to `right` (engine units per unit along it: kTan), as a
// 20 x 20 m square around the origin, in `frame`'s coordinates and length unit.
UploadLevelRequest Slope(EngineFrame frame, const std::string& id) {
  const Vec3 forward = ModelForward(frame), right = ModelRight(frame), up = ModelUp(frame);
  const float half = LengthFromCanonical(frame, 10.0f);
  UploadLevelRequest request;
  request.level_id = id;
  Mesh& mesh = request.meshes.emplace_back();
  mesh.name = "slope";
  for (const auto& [f, r] : {std::pair{-1.0f, -1.0f}, {1.0f, -1.0f}, {1.0f, 1.0f}, {-1.0f, 1.0f}}) {
    const Vec3 p =
        Add(Add(Scale(forward, f * half), Scale(right, r * half)), Scale(up, r * half * kTan));
    mesh.positions.insert(mesh.positions.end(), {p.x, p.y, p.z});
  }
  mesh.indices = {0, 1, 2, 0, 2, 3};
  return request;
}

struct Tilt {
  float up_along_right;  // the returned foot's up . the character's right
  float up_along_up;     // . world up
  float forward_along_forward;
  float height_above_plane;  // ik position above the plane along its normal, engine units
};

// One character at the origin facing the engine's forward, identity orientation in `frame`
// (so the engine's model axes are the world axes), feet planted left and right of the origin.
Tilt SolveOnSlope(Client* client, EngineFrame frame) {
  const std::string id = std::string("slope_") + EngineFrameName(frame);
  auto info = client->UploadLevel(Slope(frame, id), frame);
  EXPECT_TRUE(info.ok()) << info.status().ToString();
  SessionOptions options;
  options.level_id = id;
  options.frame = frame;
  options.settings = SolverSettings{};
  options.settings->smoothing_hz = 0.0f;
  options.settings->algorithm = Algorithm::kAnkle;
  auto session = client->OpenSession(options);
  EXPECT_TRUE(session.ok());
  if (!session.ok()) return {};
  const Vec3 forward = ModelForward(frame), right = ModelRight(frame), up = ModelUp(frame);
  const float ankle_height = LengthFromCanonical(frame, kAnkleHeightM);
  PoseFrame pose;
  CharacterPose& c = pose.characters.emplace_back();
  c.character_id = 1;
  c.root_rotation = Quat{};  // engine identity: facing the engine's forward
  for (float side : {-1.0f, 1.0f}) {
    FootPose& foot = c.feet.emplace_back();
    const float r = side * LengthFromCanonical(frame, 0.1f);
    // The animation knows no slope: ankles at ankle height above the slope's height here.
    foot.ankle_position = Add(Scale(right, r), Scale(up, r * kTan + ankle_height));
    foot.ankle_rotation = Quat{};
    foot.contact_weight = 1.0f;
  }
  CorrectionFrame answer;
  const Status status = (*session)->Correct(pose, milliseconds(10000), &answer);
  EXPECT_TRUE(status.ok()) << status.ToString();
  if (!status.ok() || answer.characters.empty() || answer.characters[0].feet.size() != 2) return {};
  const FootCorrection& foot = answer.characters[0].feet[1];  // the right foot
  EXPECT_TRUE(foot.grounded);
  // The ground normal, in the engine's frame, leans left by the slope angle.
  EXPECT_NEAR(Dot(foot.ground_normal, right), -kSin, 1e-3f) << EngineFrameName(frame);
  EXPECT_NEAR(Dot(foot.ground_normal, up), kCos, 1e-3f) << EngineFrameName(frame);
  const Vec3 foot_up = Rotate(foot.ik_rotation, up);
  const Vec3 foot_forward = Rotate(foot.ik_rotation, forward);
  const Vec3 normal{-kSin * right.x + kCos * up.x, -kSin * right.y + kCos * up.y,
                    -kSin * right.z + kCos * up.z};
  return {Dot(foot_up, right), Dot(foot_up, up), Dot(foot_forward, forward),
          Dot(foot.ik_position, normal)};
}

class EngineSlope : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(server_.address().empty()) << server_.log();
    auto client = Client::Connect(server_.address(), TestClientOptions());
    ASSERT_TRUE(client.ok()) << client.status().ToString();
    client_ = std::move(*client);
  }
  ServerProcess server_;
  std::unique_ptr<Client> client_;
};

TEST_F(EngineSlope, ASlopeRisingToTheRightTiltsTheFootLeftInUnityAsInUnrealAsInCanonical) {
  const Tilt canonical = SolveOnSlope(client_.get(), EngineFrame::kCanonical);
  const Tilt unity = SolveOnSlope(client_.get(), EngineFrame::kUnity);
  const Tilt unreal = SolveOnSlope(client_.get(), EngineFrame::kUnreal);
  for (const auto& [name, tilt, unit_m] :
       {std::tuple{"canonical", canonical, 1.0f}, std::tuple{"unity", unity, 1.0f},
        std::tuple{"unreal", unreal, 0.01f}}) {
    SCOPED_TRACE(name);
    // The foot's up leans to the character's left (downhill) by the slope angle...
    EXPECT_NEAR(tilt.up_along_right, -kSin, 2e-3f);
    EXPECT_NEAR(tilt.up_along_up, kCos, 2e-3f);
    // ... it still points where the character faces (the slope does not climb forward) ...
    EXPECT_NEAR(tilt.forward_along_forward, 1.0f, 2e-3f);
    // ... and its sole rests on the slope: the ankle one ankle height above it.
    EXPECT_NEAR(tilt.height_above_plane * unit_m, kAnkleHeightM, 2e-3f);
  }
  // The same answer, whichever engine described the slope.
  EXPECT_NEAR(unity.up_along_right, canonical.up_along_right, 1e-4f);
  EXPECT_NEAR(unreal.up_along_right, canonical.up_along_right, 1e-4f);
}

}  // namespace
}  // namespace footfall::testing
