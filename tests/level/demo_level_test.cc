// The demo level: every feature is where DemoLevelLayout says it is, measured by raycasts
// through the built Level, with expectations computed independently (angles, rise and run).
#include "server/level/demo_level.h"

#include <gtest/gtest.h>

#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>
#include <set>
#include <string>

#include "server/level/level.h"

namespace footfall::level {
namespace {

using core::GroundHit;
using core::GroundRay;

constexpr uint32_t kFeetMask = (1u << kGroundLayer) | (1u << kStepsLayer);
constexpr uint32_t kBodyMask = (1u << kGroundLayer) | (1u << kRampLayer);
constexpr uint32_t kCeilingMask = 1u << kCeilingLayer;
constexpr uint32_t kFloorMask = ~kCeilingMask;  // everything but ceilings, ramp included

class DemoLevelTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    device_ = new EmbreeDevice();
    const MeshData mesh = BuildDemoLevel();
    auto level = Level::Build(*device_, mesh, AssignLayers(mesh, {}), "demo", 1, "demo");
    ASSERT_TRUE(level.ok()) << level.status().message();
    level_ = new std::shared_ptr<const Level>(*level);
  }
  static void TearDownTestSuite() {
    delete level_;
    delete device_;
  }

  // The first hit of a ray straight down from (x, from_y, z), at most `length_m` long.
  static GroundHit Down(float x, float z, uint32_t mask, float from_y = 10.0f,
                        float length_m = 20.0f) {
    GroundRay ray;
    ray.origin = {x, from_y, z};
    ray.direction = {0.0f, -1.0f, 0.0f};
    ray.max_distance_m = length_m;
    ray.layer_mask = mask;
    GroundHit hit;
    (*level_)->CastRays({&ray, 1}, {&hit, 1});
    return hit;
  }
  static GroundHit Up(float x, float z, uint32_t mask, float from_y, float length_m = 20.0f) {
    GroundRay ray;
    ray.origin = {x, from_y, z};
    ray.direction = {0.0f, 1.0f, 0.0f};
    ray.max_distance_m = length_m;
    ray.layer_mask = mask;
    GroundHit hit;
    (*level_)->CastRays({&ray, 1}, {&hit, 1});
    return hit;
  }

  static const DemoLevelLayout& L() { return DemoLayout(); }

  static EmbreeDevice* device_;
  static std::shared_ptr<const Level>* level_;
};
EmbreeDevice* DemoLevelTest::device_ = nullptr;
std::shared_ptr<const Level>* DemoLevelTest::level_ = nullptr;

