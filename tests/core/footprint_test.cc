// Footprint probes: several rays per foot, one support plane fitted to their hits, robust on step
// edges, rough ground and ledges; tilt clamped.
#include "server/core/footprint.h"

#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "server/core/solver.h"
#include "tests/core/analytic_ground.h"
#include "tests/core/solver_test_util.h"

namespace footfall::testing {
namespace {

using core::Algorithm;
using core::SolverSettings;

SolverSettings FiveProbeAnkle() {
  SolverSettings settings;
  settings.algorithm = Algorithm::kAnkle;
  settings.probe_count = 5;
  return settings;
}

core::GroundHit Hit(const glm::vec3& point, const glm::vec3& normal = core::kUp) {
  core::GroundHit hit;
  hit.hit = true;
  hit.point = point;
  hit.normal = glm::normalize(normal);
  return hit;
}

TEST(FootprintTest, LayoutsPlaceTheRaysAtHeelBallAndSides) {
  const core::FootprintLayout five = core::MakeFootprintLayout(5, 0.07f, 0.08f, 0.045f);
  EXPECT_EQ(five.count, 5u);
  EXPECT_TRUE(five.has_reference_ray);
  EXPECT_EQ(five.offsets_m[0], glm::vec2(0.0f, 0.0f));
  EXPECT_EQ(five.offsets_m[1], glm::vec2(-0.07f, 0.0f));
  EXPECT_EQ(five.offsets_m[2], glm::vec2(0.08f, 0.0f));
  // The sides at mid-foot: halfway between the heel and ball rays.
  EXPECT_FLOAT_EQ(five.offsets_m[3].x, 0.005f);
  EXPECT_FLOAT_EQ(five.offsets_m[3].y, 0.045f);
  EXPECT_FLOAT_EQ(five.offsets_m[4].x, 0.005f);
  EXPECT_FLOAT_EQ(five.offsets_m[4].y, -0.045f);
  const core::FootprintLayout three = core::MakeFootprintLayout(3, 0.07f, 0.08f, 0.045f);
  EXPECT_EQ(three.count, 3u);
  EXPECT_FALSE(three.has_reference_ray);
  EXPECT_EQ(three.offsets_m[1], glm::vec2(0.08f, 0.045f));
  EXPECT_EQ(core::MakeFootprintLayout(1, 0.07f, 0.08f, 0.045f).count, 1u);
}

// Passes every ray on to `inner` and keeps the rays of the first call (a character's batch).
class RecordingGround final : public core::GroundQuery {
 public:
  explicit RecordingGround(const core::GroundQuery& inner) : inner_(inner) {}
  void CastRays(std::span<const core::GroundRay> rays,
                std::span<core::GroundHit> hits) const override {
    if (first_batch_.empty()) first_batch_.assign(rays.begin(), rays.end());
    inner_.CastRays(rays, hits);
  }
  const std::vector<core::GroundRay>& first_batch() const { return first_batch_; }

