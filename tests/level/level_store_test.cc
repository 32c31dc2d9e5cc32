// LevelStore: versions, failed commits, unload, limits, layer rules, and hot replace under load.
#include "server/level/level_store.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace footfall::level {
namespace {

EmbreeDevice& Device() {
  static EmbreeDevice device;
  return device;
}

// A 20 m square at height y (two triangles), one group per triangle named `names`.
MeshData Plane(float y, std::vector<std::string> names = {"floor"}) {
  MeshData mesh;
  mesh.positions = {-10, y, -10, -10, y, 10, 10, y, 10, 10, y, -10};
  mesh.indices = {0, 1, 2, 0, 2, 3};
  mesh.groups.push_back({.names = std::move(names), .first_triangle = 0, .triangle_count = 2});
  return mesh;
}

MeshData Broken() {
  MeshData mesh = Plane(0.0f);
  mesh.positions[1] = std::numeric_limits<float>::quiet_NaN();
  return mesh;
}

// Height of the level under (0.5, 0.5), from a ray started at y = 1000; NaN on a miss.
float HeightUnder(const Level& level) {
  core::GroundRay ray;
  ray.origin = {0.5f, 1000.0f, 0.5f};
  ray.direction = {0.0f, -1.0f, 0.0f};
  ray.max_distance_m = 2000.0f;
  core::GroundHit hit;
  level.CastRays({&ray, 1}, {&hit, 1});
  return hit.hit ? 1000.0f - hit.distance_m : std::numeric_limits<float>::quiet_NaN();
}

TEST(LevelStoreTest, ReplacingALevelCountsVersions1_2_3AndServesTheNewest) {
  LevelStore store(Device());
  for (uint64_t version = 1; version <= 3; ++version) {
    auto info = store.Commit("arena", Plane(static_cast<float>(version)), {}, "arena.obj");
    ASSERT_TRUE(info.ok()) << info.status().message();
    EXPECT_EQ(info->version, version);
    EXPECT_EQ(info->level_id, "arena");
    const auto level = store.Get("arena");
    ASSERT_NE(level, nullptr);
    EXPECT_EQ(level->info().version, version);
    EXPECT_NEAR(HeightUnder(*level), static_cast<float>(version), 1e-3f);
  }
  EXPECT_EQ(store.Get("elsewhere"), nullptr);
}

TEST(LevelStoreTest, AFailedCommitKeepsTheOldVersionServedAndUsesNoVersion) {
  LevelStore store(Device());
  ASSERT_TRUE(store.Commit("arena", Plane(1.0f), {}, "a.obj").ok());
  const auto before = store.Get("arena");

  auto failed = store.Commit("arena", Broken(), {}, "b.obj");
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.status().code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(failed.status().message().rfind("b.obj: ", 0), 0u) << failed.status().message();
  EXPECT_EQ(store.Get("arena"), before);  // the very same Level, untouched

  auto next = store.Commit("arena", Plane(2.0f), {}, "c.obj");
  ASSERT_TRUE(next.ok());
  EXPECT_EQ(next->version, 2u);
}

TEST(LevelStoreTest, UnloadFreesTheLevelOnceNoFrameHoldsIt) {
  LevelStore store(Device());
  const int64_t embree_bytes_before = Device().allocated_bytes();
  ASSERT_TRUE(store.Commit("arena", Plane(1.0f), {}, "a.obj").ok());
  std::shared_ptr<const Level> frame = store.Get("arena");  // a frame in flight
  std::weak_ptr<const Level> watch = frame;

  EXPECT_TRUE(store.Unload("arena"));
  EXPECT_EQ(store.Get("arena"), nullptr);
  EXPECT_FALSE(watch.expired());  // the frame finishes on it
  EXPECT_NEAR(HeightUnder(*frame), 1.0f, 1e-3f);

  frame.reset();
  EXPECT_TRUE(watch.expired());
  EXPECT_EQ(Device().allocated_bytes(), embree_bytes_before);  // Embree's memory is back

  EXPECT_FALSE(store.Unload("arena"));  // already gone
  // Versions keep counting after an unload, so a client never sees a version twice.
  auto again = store.Commit("arena", Plane(1.0f), {}, "a.obj");
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->version, 2u);
}

