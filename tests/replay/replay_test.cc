// A short deterministic replay on the demo level, through the client library to a real
// footfall-server process: walkers on the flat lane and up the 10 degree slope with
// toes+probes+lock, and up the fake stairs with toes+probes+lock+pelvis, with the clip's own
// contact curve (the seed's III-D weights). Correctness bounds (issue 6), not timing, per walker:
//   no contact frame penetrates more than 1 cm, under 2% of contact frames float more than
//   2 cm, sliding p95 under 1 cm.
// Always with the synthetic walk (clip.h), so the test means something on a fresh clone; with
// the real CMU clip (its walking part, frames 500..800) when ../shared/data is present.
#include "tests/replay/replay.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "footfall/client.h"
#include "server/level/demo_level.h"
#include "tests/replay/bvh.h"
#include "tests/replay/clip.h"
#include "tests/replay/clip_contact.h"
#include "tests/replay/scenarios.h"
#include "tests/replay/server_process.h"
#include "tests/replay/sweep.h"
#include "tests/test_data.h"

namespace footfall::replay {
namespace {

// Issue 6's bounds.
struct Bounds {
  float max_penetration_m = 0.01f;  // deepest contact sole point under the ground
  float float_ratio = 0.02f;        // contact foot-frames more than 2 cm above it
  float sliding_p95_m = 0.01f;
};

class ReplayTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto server = ServerProcess::Start(DefaultServerBinary());
    ASSERT_TRUE(server.ok()) << server.status().message();
    server_ = server->release();
    auto client = footfall::Client::Connect(server_->address());
    ASSERT_TRUE(client.ok()) << client.status().ToString();
    client_ = client->release();
    device_ = new level::EmbreeDevice();
  }
  static void TearDownTestSuite() {
    delete client_;
    delete server_;
    delete device_;
    client_ = nullptr;
    server_ = nullptr;
    device_ = nullptr;
  }

  enum Lane { kFlat, kSlope10, kFakeStairs };

  // One walker per (start x, lane), on the lane's center line, walking +X.
  static ScenarioSpec Lanes(std::vector<std::pair<float, Lane>> walkers) {
    const level::DemoLevelLayout& demo = level::DemoLayout();
    ScenarioSpec spec;
    spec.name = "test_lanes";
    spec.title = "demo lanes";
    spec.ik_layer_mask = DemoIkLayerMask();
    spec.body_layer_mask = DemoBodyLayerMask();
    for (auto [x, lane] : walkers) {
      const float z = lane == kFlat      ? demo.flat.z_center_m
                      : lane == kSlope10 ? demo.slope10.lane.z_center_m
                                         : demo.fake_stairs.lane.z_center_m;
      PlacementOptions walker;
      walker.start_m = {x, 0.0f, z};
      spec.walkers.push_back(walker);
    }
    return spec;
  }

  static void ExpectBounds(const FootClip& clip, const ScenarioSpec& spec, Bounds bounds = Bounds(),
                           const std::string& configuration = "toes+probes+lock") {
    ASSERT_NE(client_, nullptr);
    const ClipContacts contacts = AnalyzeContacts(clip);
    ReplayOptions options;
    options.sources = {ContactSource::kCurve};
    options.only = {configuration};
    auto result = RunScenario(*client_, *device_, clip, contacts, spec, options);
    ASSERT_TRUE(result.ok()) << result.status().message();
    ASSERT_EQ(result->configurations.size(), 1u);
    const ConfigurationResult& c = result->configurations.front();
    // Every walker on its own, so a failure names the lane.
    for (size_t w = 0; w < c.tracks.size(); ++w) {
      const Metrics m = ComputeMetrics(clip, contacts, {c.tracks[w]}, clip.frame_time_s);
      std::string where;
      for (const Location& l : m.worst) {
        where +=
            fmt::format("\n  {} {:.2f} cm at frame {} ({} foot) ({:.2f}, {:.2f}, {:.2f})", l.metric,
                        100.0f * l.value_m, l.frame, l.foot == kLeft ? "left" : "right",
                        l.where_m.x, l.where_m.y, l.where_m.z);
      }
      SCOPED_TRACE(fmt::format("walker {} starting at x = {:.2f}, z = {:.0f}{}", w,
                               spec.walkers[w].start_m.x, spec.walkers[w].start_m.z, where));
      EXPECT_GT(m.contact_frames, 100u);
      EXPECT_LE(m.max_penetration_m, bounds.max_penetration_m);
      EXPECT_LT(m.float_frames_ratio, bounds.float_ratio);
      EXPECT_LT(m.sliding_m_p95, bounds.sliding_p95_m);
    }
  }

  static ServerProcess* server_;
  static footfall::Client* client_;
  static level::EmbreeDevice* device_;
};