 private:
  const core::GroundQuery& inner_;
  mutable std::vector<core::GroundRay> first_batch_;
};

TEST(FootprintTest, TheDefaultFootprintLiesUnderTheSoleWhateverTheAlgorithm) {
  //   the sole of a 1.8 m human, seen from above, foot facing right:
  //
  //      +--------------------------------+
  //      |  H        A    S        R  B   |   H heel, A ankle, S sides (mid-foot),
  //      +--------------------------------+   R toe base (the toes algorithm's reference),
  //     -0.06        0                  0.18  B ball; meters along the flattened forward
  //
  //   Every ray of either algorithm starts over the sole: heel to toe tip, +-0.05 m wide. A
  //   footprint laid out around the toe base would put the ball ray 0.21 m ahead of the ankle,
  //   past the toes. The toes algorithm's reference ray stays under the toe base.
  constexpr float kHeelBack = 0.06f, kToeTip = 0.18f, kHalfWidth = 0.05f, kSlack = 1e-5f;
  AnalyticGround floor;
  floor.AddFloor(0.0f);
  for (const Algorithm algorithm : {Algorithm::kAnkle, Algorithm::kToes}) {
    for (const uint32_t probes : {3u, 5u}) {
      for (int heading_deg = 0; heading_deg < 360; heading_deg += 45) {
        for (const float pitch_deg : {0.0f, 20.0f}) {
          const float heading = static_cast<float>(heading_deg) * kRadPerDeg;
          SolverSettings settings;
          settings.algorithm = algorithm;
          settings.probe_count = probes;
          const core::FootInput foot =
              Foot({0.3f, 0.1f, -0.2f}, YawPitchRoll(heading, pitch_deg * kRadPerDeg));
          const std::vector<core::FootInput> feet = {foot};
          const RecordingGround ground(floor);
          Solve(ground, settings, Character(feet));
          ASSERT_GE(ground.first_batch().size(), probes);
          const glm::vec3 forward(std::sin(heading), 0.0f, std::cos(heading));
          const glm::vec3 lateral = glm::cross(core::kUp, forward);
          for (uint32_t k = 0; k < probes; ++k) {
            const glm::vec3 d = ground.first_batch()[k].origin - foot.ankle_position;
            const float along = glm::dot(d, forward);
            const float across = glm::dot(d, lateral);
            const std::string where = "algorithm " + std::to_string(static_cast<int>(algorithm)) +
                                      ", " + std::to_string(probes) + " probes, heading " +
                                      std::to_string(heading_deg) + ", ray " + std::to_string(k);
            EXPECT_GE(along, -kHeelBack - kSlack) << where;
            EXPECT_LE(along, kToeTip + kSlack) << where;
            EXPECT_LE(std::abs(across), kHalfWidth + kSlack) << where;
          }
          if (algorithm == Algorithm::kToes && probes == 5) {
            const glm::vec3 reference = ground.first_batch()[0].origin;
            EXPECT_NEAR(reference.x, foot.toe_position->x, 1e-6f);
            EXPECT_NEAR(reference.z, foot.toe_position->z, 1e-6f);
          }
        }
      }
    }
  }
}

TEST(FootprintTest, OnStairsAFootWhoseToesStopShortOfTheNextRiserStaysOnItsTread) {
  //              ankle  toe base       a foot on tread 1, its toe base 0.038 m short of riser 2
  //                 v      v   |       (the toe tip, 0.18 ahead of the ankle, over the riser
  //                 H  A  S  R B|      edge, as on real stairs); the ball ray, 0.13 ahead of the
  //                 |  |  |  | ||      ankle, lands on the same tread.
  //                 |  |  |  | |+=====   tread 2 y = 0.51
  //         +=======x==x==x==x=x|        tread 1 y = 0.34
  //         |                   ^ riser 2 at x = 0.56 (0.168 ahead of the ankle)
  //   ======+                            tread 0 y = 0.17
  // A ball ray laid out around the toe base (0.21 ahead of the ankle) would land on tread 2 and
  // lift the foot a whole riser, its heel in the air.
  constexpr float kRiser = 0.17f, kTread = 0.28f;
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  for (int k = 0; k < 6; ++k) {
    ground.AddBox({kTread * static_cast<float>(k), -1.0f, -2.0f},
                  {5.0f, kRiser * static_cast<float>(k + 1), 2.0f});
  }
  const float tread_y = 2.0f * kRiser;
  const float ankle_x = 2.0f * kTread - 0.168f;
  const std::vector<core::FootInput> feet = {
      Foot({ankle_x, tread_y + 0.08f + 0.01f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg))};
  for (const Algorithm algorithm : {Algorithm::kAnkle, Algorithm::kToes}) {
    for (const uint32_t probes : {1u, 3u, 5u}) {
      SolverSettings settings;
      settings.algorithm = algorithm;
      settings.probe_count = probes;
      const core::FootOutput foot =
          Solve(ground, settings, Character(feet, {ankle_x, tread_y, 0.1f})).feet[0];
      ASSERT_TRUE(foot.grounded) << static_cast<int>(algorithm) << " " << probes;
      EXPECT_NEAR(foot.ground_point.y, tread_y, 1e-4f)
          << static_cast<int>(algorithm) << " " << probes;
      EXPECT_NEAR(AnkleSole(foot).y, tread_y, 1e-4f)
          << static_cast<int>(algorithm) << " " << probes;
      EXPECT_NEAR(ToeSole(foot).y, tread_y, 1e-4f) << static_cast<int>(algorithm) << " " << probes;
      EXPECT_LT(AngleDeg(FootUp(foot), core::kUp), 0.01f);
    }
  }
}

TEST(FootprintTest, LeastSquaresRecoversATiltedPlaneThroughFiveHits) {
  const glm::vec3 n = glm::normalize(glm::vec3(0.3f, 1.0f, -0.2f));
  std::vector<core::GroundHit> hits;
  for (glm::vec2 xz : {glm::vec2(0, 0), glm::vec2(-0.07f, 0), glm::vec2(0.08f, 0),
                       glm::vec2(0, 0.045f), glm::vec2(0, -0.045f)}) {
    const float y = -(n.x * xz.x + n.z * xz.y) / n.y;
    hits.push_back(Hit({xz.x, y, xz.y}, glm::vec3(0, 1, 0)));  // normals deliberately wrong
  }
  const core::SupportPlane plane =
      core::FitSupportPlane(hits, glm::vec3(0.0f, 5.0f, 0.0f), 0.05f, 0);
  ASSERT_TRUE(plane.found);
  EXPECT_EQ(plane.support_count, 5u);
  EXPECT_FALSE(plane.other_surfaces);
  EXPECT_LT(AngleDeg(plane.normal, n), 0.01f);
  EXPECT_NEAR(plane.point.y, 0.0f, 1e-6f);
}

TEST(FootprintTest, HalfTheFootOverAStepDownRestsFlatOnTheStepEdge) {
  //   heel ray on the step, reference, ball and side rays beyond its edge:
  //
  //        H     C  B
  //        |     |  |
  //   =====|==+  |  |     step top y = 0.15, edge at x = 0
  //           |  |  |
  //           |  x  x     floor y = 0 (hits rejected: a step below the support)
  //   --------+--------
  //   A least-squares fit through all five hits would tilt the foot ~45 degrees into the riser;
  //   the support rule keeps it flat on the step top, the sole never below it.
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({-2.0f, -1.0f, -1.0f}, {0.0f, 0.15f, 1.0f});
  const std::vector<core::FootInput> feet = {
      Foot({0.03f, 0.15f + 0.08f + 0.01f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg))};  // faces +X
  const core::FootOutput foot =
      Solve(ground, FiveProbeAnkle(), Character(feet, {-0.2f, 0.15f, 0.0f})).feet[0];
  ASSERT_TRUE(foot.grounded);  // the reference ray hit the floor below
  EXPECT_NEAR(foot.ground_point.y, 0.15f, 1e-4f);
  EXPECT_LT(AngleDeg(FootUp(foot), core::kUp), 0.01f);
  EXPECT_NEAR(AnkleSole(foot).y, 0.15f, 1e-4f);
  EXPECT_FLOAT_EQ(foot.position_weight, 1.0f);
}

TEST(FootprintTest, TheBallOverAStepUpLiftsTheFootOntoTheStepInsteadOfSinkingTheToes) {
  //                 B
  //                 |
  //           +=====|====   step top y = 0.12, edge at x = 0
  //   H    C  |     |
  //   |    |  |
  //   x----x--+----------   floor y = 0
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddBox({0.0f, -1.0f, -1.0f}, {2.0f, 0.12f, 1.0f});
  const std::vector<core::FootInput> feet = {
      Foot({-0.04f, 0.08f + 0.05f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg))};
  const core::FootOutput foot =
      Solve(ground, FiveProbeAnkle(), Character(feet, {-0.3f, 0.0f, 0.0f})).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_NEAR(foot.ground_point.y, 0.12f, 1e-4f);
  EXPECT_LT(AngleDeg(FootUp(foot), core::kUp), 0.01f);
  // The ball of the corrected foot is not inside the step.
  const glm::vec3 ball = AnkleSole(foot) + FootForward(foot) * 0.08f;
  EXPECT_GE(ball.y, 0.12f - 1e-4f);
}

TEST(FootprintTest, RoughGroundIsAveragedNotDecidedByOnePebble) {
  // Pebbles 2 cm under the heel ray and 1 cm under the ball ray (both below step_min_height_m):
  // one surface, fitted by least squares; the foot tilts a little and stays near the mean.
  AnalyticGround ground;
  ground.AddFloor(0.0f);
  ground.AddSphere({0.0f, -0.03f, -0.07f}, 0.05f);  // crest 0.02 under the heel (foot faces +Z)
  ground.AddSphere({0.0f, -0.04f, 0.08f}, 0.05f);   // crest 0.01 under the ball
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.1f, 0.0f}, YawPitchRoll(0.0f))};
  const core::FootOutput foot =
      Solve(ground, FiveProbeAnkle(), Character(feet, {0.0f, 0.0f, -0.2f})).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_GT(foot.ground_point.y, 0.0f);
  EXPECT_LT(foot.ground_point.y, 0.02f);
  EXPECT_LT(AngleDeg(FootUp(foot), core::kUp), 10.0f);
}

