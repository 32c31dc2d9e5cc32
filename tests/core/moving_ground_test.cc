// Moving ground (issue 14): a foot planted on a movable part rides it (translation and rotation)
// without sliding relative to it, and answers the part and the ground's velocity at its contact.
// The ground is analytic: one infinite slab top (the part's local plane y = 0) moved by a
// PartMotion; the animation stands still in the part's frame, carried by the "engine".
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <vector>

#include "server/core/solver.h"
#include "tests/core/solver_test_util.h"

namespace footfall::testing {
namespace {

constexpr double kDt = 1.0 / 60.0;
constexpr uint32_t kPart = 4;

// The plane y = 0 of a part's local frame, moved by `motion`; hits report the part.
class MovingPlane final : public core::GroundQuery {
 public:
  core::PartMotion motion;
  MovingPlane() { motion.part_id = kPart; }

  void CastRays(std::span<const core::GroundRay> rays,
                std::span<core::GroundHit> hits) const override {
    const glm::vec3 n = motion.rotation * glm::vec3(0, 1, 0);
    for (size_t i = 0; i < rays.size(); ++i) {
      const core::GroundRay& r = rays[i];
      core::GroundHit& h = hits[i] = core::GroundHit{};
      const float denom = glm::dot(n, r.direction);
      if (std::abs(denom) < 1e-6f) continue;
      const float t = glm::dot(motion.position - r.origin, n) / denom;
      if (t < 0.0f || t > r.max_distance_m) continue;
      h.hit = true;
      h.distance_m = t;
      h.point = r.origin + r.direction * t;
      h.normal = denom < 0.0f ? n : -n;
      h.front_face = denom < 0.0f;
      h.part_id = kPart;
    }
  }
  const core::PartMotion* FindPart(uint32_t id) const override {
    return id == kPart ? &motion : nullptr;
  }

