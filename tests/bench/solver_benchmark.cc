// Solver throughput beside raw Embree, in one binary, on the same mesh and the same rays:
//   BM_Solve/<algorithm>/<probes>   ns per foot of the whole stateless solver (Embree ground)
//   BM_SolveStateful/<probes>       the stream's step function (lock, smoothing, pelvis)
//   BM_LevelCastRays/<batch>        footfall's Level::CastRays wrapper, rays per call
//   BM_RawEmbree1 / BM_RawEmbree8   rtcIntersect1 and rtcIntersect8 straight on Embree
// The level is ../shared/data/levels/nav_test.obj (FOOTFALL_DATA_DIR) or, where that is absent,
// the embedded demo level. Compare feet_per_s with rays_per_s: with one probe the solver casts one
// ray per foot plus the body probe's rays per character.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <glm/gtc/quaternion.hpp>
#include <random>

#include "server/core/solver.h"
#include "server/level/demo_level.h"
#include "server/level/embree_device.h"
#include "server/level/level.h"
#include "server/level/level_file.h"
#include "tests/bench/raw_embree.h"

namespace footfall::bench {
namespace {

struct Workload {
  level::EmbreeDevice device;
  level::MeshData mesh;
  std::shared_ptr<const level::Level> level;
  std::unique_ptr<RawEmbreeScene> raw;
  std::vector<core::FootInput> feet;  // two per character
  std::vector<core::CharacterInput> characters;
  std::vector<core::GroundRay> foot_rays;  // one per foot: what the 1-probe toes solver casts
  std::string level_name;
};

Workload& TheWorkload() {
  static Workload* w = [] {
    auto* w = new Workload();
    const std::filesystem::path nav =
        std::filesystem::path(FOOTFALL_DATA_DIR) / "levels" / "nav_test.obj";
    if (std::filesystem::exists(nav)) {
      auto mesh = level::LoadLevelFile(nav, "nav_test.obj", {});
      if (!mesh.ok()) std::abort();
      w->mesh = std::move(*mesh);
      w->level_name = "nav_test.obj";
    } else {
      std::fprintf(stderr, "NOTE: %s not found, benchmarking the demo level\n",
                   nav.string().c_str());
      w->mesh = level::BuildDemoLevel();
      w->level_name = "demo";
    }
    auto built = level::Level::Build(w->device, w->mesh, level::AssignLayers(w->mesh, {}), "bench",
                                     1, w->level_name);
    if (!built.ok()) std::abort();
    w->level = *built;
    w->raw = std::make_unique<RawEmbreeScene>(w->device.get(), w->mesh);

    // Characters wherever a ray from above finds walkable ground, random headings.
    const level::LevelInfo& info = w->level->info();
    std::mt19937 random(7);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::vector<core::GroundRay> probes;
    for (int i = 0; i < 20000; ++i) {
      core::GroundRay ray;
      ray.origin = {info.bounds_min.x + unit(random) * (info.bounds_max.x - info.bounds_min.x),
                    info.bounds_max.y + 1.0f,
                    info.bounds_min.z + unit(random) * (info.bounds_max.z - info.bounds_min.z)};
      ray.max_distance_m = info.bounds_max.y - info.bounds_min.y + 2.0f;
      probes.push_back(ray);
    }
    std::vector<core::GroundHit> hits(probes.size());
    w->level->CastRays(probes, hits);
    for (size_t i = 0; i < hits.size() && w->characters.size() < 4096; ++i) {
      if (!hits[i].hit || hits[i].normal.y < 0.7f) continue;
      const float yaw = unit(random) * 6.2831853f;
      const glm::quat rotation = glm::angleAxis(yaw, glm::vec3(0, 1, 0));
      for (float side : {-0.1f, 0.1f}) {
        core::FootInput foot;
        foot.ankle_position = hits[i].point + rotation * glm::vec3(side, 0.1f, 0.0f);
        foot.ankle_rotation = rotation;
        foot.toe_position = foot.ankle_position + rotation * glm::vec3(0.0f, -0.05f, 0.12f);
        foot.contact_weight = 1.0f;
        w->feet.push_back(foot);
      }
    }
    for (size_t c = 0; c < w->feet.size() / 2; ++c) {
      core::CharacterInput input;
      input.character_id = c;
      input.root_position = w->feet[2 * c].ankle_position - glm::vec3(0, 0.1f, 0);
      input.root_rotation = w->feet[2 * c].ankle_rotation;
      input.root_velocity_mps = input.root_rotation * glm::vec3(0, 0, 1.2f);
      input.feet = std::span<const core::FootInput>(w->feet.data() + 2 * c, 2);
      w->characters.push_back(input);
    }
    const core::SolverSettings defaults;
    for (const core::FootInput& foot : w->feet) {
      core::GroundRay ray;
      ray.origin = *foot.toe_position + glm::vec3(0, defaults.ray_start_above_m, 0);
      ray.max_distance_m = defaults.ray_start_above_m + defaults.ray_length_below_m;
      w->foot_rays.push_back(ray);
    }
    std::fprintf(stderr, "workload: %s, %zu triangles, %zu characters, %zu feet\n",
                 w->level_name.c_str(), w->mesh.triangle_count(), w->characters.size(),
                 w->feet.size());
    return w;
  }();
  return *w;
}

void BM_Solve(benchmark::State& state) {
  Workload& w = TheWorkload();
  core::SolverSettings settings;
  settings.algorithm = state.range(0) == 0 ? core::Algorithm::kAnkle : core::Algorithm::kToes;
  settings.probe_count = static_cast<uint32_t>(state.range(1));
  core::CharacterOutput out;
  size_t feet = 0;
  size_t next = 0;
  for (auto _ : state) {
    core::SolveCharacter(*w.level, settings, w.characters[next], nullptr, &out);
    benchmark::DoNotOptimize(out.feet.data());
    feet += w.characters[next].feet.size();
    next = next + 1 == w.characters.size() ? 0 : next + 1;
  }
  state.counters["feet_per_s"] =
      benchmark::Counter(static_cast<double>(feet), benchmark::Counter::kIsRate);
  state.counters["ns_per_foot"] = benchmark::Counter(
      static_cast<double>(feet), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetLabel(std::string(state.range(0) == 0 ? "ankle" : "toes") + "/" +
                 std::to_string(state.range(1)) + " probes");
}
BENCHMARK(BM_Solve)->ArgsProduct({{0, 1}, {1, 3, 5}});

void BM_SolveStateful(benchmark::State& state) {
  Workload& w = TheWorkload();
  core::SolverSettings settings;
  settings.probe_count = static_cast<uint32_t>(state.range(0));
  std::vector<core::CharacterState> states(w.characters.size());
  core::CharacterOutput out;
  size_t feet = 0, next = 0;
  double time_s = 0.0;
  // Every character seen once first: its state sized, its history begun (the step, not the
  // first sight, is measured).
  for (size_t i = 0; i < w.characters.size(); ++i) {
    core::SolveCharacter(*w.level, settings, w.characters[i], &states[i], &out);
  }
  time_s += 1.0 / 60.0;
  for (auto _ : state) {
    core::CharacterInput input = w.characters[next];
    input.time_s = time_s;
    core::SolveCharacter(*w.level, settings, input, &states[next], &out);
    benchmark::DoNotOptimize(out.feet.data());
    feet += input.feet.size();
    if (++next == w.characters.size()) {
      next = 0;
      time_s += 1.0 / 60.0;
    }
  }
  state.counters["feet_per_s"] =
      benchmark::Counter(static_cast<double>(feet), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SolveStateful)->Arg(1)->Arg(5);

void BM_LevelCastRays(benchmark::State& state) {
  Workload& w = TheWorkload();
  const size_t batch = static_cast<size_t>(state.range(0));
  std::vector<core::GroundHit> hits(batch);
  size_t rays = 0, next = 0;
  for (auto _ : state) {
    if (next + batch > w.foot_rays.size()) next = 0;
    w.level->CastRays(std::span(w.foot_rays).subspan(next, batch), hits);
    benchmark::DoNotOptimize(hits.data());
    rays += batch;
    next += batch;
  }
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LevelCastRays)->Arg(1)->Arg(8)->Arg(64);

void BM_RawEmbree1(benchmark::State& state) {
  Workload& w = TheWorkload();
  size_t rays = 0, next = 0;
  for (auto _ : state) {
    if (next + 64 > w.foot_rays.size()) next = 0;
    benchmark::DoNotOptimize(w.raw->Intersect1(std::span(w.foot_rays).subspan(next, 64)));
    rays += 64;
    next += 64;
  }
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RawEmbree1);

void BM_RawEmbree8(benchmark::State& state) {
  Workload& w = TheWorkload();
  size_t rays = 0, next = 0;
  for (auto _ : state) {
    if (next + 64 > w.foot_rays.size()) next = 0;
    benchmark::DoNotOptimize(w.raw->Intersect8(std::span(w.foot_rays).subspan(next, 64)));
    rays += 64;
    next += 64;
  }
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RawEmbree8);

}  // namespace
}  // namespace footfall::bench

BENCHMARK_MAIN();