TEST(FootprintTest, OneTiltedFacetUnderTheHighestHitDoesNotPutTheHeelOnAnotherSurface) {
  // Nearly flat ground (hits within 1.7 cm, as sampled from rolling noise) whose highest hit, the
  // ball, lies on a facet tilted 13 degrees: measured along that facet's normal the heel, 22 cm
  // behind, would be 5.3 cm off "its" surface. It is one surface; the heel carries the foot too.
  const glm::vec3 tilted(-0.229f, 0.966f, -0.121f);
  const std::vector<core::GroundHit> hits = {
      Hit({-2.085f, 0.003f, 3.508f}, {-0.155f, 0.983f, -0.100f}),  // reference
      Hit({-2.254f, 0.009f, 3.468f}, {0.131f, 0.991f, 0.003f}),    // heel
      Hit({-2.030f, 0.014f, 3.518f}, tilted),                      // ball: the highest
      Hit({-2.133f, -0.003f, 3.449f}, {0.010f, 1.000f, 0.019f}),   // sides
      Hit({-2.152f, -0.002f, 3.537f}, {0.069f, 0.997f, -0.021f}),
  };
  const core::SupportPlane plane =
      core::FitSupportPlane(hits, {-2.085f, 0.08f, 3.508f}, 0.05f, /*reference_index=*/0);
  ASSERT_TRUE(plane.found);
  EXPECT_EQ(plane.support_count, 5u);
  EXPECT_FALSE(plane.other_surfaces);
  for (const core::GroundHit& hit : hits) {  // the sole rests on them all, under none
    EXPECT_GE(core::PlaneHeightAt(plane.point, plane.normal, hit.point), hit.point.y - 1e-4f);
  }
}