  glm::vec3 ToWorld(const glm::vec3& local) const {
    return motion.position + motion.rotation * local;
  }
  glm::vec3 ToLocal(const glm::vec3& world) const {
    return glm::conjugate(motion.rotation) * (world - motion.position);
  }
};

// How the part moves at time t (seconds): sets position, rotation and velocities.
using MotionAt = void (*)(double t, core::PartMotion* motion);

struct Ride {
  float max_slide_m = 0.0f;         // of the planted target relative to the part, after the lock
  float max_height_error_m = 0.0f;  // |local ankle height - foot height|: sinking or floating
  bool always_locked = true;
  uint32_t part_id = 0;
  glm::vec3 last_velocity{0.0f};
  glm::vec3 expected_velocity{0.0f};
};

// A 2-foot character standing still on the part, its root at `root_local` in the part's frame,
// for `seconds` at 60 Hz on a stream.
Ride RunRide(MotionAt motion_at, const glm::vec3& root_local, double seconds) {
  MovingPlane ground;
  core::SolverSettings settings;
  core::CharacterState state;
  Ride ride;
  std::vector<glm::vec3> locked_local(2);
  const int frames = static_cast<int>(seconds / kDt);
  for (int i = 0; i < frames; ++i) {
    const double t = i * kDt;
    motion_at(t, &ground.motion);
    std::vector<core::FootInput> feet;
    for (float side : {-0.12f, 0.12f}) {
      const glm::vec3 ankle_local = root_local + glm::vec3(side, 0.08f, 0.0f);
      const glm::quat rotation = ground.motion.rotation;
      feet.push_back(Foot(ground.ToWorld(ankle_local), rotation, 1.0f));
    }
    const glm::vec3 root = ground.ToWorld(root_local);
    const core::CharacterInput input = Character(feet, root, ground.motion.PointVelocity(root), t);
    const core::CharacterOutput out = Solve(ground, settings, input, &state);
    for (size_t f = 0; f < 2; ++f) {
      const core::FootOutput& o = out.feet[f];
      const glm::vec3 local = ground.ToLocal(o.ik_position);
      if (i < 2) {
        locked_local[f] = local;
        continue;
      }
      ride.always_locked = ride.always_locked && o.locked;
      ride.max_slide_m = std::max(ride.max_slide_m, glm::distance(local, locked_local[f]));
      ride.max_height_error_m = std::max(ride.max_height_error_m, std::abs(local.y - 0.08f));
      ride.part_id = o.ground_part_id;
      ride.last_velocity = o.ground_velocity_mps;
      ride.expected_velocity = ground.motion.PointVelocity(o.ground_point);
    }
  }
  return ride;
}

void Elevator(double t, core::PartMotion* m) {  // 3 m in 4 s
  m->position = {0.0f, 0.75f * static_cast<float>(t), 0.0f};
  m->velocity_mps = {0.0f, 0.75f, 0.0f};
}
void Turntable(double t, core::PartMotion* m) {  // 30 deg/s about +Y
  const float w = 30.0f * kRadPerDeg;
  m->rotation = glm::angleAxis(w * static_cast<float>(t), glm::vec3(0, 1, 0));
  m->angular_velocity_rps = {0.0f, w, 0.0f};
}
void Walkway(double t, core::PartMotion* m) {  // 1 m/s along +X
  m->position = {static_cast<float>(t), 0.0f, 0.0f};
  m->velocity_mps = {1.0f, 0.0f, 0.0f};
}
void Deck(double t, core::PartMotion* m) {  // rolling +-10 deg about +Z, period 4 s
  const float w = 2.0f * kPi / 4.0f;
  const float amplitude = 10.0f * kRadPerDeg;
  const float angle = amplitude * std::sin(w * static_cast<float>(t));
  m->rotation = glm::angleAxis(angle, glm::vec3(0, 0, 1));
  m->angular_velocity_rps = {0.0f, 0.0f, amplitude * w * std::cos(w * static_cast<float>(t))};
}

void ExpectRides(const Ride& ride) {
  EXPECT_TRUE(ride.always_locked);
  EXPECT_LT(ride.max_slide_m, 0.01f);
  EXPECT_LT(ride.max_height_error_m, 0.01f);
  EXPECT_EQ(ride.part_id, kPart);
  EXPECT_LT(glm::distance(ride.last_velocity, ride.expected_velocity), 1e-3f);
}

TEST(MovingGroundTest, AFootOnAnElevatorRisesWithItWithoutSinking) {
  const Ride ride = RunRide(Elevator, {0.3f, 0.0f, -0.2f}, 4.0);
  ExpectRides(ride);
  EXPECT_NEAR(ride.last_velocity.y, 0.75f, 1e-4f);
}

TEST(MovingGroundTest, AFootOnATurntableTurnsWithItWithoutSliding) {
  const Ride ride = RunRide(Turntable, {2.0f, 0.0f, 0.0f}, 4.0);
  ExpectRides(ride);
  EXPECT_GT(glm::length(ride.last_velocity), 0.9f);  // ~1.05 m/s at 2 m
}

TEST(MovingGroundTest, AFootOnAMovingWalkwayTravelsWithIt) {
  const Ride ride = RunRide(Walkway, {0.0f, 0.0f, 0.0f}, 4.0);
  ExpectRides(ride);  // 4 m of travel: a world pin would have been released after 0.15 m
  EXPECT_NEAR(ride.last_velocity.x, 1.0f, 1e-4f);
}

TEST(MovingGroundTest, AFootOnARollingDeckRollsWithIt) {
  ExpectRides(RunRide(Deck, {1.5f, 0.0f, 0.5f}, 8.0));
}

TEST(MovingGroundTest, PlantPredictionLandsWhereTheRisingElevatorWillBe) {
  // An elevator floor at y = 1 rising at 0.75 m/s; a swinging foot (contact 0.1) 0.1 m above it
  // lands in 0.2 s (the default descent, 0.5 m/s), by when the floor is 0.15 m higher.
  MovingPlane ground;
  ground.motion.position = {0.0f, 1.0f, 0.0f};
  ground.motion.velocity_mps = {0.0f, 0.75f, 0.0f};
  core::SolverSettings settings;
  settings.algorithm = core::Algorithm::kAnkle;
  settings.probe_count = 1;
  const std::vector<core::FootInput> feet = {Foot({0.0f, 1.18f, 0.0f}, YawPitchRoll(0.0f), 0.1f)};
  const core::FootOutput foot =
      Solve(ground, settings, Character(feet, {0.0f, 1.0f, 0.0f})).feet[0];
  ASSERT_TRUE(foot.plant_predicted);
  EXPECT_NEAR(foot.plant_time_s, 0.2f, 1e-4f);
  EXPECT_NEAR(foot.plant_point.y, 1.0f + 0.75f * 0.2f, 1e-4f);
  EXPECT_NEAR(foot.plant_point.x, 0.0f, 1e-5f);  // the same landing spot
}

TEST(MovingGroundTest, PlantPredictionTurnsTheNormalWithARollingDeck) {
  // A deck through the origin rolling about +Z at 0.5 rad/s: in the 0.2 s to the landing its
  // normal turns 0.1 rad.
  MovingPlane ground;
  ground.motion.angular_velocity_rps = {0.0f, 0.0f, 0.5f};
  core::SolverSettings settings;
  settings.algorithm = core::Algorithm::kAnkle;
  settings.probe_count = 1;
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.18f, 0.0f}, YawPitchRoll(0.0f), 0.1f)};
  const core::FootOutput foot =
      Solve(ground, settings, Character(feet, {0.0f, 0.0f, 0.0f})).feet[0];
  ASSERT_TRUE(foot.plant_predicted);
  EXPECT_NEAR(AngleDeg(foot.plant_normal, glm::vec3(0, 1, 0)), 0.1f / kRadPerDeg, 1e-2f);
  EXPECT_LT(foot.plant_normal.x, 0.0f);  // turned about +Z: +Y toward -X
}