TEST_F(DemoLevelTest, HasASaneTriangleCountAndNamedGroupsWithExplicitLayersCoveringIt) {
  const MeshData mesh = BuildDemoLevel();
  EXPECT_GT(mesh.triangle_count(), 10'000u);  // the bumps' fine grid dominates
  EXPECT_LT(mesh.triangle_count(), 60'000u);
  std::set<std::string> names;
  uint32_t next = 0;
  for (const MeshGroup& group : mesh.groups) {
    EXPECT_EQ(group.first_triangle, next);
    EXPECT_GT(group.triangle_count, 0u) << group.names[0];
    EXPECT_GE(group.explicit_layer, 0);
    next += group.triangle_count;
    names.insert(group.names.at(0));
  }
  EXPECT_EQ(next, mesh.triangle_count());
  EXPECT_EQ(names,
            (std::set<std::string>{"ground", "slope10", "slope25", "bumps", "fake_stairs_steps",
                                   "fake_stairs_landing", "fake_stairs_ramp", "step_stairs", "gap",
                                   "ceiling_tunnel", "ceiling_shelf", "ceiling_pillars"}));
  const LevelInfo& info = (*level_)->info();
  EXPECT_EQ(info.triangle_count, mesh.triangle_count());
  EXPECT_GT(info.layer_triangle_counts[kStepsLayer], 0u);
  EXPECT_EQ(info.layer_triangle_counts[kRampLayer], 4u);      // two quads
  EXPECT_EQ(info.layer_triangle_counts[kCeilingLayer], 24u);  // two boxes
  EXPECT_EQ(BuildDemoLevel().positions, mesh.positions);      // deterministic
}

TEST_F(DemoLevelTest, LanesAreParallelAlongXSeparatedAlongZAndLongEnoughForAWalk) {
  const std::vector<DemoLane> lanes = L().lanes();
  ASSERT_EQ(lanes.size(), 8u);
  for (size_t i = 0; i < lanes.size(); ++i) {
    SCOPED_TRACE(std::string(lanes[i].name));
    EXPECT_GE(lanes[i].length_m(), 12.0f);
    EXPECT_GE(lanes[i].begin_x_m, L().ground_min_x_m);
    EXPECT_LE(lanes[i].end_x_m, L().ground_max_x_m);
    if (i > 0) {
      EXPECT_GT(lanes[i].z_center_m - lanes[i - 1].z_center_m,
                lanes[i].half_width_m + lanes[i - 1].half_width_m + 1.0f);
    }
    // The start is on flat ground.
    const GroundHit start = Down(lanes[i].begin_x_m + 0.5f, lanes[i].z_center_m, kFeetMask);
    ASSERT_TRUE(start.hit);
    EXPECT_NEAR(start.point.y, 0.0f, 1e-5f);
    EXPECT_NEAR(start.normal.y, 1.0f, 1e-6f);
  }
}

TEST_F(DemoLevelTest, TheFlatLaneIsFlatAllTheWay) {
  for (float x = L().flat.begin_x_m; x <= L().flat.end_x_m; x += 0.25f) {
    const GroundHit hit = Down(x, L().flat.z_center_m + 0.37f, kFeetMask);
    ASSERT_TRUE(hit.hit) << x;
    EXPECT_NEAR(hit.point.y, 0.0f, 1e-5f);
  }
}

TEST_F(DemoLevelTest, SlopesRiseAtTheirAngleAndHaveThatNormal) {
  for (const DemoSlope* slope : {&L().slope10, &L().slope25}) {
    SCOPED_TRACE(std::string(slope->lane.name));
    const float tangent = std::tan(slope->angle_deg * std::numbers::pi_v<float> / 180.0f);
    const float zc = slope->lane.z_center_m;
    for (float d = 0.25f; d < slope->up_end_x_m - slope->up_begin_x_m; d += 0.5f) {
      const GroundHit up = Down(slope->up_begin_x_m + d, zc, kFeetMask);
      ASSERT_TRUE(up.hit);
      EXPECT_NEAR(up.point.y, d * tangent, 1e-3f);
      EXPECT_NEAR(std::acos(up.normal.y) * 180.0f / std::numbers::pi_v<float>, slope->angle_deg,
                  0.01f);
      EXPECT_LT(up.normal.x, 0.0f);  // the uphill side faces -X, towards the walker
      const GroundHit down = Down(slope->down_end_x_m - d, zc, kFeetMask);
      ASSERT_TRUE(down.hit);
      EXPECT_NEAR(down.point.y, d * tangent, 1e-3f);
      EXPECT_GT(down.normal.x, 0.0f);
    }
    const GroundHit top = Down(0.5f * (slope->up_end_x_m + slope->down_begin_x_m), zc, kFeetMask);
    ASSERT_TRUE(top.hit);
    EXPECT_NEAR(top.point.y, (slope->up_end_x_m - slope->up_begin_x_m) * tangent, 1e-3f);
    EXPECT_NEAR(top.point.y, slope->top_y_m, 1e-5f);
    EXPECT_NEAR(Down(slope->up_begin_x_m - 0.5f, zc, kFeetMask).point.y, 0.0f, 1e-5f);
    EXPECT_NEAR(Down(slope->down_end_x_m + 0.5f, zc, kFeetMask).point.y, 0.0f, 1e-5f);
  }
}

TEST_F(DemoLevelTest, BumpsFollowTheirHeightFunctionAndVaryAtFootScale) {
  const DemoBumps& b = L().bumps;
  const float zc = b.lane.z_center_m;
  float max_abs = 0.0f;
  float max_error_at_vertices = 0.0f;
  float max_error_between = 0.0f;
  float min_normal_y = 1.0f;
  const int nx =
      static_cast<int>(std::lround((b.field_end_x_m - b.field_begin_x_m) / b.grid_step_m));
  const int nz = static_cast<int>(std::lround(2.0f * b.lane.half_width_m / b.grid_step_m));
  for (int i = 1; i < nx; i += 3) {
    for (int j = 1; j < nz; j += 3) {
      const float x = b.field_begin_x_m + static_cast<float>(i) * b.grid_step_m;
      const float z = zc - b.lane.half_width_m + static_cast<float>(j) * b.grid_step_m;
      const GroundHit at_vertex = Down(x, z, kFeetMask);
      ASSERT_TRUE(at_vertex.hit);
      max_error_at_vertices =
          std::max(max_error_at_vertices, std::abs(at_vertex.point.y - b.HeightAt(x, z)));
      const float xm = x + 0.5f * b.grid_step_m;
      const float zm = z + 0.3f * b.grid_step_m;
      const GroundHit between = Down(xm, zm, kFeetMask);
      ASSERT_TRUE(between.hit);
      max_error_between =
          std::max(max_error_between, std::abs(between.point.y - b.HeightAt(xm, zm)));
      max_abs = std::max(max_abs, std::abs(at_vertex.point.y));
      min_normal_y = std::min(min_normal_y, at_vertex.normal.y);
    }
  }
  EXPECT_LT(max_error_at_vertices, 1e-3f);
  EXPECT_LT(max_error_between, 1e-2f);  // linear interpolation of the curved surface
  EXPECT_GT(max_abs, 0.05f);            // real bumps, not noise
  EXPECT_LE(max_abs, b.max_abs_height_m);
  EXPECT_LT(min_normal_y, std::cos(10.0f * std::numbers::pi_v<float> / 180.0f));  // > 10 deg
  // Tapered to the ground at the field's edges: no step where the walk enters.
  EXPECT_NEAR(Down(b.field_begin_x_m + 0.01f, zc, kFeetMask).point.y, 0.0f, 1e-3f);
}

// The stairs profile, both lanes: 9 risers of 0.17 m and treads of 0.28 m up, a landing at
// 1.53 m, 9 down.
//
//                  _______landing_______
//               _|                      |_
//            _|                            |_
//   ______ _|  <- riser i at first_riser_x + i * run   |_ ______
TEST_F(DemoLevelTest, StairTreadsAreWhereTheLayoutSaysOnBothStairLanes) {
  for (const DemoStairs* s : {&L().fake_stairs, &L().step_stairs}) {
    SCOPED_TRACE(std::string(s->lane.name));
    const float zc = s->lane.z_center_m;
    EXPECT_NEAR(s->rise_m, 0.17f, 1e-6f);
    EXPECT_NEAR(s->run_m, 0.28f, 1e-6f);
    const uint32_t steps_layer = s->has_ramp ? kStepsLayer : kGroundLayer;
    for (uint32_t i = 0; i + 1 < s->step_count; ++i) {
      const float x = s->first_riser_x_m + (static_cast<float>(i) + 0.5f) * s->run_m;
      const GroundHit up = Down(x, zc, kFeetMask);
      ASSERT_TRUE(up.hit) << i;
      EXPECT_NEAR(up.point.y, static_cast<float>(i + 1) * 0.17f, 1e-4f) << i;
      EXPECT_NEAR(up.normal.y, 1.0f, 1e-6f);
      EXPECT_EQ(up.layer, steps_layer);
      EXPECT_NEAR(up.point.y, s->TreadHeightAt(x), 1e-5f);
      const float xd = s->landing_end_x_m + (static_cast<float>(i) + 0.5f) * s->run_m;
      const GroundHit down = Down(xd, zc, kFeetMask);
      ASSERT_TRUE(down.hit) << i;
      EXPECT_NEAR(down.point.y, static_cast<float>(s->step_count - 1 - i) * 0.17f, 1e-4f) << i;
      EXPECT_NEAR(down.point.y, s->TreadHeightAt(xd), 1e-5f);
    }
    const GroundHit landing =
        Down(0.5f * (s->landing_begin_x_m + s->landing_end_x_m), zc, kFeetMask);
    ASSERT_TRUE(landing.hit);
    EXPECT_NEAR(landing.point.y, 9.0f * 0.17f, 1e-4f);
    EXPECT_EQ(landing.layer, kGroundLayer);  // feet and body both stand on the landing
    // A riser faces the walker: a ray along +X just above the ground hits the first one.
    GroundRay ray;
    ray.origin = {s->first_riser_x_m - 1.0f, 0.05f, zc};
    ray.direction = {1.0f, 0.0f, 0.0f};
    ray.max_distance_m = 2.0f;
    ray.layer_mask = kFeetMask;
    GroundHit riser;
    (*level_)->CastRays({&ray, 1}, {&riser, 1});
    ASSERT_TRUE(riser.hit);
    EXPECT_NEAR(riser.distance_m, 1.0f, 1e-5f);
    EXPECT_NEAR(riser.normal.x, -1.0f, 1e-6f);
  }
}

// The fake stairs' ramp passes through every nosing and is seen only through kRampLayer.
//
//                  ramp /   the body ray (ground | ramp) lands on the ramp;
//                _ ./       the foot ray (ground | steps) on the tread below it.
//              _|./
//         ___ |./ <- nosing
TEST_F(DemoLevelTest, TheFakeStairsRampTouchesEveryNosingAndIsOnlyOnTheRampLayer) {
  const DemoStairs& s = L().fake_stairs;
  const float zc = s.lane.z_center_m;
  const float slope = 0.17f / 0.28f;
  EXPECT_NEAR(s.ramp_angle_deg, std::atan(slope) * 180.0f / std::numbers::pi_v<float>, 1e-4f);
  for (float x = s.ramp_up_begin_x_m + 0.05f; x < s.landing_begin_x_m; x += 0.07f) {
    const GroundHit body = Down(x, zc, kBodyMask);
    ASSERT_TRUE(body.hit) << x;
    EXPECT_EQ(body.layer, kRampLayer) << x;
    EXPECT_NEAR(body.point.y, (x - (s.first_riser_x_m - 0.28f)) * slope, 1e-4f) << x;
    EXPECT_NEAR(body.point.y, s.RampHeightAt(x), 1e-4f);
    const GroundHit feet = Down(x, zc, kFeetMask);
    ASSERT_TRUE(feet.hit);
    EXPECT_LE(feet.point.y, body.point.y + 1e-4f);  // the steps stay under the ramp
    EXPECT_NE(feet.layer, kRampLayer);
  }
  for (uint32_t i = 0; i < s.step_count; ++i) {  // nosing i: (riser x, (i + 1) * rise)
    const float x = s.first_riser_x_m + static_cast<float>(i) * s.run_m;
    EXPECT_NEAR(Down(x + 1e-3f, zc, kBodyMask).point.y, static_cast<float>(i + 1) * 0.17f, 1e-3f);
  }
  for (float x = s.landing_end_x_m + 0.05f; x < s.ramp_down_end_x_m; x += 0.07f) {
    const GroundHit body = Down(x, zc, kBodyMask);
    ASSERT_TRUE(body.hit);
    EXPECT_EQ(body.layer, kRampLayer);
    EXPECT_NEAR(body.point.y, s.RampHeightAt(x), 1e-4f);
  }
  // Nowhere else on the level: a ramp-only scan hits only the fake stairs' flights.
  for (float x = L().ground_min_x_m; x < L().ground_max_x_m; x += 0.5f) {
    for (float z = L().ground_min_z_m; z < L().ground_max_z_m; z += 0.5f) {
      const GroundHit hit = Down(x, z, 1u << kRampLayer);
      if (!hit.hit) continue;
      EXPECT_NEAR(z, zc, s.lane.half_width_m) << x << ", " << z;
      EXPECT_TRUE(x > s.ramp_up_begin_x_m && x < s.ramp_down_end_x_m) << x << ", " << z;
    }
  }
  // No ramp over the step stairs.
  EXPECT_FALSE(
      Down(s.first_riser_x_m + 1.0f, L().step_stairs.lane.z_center_m, 1u << kRampLayer).hit);
}

TEST_F(DemoLevelTest, TheStepStairsAreGroundSoTheBodyMaskStandsOnTheSteps) {
  const DemoStairs& s = L().step_stairs;
  for (uint32_t i = 0; i + 1 < s.step_count; ++i) {
    const float x = s.first_riser_x_m + (static_cast<float>(i) + 0.5f) * s.run_m;
    const GroundHit body = Down(x, s.lane.z_center_m, kBodyMask);
    ASSERT_TRUE(body.hit);
    EXPECT_EQ(body.layer, kGroundLayer);
    EXPECT_NEAR(body.point.y, static_cast<float>(i + 1) * s.rise_m, 1e-4f);
  }
}

//   ____O________      ________   ground y = 0
//       |ankle ray |  | 1 m: miss
//                  |  |
//                  |__|  floor y = -2 (a longer ray finds it)
TEST_F(DemoLevelTest, TheGapHasNoGroundWithinAFootRayAndAFloorFarBelow) {
  const DemoGap& g = L().gap;
  const float zc = g.lane.z_center_m;
  EXPECT_NEAR(g.gap_end_x_m - g.gap_begin_x_m, 1.2f, 1e-5f);
  for (float x = g.gap_begin_x_m + 0.05f; x < g.gap_end_x_m; x += 0.1f) {
    for (float dz : {-1.0f, 0.0f, 1.0f}) {
      EXPECT_FALSE(Down(x, zc + dz, kFeetMask, /*from_y=*/0.5f, /*length_m=*/1.5f).hit) << x;
      const GroundHit floor = Down(x, zc + dz, kFeetMask, 0.5f, 5.0f);
      ASSERT_TRUE(floor.hit);
      EXPECT_NEAR(floor.point.y, g.floor_y_m, 1e-5f);
    }
  }
  EXPECT_NEAR(Down(g.gap_begin_x_m - 0.05f, zc, kFeetMask, 0.5f, 1.5f).point.y, 0.0f, 1e-5f);
  EXPECT_NEAR(Down(g.gap_end_x_m + 0.05f, zc, kFeetMask, 0.5f, 1.5f).point.y, 0.0f, 1e-5f);
}

//   O  foot ray from 0.6 m (ankle 0.1 + 0.5)      O  same ray under the tunnel
//   |                                             |
//   ====== shelf top 0.5 (ceiling layer)       ========== tunnel underside 1.1 (above O)
//   ====== underside 0.4                          |
//   |                                             |
//   ------ floor 0 ---------------------------------------
TEST_F(DemoLevelTest, TheCeilingLaneHasATunnelAboveAFootRayAndAShelfBelowItsStart) {
  const DemoCeiling& c = L().ceiling;
  const float zc = c.lane.z_center_m;
  const float shelf_x = 0.5f * (c.shelf.begin_x_m + c.shelf.end_x_m);
  const float shelf_z = zc + 0.5f * c.lane.half_width_m;  // the +Z half of the lane

  const GroundHit on_shelf = Down(shelf_x, shelf_z, core::kAllLayers, 0.6f, 1.0f);
  ASSERT_TRUE(on_shelf.hit);
  EXPECT_EQ(on_shelf.layer, kCeilingLayer);
  EXPECT_NEAR(on_shelf.point.y, c.shelf.top_y_m, 1e-5f);
  EXPECT_NEAR(c.shelf.top_y_m, 0.5f, 1e-6f);
  const GroundHit under_shelf = Down(shelf_x, shelf_z, kFloorMask, 0.6f, 1.0f);
  ASSERT_TRUE(under_shelf.hit);
  EXPECT_NEAR(under_shelf.point.y, 0.0f, 1e-5f);
  const GroundHit shelf_underside = Up(shelf_x, shelf_z, core::kAllLayers, 0.1f);
  ASSERT_TRUE(shelf_underside.hit);
  EXPECT_NEAR(shelf_underside.point.y, 0.4f, 1e-5f);
  EXPECT_NEAR(shelf_underside.normal.y, -1.0f, 1e-6f);
  // The -Z half of the lane is open: the left foot's ray sees the floor.
  EXPECT_NEAR(Down(shelf_x, zc - 0.3f, core::kAllLayers, 0.6f, 1.0f).point.y, 0.0f, 1e-5f);

  const float tunnel_x = 0.5f * (c.tunnel.begin_x_m + c.tunnel.end_x_m);
  const GroundHit in_tunnel = Down(tunnel_x, zc, core::kAllLayers, 0.6f, 1.0f);
  ASSERT_TRUE(in_tunnel.hit);
  EXPECT_NEAR(in_tunnel.point.y, 0.0f, 1e-5f);
  const GroundHit tunnel_underside = Up(tunnel_x, zc, core::kAllLayers, 0.1f);
  ASSERT_TRUE(tunnel_underside.hit);
  EXPECT_EQ(tunnel_underside.layer, kCeilingLayer);
  EXPECT_NEAR(tunnel_underside.point.y, 1.1f, 1e-5f);
  const GroundHit tunnel_top = Down(tunnel_x, zc, kCeilingMask);
  ASSERT_TRUE(tunnel_top.hit);
  EXPECT_NEAR(tunnel_top.point.y, c.tunnel.top_y_m, 1e-5f);
  EXPECT_FALSE(Up(tunnel_x, L().flat.z_center_m, core::kAllLayers, 0.1f).hit);  // open sky
}

TEST_F(DemoLevelTest, TheGroundSurroundsEveryLaneAndAWalkAlongItAlwaysFindsGroundOutsideTheGap) {
  for (const DemoLane& lane : L().lanes()) {
    for (float x = lane.begin_x_m; x <= lane.end_x_m; x += 0.1f) {
      const bool in_gap = lane.name == "gap" && x > L().gap.gap_begin_x_m - 1e-3f &&
                          x < L().gap.gap_end_x_m + 1e-3f;
      if (in_gap) continue;
      EXPECT_TRUE(Down(x, lane.z_center_m, kFeetMask, 3.0f, 3.5f).hit) << lane.name << " x " << x;
    }
    // Beside the lane's feature, on the ground between lanes.
    EXPECT_NEAR(Down(8.0f, lane.z_center_m + lane.half_width_m + 0.5f, kFeetMask).point.y, 0.0f,
                1e-5f);
  }
}

}  // namespace
}  // namespace footfall::level