TEST(FootprintTest, AtALedgeTheRaysThatHitCarryTheFoot) {
  //   H  C  B
  //   |  |  |
  //   ======+    ledge y = 0 ends at x = 0.05; beyond it nothing within range
  //         |  B misses
  AnalyticGround ground;
  ground.AddFloor(0.0f, 0, RectXz{{-5.0f, -5.0f}, {0.05f, 5.0f}});
  const std::vector<core::FootInput> feet = {
      Foot({0.0f, 0.09f, 0.0f}, YawPitchRoll(90.0f * kRadPerDeg))};
  const core::FootOutput foot =
      Solve(ground, FiveProbeAnkle(), Character(feet, {-0.2f, 0.0f, 0.0f})).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_NEAR(foot.ground_point.y, 0.0f, 1e-5f);
  EXPECT_LT(AngleDeg(FootUp(foot), core::kUp), 0.01f);
}

TEST(FootprintTest, ThreeProbesFitATripod) {
  const float slope = 20.0f * kRadPerDeg;
  const glm::vec3 normal(0.0f, std::cos(slope), std::sin(slope));
  AnalyticGround ground;
  ground.AddPlane(glm::vec3(0.0f), normal);
  SolverSettings settings = FiveProbeAnkle();
  settings.probe_count = 3;
  const std::vector<core::FootInput> feet = {
      Foot({0.0f, 0.15f, 0.0f}, YawPitchRoll(30.0f * kRadPerDeg))};
  const core::FootOutput foot = Solve(ground, settings, Character(feet)).feet[0];
  ASSERT_TRUE(foot.grounded);
  EXPECT_LT(AngleDeg(FootUp(foot), normal), 0.05f);
  EXPECT_LT(std::abs(glm::dot(AnkleSole(foot), normal)), 1e-4f);
}

TEST(FootprintTest, TiltIsClampedToTheMaxFootAngleWhileTheGroundNormalIsReported) {
  const float slope = 60.0f * kRadPerDeg;
  const glm::vec3 normal(std::sin(slope), std::cos(slope), 0.0f);
  AnalyticGround ground;
  ground.AddPlane(glm::vec3(0.0f), normal);
  SolverSettings settings = FiveProbeAnkle();
  settings.max_foot_angle_deg = 45.0f;
  const std::vector<core::FootInput> feet = {Foot({0.0f, 0.2f, 0.0f}, YawPitchRoll(0.0f))};
  const core::FootOutput foot = Solve(ground, settings, Character(feet)).feet[0];
  EXPECT_NEAR(AngleDeg(FootUp(foot), core::kUp), 45.0f, 0.01f);
  EXPECT_NEAR(AngleDeg(foot.ground_normal, normal), 0.0f, 0.05f);
  // Tilted toward the same downhill direction.
  EXPECT_GT(FootUp(foot).x, 0.0f);
  EXPECT_NEAR(FootUp(foot).z, 0.0f, 1e-5f);
}

}  // namespace
}  // namespace footfall::testing