ServerProcess* ReplayTest::server_ = nullptr;
footfall::Client* ReplayTest::client_ = nullptr;
level::EmbreeDevice* ReplayTest::device_ = nullptr;

TEST_F(ReplayTest, SyntheticWalkStaysOnTheGroundOfTheFlatAndSlopeLanes) {
  const FootClip clip = MakeSyntheticWalk(3.0);  // 360 frames, 3.6 m
  ExpectBounds(clip, Lanes({{1.0f, kFlat}, {2.5f, kSlope10}}));
}

// Up the fake stairs (feet on the steps, the capsule on the ramp) the same bounds hold with the
// pelvis on: a flat walk's body rises ~0.4 m up the ramp during one stance, which no leg can
// follow from a pinned foot without the hips coming down (without the pelvis the reach taper
// fades the trailing foot: 14% of contact frames float). Also the test of the solver's rule that
// a correction out of the ground is never smoothed or rate-limited: a foot landing with its toes
// in the next riser goes onto the tread at once.
TEST_F(ReplayTest, SyntheticWalkStaysOnTheGroundUpTheFakeStairsWithThePelvis) {
  const FootClip clip = MakeSyntheticWalk(3.0);
  ExpectBounds(clip, Lanes({{1.5f, kFakeStairs}}), Bounds(), "toes+probes+lock+pelvis");
}

// The walking part of the real CMU clip on the flat lane and up the 10 degree slope.
TEST_F(ReplayTest, CmuWalkStaysOnTheGroundOfTheFlatAndSlopeLanes) {
  FOOTFALL_REQUIRE_DATA("mocap/cmu_131_01_walk.bvh");
  auto bvh = LoadBvhFile(testing::DataPath("mocap/cmu_131_01_walk.bvh"));
  ASSERT_TRUE(bvh.ok()) << bvh.status().message();
  ClipOptions options;
  options.first_frame = 500;  // the walking part: 2.5 s, about 2 m
  options.last_frame = 800;
  auto clip = MakeFootClip(*bvh, "cmu_131_01_walk.bvh", options);
  ASSERT_TRUE(clip.ok()) << clip.status().message();
  ExpectBounds(*clip, Lanes({{1.0f, kFlat}, {2.5f, kSlope10}}));
}

// The short sweep (sweep.h): two clips of subjects the first solver never saw (with the data;
// else the synthetic walk) on four generated terrains, two random paths each, with the
// from-frame-0 and teleport variants, toes+probes+lock+pelvis with both contact sources. Not
// every target of issue 10 is met yet (docs/EVALUATION.md, "The sweep"): this holds issue 10's
// targets where they are met (no run overreaches or penetrates more than 1 cm in 0.5% of its
// contact frames, with either source; with the curve no run slides 1 cm; the median run floats
// under 1% and jitters and slides under 1 cm with either) and, where they are not yet, bounds
// just above today's (derived F1 median 0.958), so that a regression shows.
TEST_F(ReplayTest, TheShortSweepHoldsItsBounds) {
  ASSERT_NE(client_, nullptr);
  SweepOptions options = DefaultSweep(testing::DataDir(), /*short_sweep=*/true);
  auto result = RunSweep(*client_, *device_, options, nullptr);
  ASSERT_TRUE(result.ok()) << result.status().message();
  ASSERT_GE(result->runs.size(), 8u);
  const nlohmann::json summary = SweepJson(*result)["summary"];
  SCOPED_TRACE(SweepMarkdown(*result));
  for (const char* source : {"derived", "curve"}) {
    const nlohmann::json& s = summary[source];
    EXPECT_EQ(s["overreach_frames_ratio"]["worst"].get<float>(), 0.0f) << source;
    // A foot out of reach rolls onto an end of its sole instead of being blended into the slope
    // (LimitReach): 0% in every run here, 9-49% before in the worst runs of the full sweep.
    EXPECT_LT(s["penetration_frames_ratio"]["worst"].get<float>(), 0.005f) << source;
    EXPECT_LT(s["float_frames_ratio"]["median"].get<float>(), kSweepFloat) << source;
    EXPECT_LT(s["jitter_m_p99"]["median"].get<float>(), kSweepJitter_m) << source;
    // Derived: 0.53 cm here, 1.5 cm before the roll (PlantWhereSeen took it from 2.2).
    EXPECT_LT(s["sliding_m_p95"]["median"].get<float>(), 0.01f) << source;
  }
  EXPECT_LT(summary["curve"]["sliding_m_p95"]["worst"].get<float>(), 0.01f);
  EXPECT_GE(summary["derived"]["contact_f1"]["median"].get<float>(), 0.93f);
}

}  // namespace
}  // namespace footfall::replay
