// Moving ground end to end (issue 14): a footfall-server process, the client library, and the
// four scenarios of the issue on a generated level (a static floor 1 m down and an 8 x 8 m
// platform uploaded as part 1): an elevator rising 3 m in 4 s, a platform turning at 30 deg/s
// with a character standing and then walking on it, a walkway at 1 m/s, a deck rolling +-10 deg.
// Full configuration (the server's defaults: toes algorithm, 5 probes, locking, smoothing,
// pelvis). Measured relative to the part: the planted foot's slide in the part's frame (per
// stance, from the frame its lock was taken), and its sole against the moved mesh (the platform
// is the plane y = 0 of its own frame, so the sole's height in that frame is exact).
// Targets: slide p95 < 1 cm, no penetration deeper than 1 cm, float (sole > 1 cm above) < 1%.
// Then the engine frames: Unreal (cm, Z up) and Unity (left-handed) part transforms in, ground
// velocities back in the engine's frame.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "footfall/client.h"
#include "footfall/engine_frame.h"
#include "tests/client/frames.h"
#include "tests/client/server_process.h"

namespace footfall::testing {
namespace {

using std::chrono::milliseconds;

constexpr double kDt = 1.0 / 60.0;
constexpr float kPi = 3.14159265358979f;
constexpr uint32_t kPart = 1;

Vec3 Add(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec3 Sub(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
float Length(const Vec3& v) { return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }
Quat AxisAngle(const Vec3& unit_axis, float angle_rad) {
  const float s = std::sin(angle_rad / 2);
  return {unit_axis.x * s, unit_axis.y * s, unit_axis.z * s, std::cos(angle_rad / 2)};
}
Quat Conjugate(const Quat& q) { return {-q.x, -q.y, -q.z, q.w}; }
// The twist of `q` about +Y (its yaw), unit.
Quat YawOf(const Quat& q) {
  const float n = std::sqrt(q.y * q.y + q.w * q.w);
  return n > 0.0f ? Quat{0.0f, q.y / n, 0.0f, q.w / n} : Quat{};
}

// A static floor at y = -1 and the platform (part 1): an 8 x 8 m square at y = 0 of its frame.
UploadLevelRequest PlatformLevel(const std::string& id) {
  UploadLevelRequest request = FloorLevel(id, -1.0f);
  Mesh& platform = request.meshes.emplace_back();
  platform.name = "platform";
  platform.part_id = kPart;
  platform.positions = {-4, 0, -4, -4, 0, 4, 4, 0, 4, 4, 0, -4};
  platform.indices = {0, 1, 2, 0, 2, 3};
  return request;
}

// Where the platform stands at t (canonical): transform and velocities.
using MotionAt = PartTransform (*)(double t);

PartTransform Elevator(double t) {  // 3 m in 4 s
  PartTransform p;
  p.part_id = kPart;
  p.position = {0.0f, 0.75f * static_cast<float>(t), 0.0f};
  p.velocity = Vec3{0.0f, 0.75f, 0.0f};
  p.angular_velocity = Vec3{};
  return p;
}
PartTransform Turntable(double t) {  // 30 deg/s about +Y
  PartTransform p;
  p.part_id = kPart;
  const float w = 30.0f * kPi / 180.0f;
  p.rotation = AxisAngle({0, 1, 0}, w * static_cast<float>(t));
  p.velocity = Vec3{};
  p.angular_velocity = Vec3{0.0f, w, 0.0f};
  return p;
}
PartTransform Walkway(double t) {  // 1 m/s along +X
  PartTransform p;
  p.part_id = kPart;
  p.position = {static_cast<float>(t) - 2.0f, 0.0f, 0.0f};
  p.velocity = Vec3{1.0f, 0.0f, 0.0f};
  p.angular_velocity = Vec3{};
  return p;
}
PartTransform Deck(double t) {  // rolling +-10 deg about +Z, period 4 s
  PartTransform p;
  p.part_id = kPart;
  const float w = 2.0f * kPi / 4.0f, amplitude = 10.0f * kPi / 180.0f;
  p.rotation = AxisAngle({0, 0, 1}, amplitude * std::sin(w * static_cast<float>(t)));
  p.velocity = Vec3{};
  p.angular_velocity = Vec3{0.0f, 0.0f, amplitude * w * std::cos(w * static_cast<float>(t))};
  return p;
}

Vec3 ToWorld(const PartTransform& p, const Vec3& local) {
  return Add(p.position, Rotate(p.rotation, local));
}
Vec3 ToLocal(const PartTransform& p, const Vec3& world) {
  return Rotate(Conjugate(p.rotation), Sub(world, p.position));
}

// The animation in the platform's frame: standing at `start` for stand_s, then walking along +Z
// at 1 m/s (1 s cycle, 0.6 s stance, 0.4 s swing, feet half a cycle apart, 1 m steps).
struct LocalFoot {
  Vec3 ankle;
  float contact = 1.0f;
};
LocalFoot FootAt(const Vec3& start, float side, double t, double stand_s) {
  const Vec3 base = Add(start, {side, 0.08f, 0.0f});
  if (t <= stand_s) return {base, 1.0f};
  const double walk = t - stand_s;
  const double offset = side < 0 ? 0.0 : 0.5;  // the left foot lifts first
  const double cycles = walk + offset;
  const double phase = cycles - std::floor(cycles);  // [0, 1): swing [0, 0.4), stance after
  // Steps taken before this cycle (each 1 m), the first cycle of the right foot a half step.
  const float steps = static_cast<float>(std::floor(cycles)) - static_cast<float>(offset);
  if (phase < 0.4) {
    const float s = static_cast<float>(phase / 0.4);
    const float z = std::max(0.0f, steps + s);
    return {Add(base, {0.0f, 0.1f * std::sin(kPi * s), z}), 0.0f};
  }
  return {Add(base, {0.0f, 0.0f, std::max(0.0f, steps + 1.0f)}), 1.0f};
}

struct RideReport {
  std::vector<float> slides_m;  // per stance, max slide relative to the part after the lock
  int planted_frames = 0;
  int penetrating_frames = 0;  // sole more than 1 cm under the moved mesh
  int floating_frames = 0;     // sole more than 1 cm above it
  float deepest_m = 0.0f;
  int on_part_frames = 0;  // answers naming the part
  float worst_velocity_error_mps = 0.0f;

  float SlideP95() const {
    if (slides_m.empty()) return 0.0f;
    std::vector<float> s = slides_m;
    std::sort(s.begin(), s.end());
    return s[static_cast<size_t>(0.95 * static_cast<double>(s.size() - 1) + 0.5)];
  }
  float FloatFraction() const {
    return planted_frames > 0 ? static_cast<float>(floating_frames) / planted_frames : 1.0f;
  }
};

RideReport RunScenario(Client* client, const std::string& level, MotionAt motion_at,
                       const Vec3& start_local, double stand_s, double total_s) {
  SessionOptions options;
  options.level_id = level;
  auto session = client->OpenSession(options);
  EXPECT_TRUE(session.ok());
  RideReport report;
  if (!session.ok()) return report;
  struct Stance {
    bool active = false;
    Vec3 pin_local;
    float max_slide = 0.0f;
  };
  Stance stances[2];
  const Quat facing = kFacingPlusX;  // the character faces +X of the part
  const int frames = static_cast<int>(total_s / kDt);
  for (int i = 0; i < frames; ++i) {
    const double t = i * kDt;
    const PartTransform part = motion_at(t);
    PoseFrame frame;
    frame.time_s = t;
    frame.parts.push_back(part);
    // The engine carries the character's capsule with the ground under it and turns it with the
    // part's yaw only (a capsule stays upright, as Unreal's based movement and Unity's character
    // controllers keep it): the animation is upright around a root that rides the part.
    const Quat yaw = YawOf(part.rotation);
    CharacterPose& c = frame.characters.emplace_back();
    c.character_id = 7;
    c.root_rotation = Multiply(yaw, facing);
    const double walk = std::max(0.0, t - stand_s);
    const Vec3 root_local = Add(start_local, {0.0f, 0.0f, static_cast<float>(walk)});
    c.root_position = ToWorld(part, root_local);
    const Vec3 local_velocity = Rotate(part.rotation, {0, 0, t > stand_s ? 1.0f : 0.0f});
    c.root_velocity =
        Add(Add(*part.velocity, Cross(*part.angular_velocity, Sub(c.root_position, part.position))),
            local_velocity);
    for (float side : {-0.1f, 0.1f}) {
      const LocalFoot lf = FootAt(start_local, side, t, stand_s);
      FootPose& foot = c.feet.emplace_back();
      // The animated ankle relative to the root, upright, turned with the part's yaw.
      foot.ankle_position = Add(c.root_position, Rotate(yaw, Sub(lf.ankle, root_local)));
      foot.ankle_rotation = c.root_rotation;
      foot.toe_position = Add(foot.ankle_position, Rotate(c.root_rotation, {0.0f, -0.05f, 0.13f}));
      foot.contact_weight = lf.contact;
    }
    CorrectionFrame answer;
    const Status status = (*session)->Correct(frame, milliseconds(10000), &answer);
    EXPECT_TRUE(status.ok()) << status.ToString();
    if (!status.ok() || answer.characters.size() != 1 || answer.characters[0].feet.size() != 2) {
      return report;
    }
    for (size_t f = 0; f < 2; ++f) {
      const FootCorrection& o = answer.characters[0].feet[f];
      Stance& stance = stances[f];
      const bool planted = c.feet[f].contact_weight.value_or(0.0f) >= 1.0f && o.locked;
      if (o.grounded && o.ground_part_id == kPart) {
        ++report.on_part_frames;
        const Vec3 r = Sub(o.ground_point, part.position);
        const Vec3 expected = Add(*part.velocity, Cross(*part.angular_velocity, r));
        report.worst_velocity_error_mps =
            std::max(report.worst_velocity_error_mps, Length(Sub(o.ground_velocity, expected)));
      }
      if (!planted) {
        if (stance.active) report.slides_m.push_back(stance.max_slide);
        stance = Stance{};
        continue;
      }
      const Vec3 local = ToLocal(part, o.ik_position);
      if (!stance.active) {
        stance.active = true;
        stance.pin_local = local;
      }
      stance.max_slide = std::max(stance.max_slide, Length(Sub(local, stance.pin_local)));
      // The platform is local y = 0 and a planted foot lies flat on it: the sole is the ankle
      // target less the ankle height, in the part's frame.
      const float sole_m = local.y - kAnkleHeightM;
      ++report.planted_frames;
      if (sole_m < -0.01f) ++report.penetrating_frames;
      if (sole_m > 0.01f) ++report.floating_frames;
      report.deepest_m = std::max(report.deepest_m, -sole_m);
    }
  }
  for (const Stance& s : stances) {
    if (s.active) report.slides_m.push_back(s.max_slide);
  }
  return report;
}

class MovingGroundE2e : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(server_.address().empty()) << server_.log();
    auto client = Client::Connect(server_.address(), TestClientOptions());
    ASSERT_TRUE(client.ok()) << client.status().ToString();
    client_ = std::move(*client);
    auto info = client_->UploadLevel(PlatformLevel("deck"));
    ASSERT_TRUE(info.ok()) << info.status().ToString();
    ASSERT_EQ(info->part_ids, std::vector<uint32_t>{kPart});
  }

  void ExpectTargets(const char* name, const RideReport& r, size_t min_stances) {
    std::printf(
        "%s: stances %zu, slide p95 %.4f m, planted frames %d, penetrating %d "
        "(deepest %.4f m), floating %.2f%%, worst ground velocity error %.5f m/s\n",
        name, r.slides_m.size(), r.SlideP95(), r.planted_frames, r.penetrating_frames, r.deepest_m,
        100.0f * r.FloatFraction(), r.worst_velocity_error_mps);
    EXPECT_GE(r.slides_m.size(), min_stances) << name;
    EXPECT_GT(r.planted_frames, 100) << name;
    EXPECT_GT(r.on_part_frames, 100) << name;
    EXPECT_LT(r.SlideP95(), 0.01f) << name;
    EXPECT_EQ(r.penetrating_frames, 0) << name << " deepest " << r.deepest_m;
    EXPECT_LT(r.FloatFraction(), 0.01f) << name;
    EXPECT_LT(r.worst_velocity_error_mps, 1e-3f) << name;
  }

  ServerProcess server_;
  std::unique_ptr<Client> client_;
};

TEST_F(MovingGroundE2e, AnElevatorRising3MetersIn4Seconds) {
  ExpectTargets("elevator", RunScenario(client_.get(), "deck", Elevator, {0, 0, 0}, 4.0, 4.0), 2);
}

TEST_F(MovingGroundE2e, APlatformTurningAt30DegreesPerSecondStoodOnThenWalkedOn) {
  ExpectTargets("turntable",
                RunScenario(client_.get(), "deck", Turntable, {1.5f, 0, -2.5f}, 2.0, 6.0), 6);
}

TEST_F(MovingGroundE2e, AMovingWalkwayAt1MeterPerSecond) {
  ExpectTargets("walkway", RunScenario(client_.get(), "deck", Walkway, {0, 0, 0}, 4.0, 4.0), 2);
}

TEST_F(MovingGroundE2e, ADeckRollingTenDegreesEachWay) {
  ExpectTargets("deck", RunScenario(client_.get(), "deck", Deck, {1.5f, 0, 0.5f}, 8.0, 8.0), 2);
}

// Unreal: an elevator rising 75 cm/s along Z (its up), sent in centimeters: the ground velocity
// comes back in centimeters per second along Z.
TEST_F(MovingGroundE2e, UnrealPartTransformsInAndGroundVelocityBackInCentimetersZUp) {
  UploadLevelRequest level;
  level.level_id = "lift_unreal";
  Mesh& lift = level.meshes.emplace_back();
  lift.name = "lift";
  lift.part_id = kPart;
  lift.positions = {-200, -200, 0, 200, -200, 0, 200, 200, 0, -200, 200, 0};  // cm, Z up
  lift.indices = {0, 1, 2, 0, 2, 3};
  ASSERT_TRUE(client_->UploadLevel(level, EngineFrame::kUnreal).ok());
  SessionOptions options;
  options.level_id = "lift_unreal";
  options.frame = EngineFrame::kUnreal;
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok());
  PoseFrame frame;
  PartTransform part;
  part.part_id = kPart;
  part.position = {0, 0, 150};  // 1.5 m up
  part.velocity = Vec3{0, 0, 75};
  frame.parts.push_back(part);
  CharacterPose& c = frame.characters.emplace_back();
  c.character_id = 1;
  c.root_position = {0, 0, 150};
  for (float side : {-10.0f, 10.0f}) {
    FootPose& foot = c.feet.emplace_back();
    foot.ankle_position = {0, side, 158};
    foot.contact_weight = 1.0f;
  }
  CorrectionFrame answer;
  ASSERT_TRUE((*session)->Correct(frame, milliseconds(10000), &answer).ok());
  ASSERT_EQ(answer.characters.size(), 1u);
  const FootCorrection& foot = answer.characters[0].feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_EQ(foot.ground_part_id, kPart);
  EXPECT_NEAR(foot.ground_point.z, 150.0f, 0.01f);
  EXPECT_NEAR(foot.ground_velocity.x, 0.0f, 1e-3f);
  EXPECT_NEAR(foot.ground_velocity.y, 0.0f, 1e-3f);
  EXPECT_NEAR(foot.ground_velocity.z, 75.0f, 1e-2f);
}

// Unity (left-handed): a turntable spun by Unity's own quaternion about +Y; the ground velocity
// comes back as Unity computes it, w x r in Unity's components.
TEST_F(MovingGroundE2e, UnityAngularVelocityInAndGroundVelocityBackInUnitysFrame) {
  UploadLevelRequest level = PlatformLevel("turn_unity");  // symmetric: the same in Unity
  ASSERT_TRUE(client_->UploadLevel(level, EngineFrame::kUnity).ok());
  SessionOptions options;
  options.level_id = "turn_unity";
  options.frame = EngineFrame::kUnity;
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok());
  PoseFrame frame;
  PartTransform part;
  part.part_id = kPart;
  part.rotation = AxisAngle({0, 1, 0}, 0.3f);
  part.velocity = Vec3{};
  part.angular_velocity = Vec3{0, 0.5f, 0};
  frame.parts.push_back(part);
  CharacterPose& c = frame.characters.emplace_back();
  c.character_id = 1;
  c.root_position = {2.0f, 0.0f, 1.0f};
  for (float side : {-0.1f, 0.1f}) {
    FootPose& foot = c.feet.emplace_back();
    foot.ankle_position = {2.0f + side, 0.08f, 1.0f};
    foot.contact_weight = 1.0f;
  }
  CorrectionFrame answer;
  ASSERT_TRUE((*session)->Correct(frame, milliseconds(10000), &answer).ok());
  ASSERT_EQ(answer.characters.size(), 1u);
  const FootCorrection& foot = answer.characters[0].feet[1];
  ASSERT_TRUE(foot.grounded);
  EXPECT_EQ(foot.ground_part_id, kPart);
  const Vec3 expected = Cross(*part.angular_velocity, foot.ground_point);
  EXPECT_NEAR(foot.ground_velocity.x, expected.x, 1e-3f);
  EXPECT_NEAR(foot.ground_velocity.y, expected.y, 1e-3f);
  EXPECT_NEAR(foot.ground_velocity.z, expected.z, 1e-3f);
  EXPECT_GT(Length(expected), 0.9f);
}

}  // namespace
}  // namespace footfall::testing