TEST(LevelStoreTest, ListReturnsEveryLoadedLevelSortedById) {
  LevelStore store(Device());
  EXPECT_TRUE(store.List().empty());
  ASSERT_TRUE(store.Commit("zoo", Plane(0.0f), {}, "zoo.obj").ok());
  ASSERT_TRUE(store.Commit("arena", Plane(0.0f), {}, "arena.obj").ok());
  ASSERT_TRUE(store.Commit("arena", Plane(1.0f), {}, "arena.obj").ok());
  const std::vector<LevelInfo> list = store.List();
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].level_id, "arena");
  EXPECT_EQ(list[0].version, 2u);
  EXPECT_EQ(list[0].triangle_count, 2u);
  EXPECT_EQ(list[1].level_id, "zoo");
  EXPECT_EQ(list[1].version, 1u);
}

TEST(LevelStoreTest, AnEmptyIdIsRefused) {
  LevelStore store(Device());
  auto info = store.Commit("", Plane(0.0f), {}, "a.obj");
  ASSERT_FALSE(info.ok());
  EXPECT_EQ(info.status().code(), core::StatusCode::kInvalidArgument);
}

TEST(LevelStoreTest, ANewLevelBeyondTheLimitIsResourceExhaustedButReplacingStillWorks) {
  LevelStore store(Device(), /*max_levels=*/2);
  ASSERT_TRUE(store.Commit("a", Plane(0.0f), {}, "a.obj").ok());
  ASSERT_TRUE(store.Commit("b", Plane(0.0f), {}, "b.obj").ok());
  auto third = store.Commit("c", Plane(0.0f), {}, "c.obj");
  ASSERT_FALSE(third.ok());
  EXPECT_EQ(third.status().code(), core::StatusCode::kResourceExhausted);
  EXPECT_TRUE(store.Commit("b", Plane(1.0f), {}, "b.obj").ok());
  ASSERT_TRUE(store.Unload("a"));
  EXPECT_TRUE(store.Commit("c", Plane(0.0f), {}, "c.obj").ok());
}

// A client that loads and unloads ever new ids must not grow the store without end (each id's
// last version was kept forever), and forgetting must not let an id see a version twice.
TEST(LevelStoreTest, UnloadedIdsAreForgottenBeyondABoundAndNoIdEverSeesAVersionTwice) {
  constexpr size_t kMaxLevels = 2;
  constexpr size_t kBound = 2 * kMaxLevels + 16;  // LevelStore::remembered_ids
  LevelStore store(Device(), kMaxLevels);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(store.Commit("kept", Plane(0.0f), {}, "kept.obj").ok());
  std::map<std::string, uint64_t> highest;  // every version each id was served
  for (int round = 0; round < 3; ++round) {
    for (int i = 0; i < 40; ++i) {
      const std::string id = "churn-" + std::to_string(i);
      auto info = store.Commit(id, Plane(0.0f), {}, id + ".obj");
      ASSERT_TRUE(info.ok()) << info.status().message();
      if (auto seen = highest.find(id); seen != highest.end()) {
        EXPECT_GT(info->version, seen->second) << id << " was served a version again";
      }
      highest[id] = info->version;
      ASSERT_TRUE(store.Unload(id));
      EXPECT_LE(store.remembered_ids(), kBound);
    }
  }
  // 120 ids came and went, yet only the bound's worth is remembered; the loaded level was never
  // forgotten and keeps counting 4, 5.
  EXPECT_LE(store.remembered_ids(), kBound);
  auto kept = store.Commit("kept", Plane(1.0f), {}, "kept.obj");
  ASSERT_TRUE(kept.ok());
  EXPECT_EQ(kept->version, 4u);
  EXPECT_EQ(store.Get("kept")->info().version, 4u);
  EXPECT_EQ(store.List().size(), 1u);  // only "kept" is loaded
}