TEST(MovingGroundTest, StaticGroundAnswersPartZeroAndNoVelocity) {
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.08f, 0.0f}, YawPitchRoll(0.0f))};
  const core::CharacterOutput out = Solve(ground, core::SolverSettings{}, Character(feet));
  EXPECT_TRUE(out.feet[0].grounded);
  EXPECT_EQ(out.feet[0].ground_part_id, 0u);
  EXPECT_EQ(out.feet[0].ground_velocity_mps, glm::vec3(0.0f));
}

TEST(MovingGroundTest, StatelessAnswerGivesTheGroundVelocityAtTheContactPoint) {
  MovingPlane ground;
  Turntable(1.0, &ground.motion);
  const glm::vec3 ankle = ground.ToWorld({0.0f, 0.08f, 3.0f});
  const std::vector<core::FootInput> feet = {Foot(ankle, ground.motion.rotation)};
  const core::CharacterOutput out = Solve(ground, core::SolverSettings{}, Character(feet));
  const core::FootOutput& o = out.feet[0];
  ASSERT_TRUE(o.grounded);
  EXPECT_EQ(o.ground_part_id, kPart);
  // w x r at the ground point (under the toe base, ~3.1 m from the axis): 30 deg/s * |r|,
  // horizontal, perpendicular to r.
  const glm::vec3 r(o.ground_point.x, 0.0f, o.ground_point.z);
  EXPECT_GT(glm::length(r), 3.0f);
  EXPECT_NEAR(glm::length(o.ground_velocity_mps), 30.0f * kRadPerDeg * glm::length(r), 1e-3f);
  EXPECT_NEAR(o.ground_velocity_mps.y, 0.0f, 1e-5f);
  EXPECT_NEAR(glm::dot(glm::normalize(r), o.ground_velocity_mps), 0.0f, 1e-3f);
}

}  // namespace
}  // namespace footfall::testing
