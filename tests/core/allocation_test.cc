// Performance contract: once `out->feet` has capacity and the state has the foot count,
// SolveCharacter allocates nothing (rays live on the stack, or in a per-thread buffer that only
// grows, for large characters). Counted by replacing the global operator new in this binary.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <optional>
#include <vector>

#include "server/core/solver.h"
#include "tests/core/analytic_ground.h"
#include "tests/core/solver_test_util.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// The replaced operator new below allocates with malloc, so its operator delete frees with free.
// gcc 12 inlines that delete into gtest's `delete test` under -fsanitize=address -O1 (the
// sanitizer build) and, not looking into the replaced new, warns that free meets a pointer from
// operator new (-Wmismatched-new-delete): the pair is matched, the warning is wrong here.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace footfall::testing {
namespace {

TEST(AllocationTest, SolvingAgainAllocatesNothingStatelessOrOnAStream) {
  // Every feature on: 5 probes, toes, swinging feet (plant prediction: a second batch), a
  // ceiling slab to re-cast through, different ik and body masks (capsule rays cast twice), a
  // step probe ahead. 40 feet x 5 probes overflow the stack buffers into the per-thread ones.
  AnalyticGround ground;
  ground.AddFloor(0.0f, 1);
  ground.AddFloor(0.0f, 2);
  ground.AddBox({-2.0f, 0.47f, -2.0f}, {-1.0f, 0.52f, 2.0f}, 1);
  core::SolverSettings settings;
  settings.ik_layer_mask = 1u << 1;
  settings.body_layer_mask = 1u << 2;
  for (size_t foot_count : {2u, 4u, 40u}) {
    std::vector<core::FootInput> feet;
    for (size_t i = 0; i < foot_count; ++i) {
      const float x = -1.5f + 0.1f * static_cast<float>(i % 30);
      const bool swinging = i % 2 == 1;
      feet.push_back(Foot({x, swinging ? 0.2f : 0.09f, 0.0f}, YawPitchRoll(0.0f),
                          swinging ? std::optional<float>(0.1f) : std::nullopt));
    }
    core::CharacterOutput out;
    core::CharacterState state;
    core::CharacterInput input = Character(feet, {-1.5f, 0.0f, 0.0f}, {1.0f, 0.0f, 0.0f});
    core::SolveCharacter(ground, settings, input, nullptr, &out);  // warm up out, buffers
    core::SolveCharacter(ground, settings, input, &state, &out);   // warm up state
    const long before = g_allocations.load();
    for (int frame = 1; frame <= 10; ++frame) {
      input.time_s = frame / 60.0;
      core::SolveCharacter(ground, settings, input, &state, &out);
      core::SolveCharacter(ground, settings, input, nullptr, &out);
    }
    EXPECT_EQ(g_allocations.load() - before, 0) << foot_count << " feet";
    size_t predicted = 0;
    for (const core::FootOutput& foot : out.feet) predicted += foot.plant_predicted ? 1 : 0;
    EXPECT_EQ(predicted, foot_count / 2);  // the second batch did run
  }
}

}  // namespace
}  // namespace footfall::testing