TEST(LevelStoreTest,
     ALevelOverMaxTotalBytesIsRefusedNamingTheLimitAndReplacingCountsTheDifference) {
  // The size of one plane as the store measures it.
  uint64_t plane_bytes = 0;
  {
    LevelStore probe(Device());
    auto info = probe.Commit("probe", Plane(0.0f), {}, "probe.obj");
    ASSERT_TRUE(info.ok()) << info.status().message();
    plane_bytes = info->memory_bytes;
  }
  ASSERT_GT(plane_bytes, 0u);
  // Room for one plane and a half: a second level does not fit, a replace of the first does.
  const uint64_t limit = plane_bytes + plane_bytes / 2;
  LevelStore store(Device(), /*max_levels=*/64, limit);
  ASSERT_TRUE(store.Commit("a", Plane(1.0f), {}, "a.obj").ok());
  auto replaced = store.Commit("a", Plane(2.0f), {}, "a2.obj");
  ASSERT_TRUE(replaced.ok()) << replaced.status().message();
  EXPECT_EQ(replaced->version, 2u);

  auto second = store.Commit("b", Plane(3.0f), {}, "b.obj");
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), core::StatusCode::kResourceExhausted);
  EXPECT_NE(second.status().message().find("max_level_bytes " + std::to_string(limit)),
            std::string::npos)
      << second.status().message();
  EXPECT_EQ(store.Get("b"), nullptr);
  ASSERT_NE(store.Get("a"), nullptr);
  EXPECT_EQ(store.Get("a")->info().version, 2u);

  // Unloading frees the budget.
  ASSERT_TRUE(store.Unload("a"));
  EXPECT_TRUE(store.Commit("b", Plane(3.0f), {}, "b.obj").ok());
}

TEST(LevelStoreTest, LayerRulesAboveLayer31AreRefused) {
  LevelStore store(Device());
  auto rule = store.Commit("a", Plane(0.0f), {{.pattern = "*", .layer = 32}}, "a.obj");
  ASSERT_FALSE(rule.ok());
  EXPECT_EQ(rule.status().code(), core::StatusCode::kInvalidArgument);
  MeshData explicit_layer = Plane(0.0f);
  explicit_layer.groups[0].explicit_layer = 40;
  auto group = store.Commit("a", explicit_layer, {}, "a.obj");
  ASSERT_FALSE(group.ok());
  EXPECT_EQ(group.status().code(), core::StatusCode::kInvalidArgument);
}

// Groups: "stairs_01" (rule stairs_* -> 1), "Ramp" + "mat_ramp" (rule *ramp -> 2 on its second
// name), "wall" (no rule -> 0), "forced" (explicit layer 7 beats the rule * -> 9).
TEST(LevelStoreTest, LayerRulesAssignTheFirstMatchingGlobElseTheExplicitLayerElse0) {
  MeshData mesh;
  std::vector<std::vector<std::string>> names = {
      {"stairs_01"}, {"Ramp", "mat_ramp"}, {"wall"}, {"forced"}};
  for (size_t g = 0; g < names.size(); ++g) {
    const float x = 3.0f * static_cast<float>(g);
    const auto base = static_cast<uint32_t>(mesh.vertex_count());
    mesh.positions.insert(mesh.positions.end(), {x, 0, 0, x + 1, 0, 0, x, 0, 1});
    mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2});
    mesh.groups.push_back(
        {.names = names[g], .first_triangle = static_cast<uint32_t>(g), .triangle_count = 1});
  }
  mesh.groups[3].explicit_layer = 7;
  const std::vector<LayerRule> rules = {{.pattern = "stairs_*", .layer = 1},
                                        {.pattern = "*ramp", .layer = 2},
                                        {.pattern = "wall?", .layer = 5},
                                        {.pattern = "forc*", .layer = 9}};
  EXPECT_EQ(AssignLayers(mesh, rules), (std::vector<uint8_t>{1, 2, 0, 7}));
  EXPECT_EQ(AssignLayers(mesh, {}), (std::vector<uint8_t>{0, 0, 0, 7}));

  LevelStore store(Device());
  auto info = store.Commit("rules", mesh, rules, "rules.obj");
  ASSERT_TRUE(info.ok()) << info.status().message();
  EXPECT_EQ(info->layer_triangle_counts[0], 1u);
  EXPECT_EQ(info->layer_triangle_counts[1], 1u);
  EXPECT_EQ(info->layer_triangle_counts[2], 1u);
  EXPECT_EQ(info->layer_triangle_counts[7], 1u);
}

// A 20 m square at height y as an n x n grid: big enough that a build takes a while.
MeshData GridPlane(float y, int n = 64) {
  MeshData mesh;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      mesh.positions.insert(mesh.positions.end(),
                            {-10.0f + 20.0f * static_cast<float>(i) / static_cast<float>(n), y,
                             -10.0f + 20.0f * static_cast<float>(j) / static_cast<float>(n)});
    }
  }
  const auto at = [n](int i, int j) { return static_cast<uint32_t>(i * (n + 1) + j); };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      mesh.indices.insert(mesh.indices.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j),
                                               at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  return mesh;
}

// One thread raycasts in a loop while another replaces the level 100 times; version v is a plane
// at height v, so each answer's height says which version answered. Every answer must be a
// committed version (never a miss, never a torn level), versions never go backwards, and the
// writer waits for two answers after each commit, so every version is seen while the next one
// builds.
TEST(LevelStoreTest, HotReplaceUnderARaycastingThreadServesOnlyCompleteVersions) {
  constexpr int kReplaces = 100;
  LevelStore store(Device());
  ASSERT_TRUE(store.Commit("hot", GridPlane(1.0f), {}, "hot.obj").ok());

  std::atomic<bool> done{false};
  std::atomic<int> answers{0};  // every answer, good or bad
  std::atomic<int> bad_answers{0};
  std::atomic<int> backwards{0};
  std::set<int> seen;  // reader-owned until joined
  std::thread reader([&] {
    int last = 0;
    while (!done.load()) {
      const std::shared_ptr<const Level> level = store.Get("hot");
      const float height = level != nullptr ? HeightUnder(*level) : -1.0f;
      const auto version = static_cast<int>(std::lround(height));
      const bool good = level != nullptr &&
                        std::abs(height - static_cast<float>(version)) < 1e-3f && version >= 1 &&
                        version <= kReplaces + 1 &&
                        static_cast<uint64_t>(version) == level->info().version;
      if (!good) {
        bad_answers.fetch_add(1);
      } else {
        if (version < last) backwards.fetch_add(1);
        last = version;
        seen.insert(version);
      }
      answers.fetch_add(1);
    }
  });
  // Waits until the reader has answered twice more (the second answer started after the call),
  // for at most 10 s.
  const auto wait_for_reader = [&] {
    const int target = answers.load() + 2;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (answers.load() < target && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::yield();
    }
    return answers.load() >= target;
  };
  bool reader_kept_up = wait_for_reader();
  std::set<uint64_t> memory_bytes;  // the same mesh each time: about the same measured memory
  bool commits_ok = true;
  for (int version = 2; version <= kReplaces + 1 && commits_ok && reader_kept_up; ++version) {
    auto info = store.Commit("hot", GridPlane(static_cast<float>(version)), {}, "hot.obj");
    commits_ok = info.ok() && info->version == static_cast<uint64_t>(version);
    EXPECT_TRUE(commits_ok) << (info.ok() ? "wrong version" : info.status().message());
    if (info.ok()) memory_bytes.insert(info->memory_bytes);
    reader_kept_up = wait_for_reader();
  }
  done.store(true);
  reader.join();

  EXPECT_TRUE(reader_kept_up);
  EXPECT_EQ(bad_answers.load(), 0);
  EXPECT_EQ(backwards.load(), 0);
  EXPECT_EQ(seen.size(), static_cast<size_t>(kReplaces + 1));
  RecordProperty("answers", answers.load());
  // Old versions freed by the reader during a build are not subtracted from the new one (that
  // would halve a measurement or zero it). Parallel builds may differ by a few blocks.
  ASSERT_FALSE(memory_bytes.empty());
  EXPECT_LT(static_cast<double>(*memory_bytes.rbegin()),
            1.1 * static_cast<double>(*memory_bytes.begin()));
}

}  // namespace
}  // namespace footfall::level
