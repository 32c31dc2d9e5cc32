#include "tests/bench/moving_bench.h"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <glm/gtc/quaternion.hpp>
#include <vector>

#include "server/core/solver.h"
#include "server/level/embree_device.h"
#include "server/level/level.h"

namespace footfall::bench {
namespace {

double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void AddQuad(level::MeshData* mesh, glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d,
             uint32_t part) {
  const auto base = static_cast<uint32_t>(mesh->vertex_count());
  for (const glm::vec3& p : {a, b, c, d}) {
    mesh->positions.insert(mesh->positions.end(), {p.x, p.y, p.z});
  }
  mesh->indices.insert(mesh->indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  mesh->part_ids.insert(mesh->part_ids.end(), 2, part);
}

// A 2 x 0.2 x 2 m slab whose top is at y = 0 of its frame, centered on (cx, cz), on `part`.
void AddSlab(level::MeshData* mesh, float cx, float cz, uint32_t part) {
  const float h = 1.0f, y0 = -0.2f, y1 = 0.0f;
  const glm::vec3 p[8] = {{cx - h, y0, cz - h}, {cx + h, y0, cz - h}, {cx + h, y0, cz + h},
                          {cx - h, y0, cz + h}, {cx - h, y1, cz - h}, {cx + h, y1, cz - h},
                          {cx + h, y1, cz + h}, {cx - h, y1, cz + h}};
  AddQuad(mesh, p[0], p[1], p[2], p[3], part);
  AddQuad(mesh, p[4], p[7], p[6], p[5], part);
  AddQuad(mesh, p[0], p[4], p[5], p[1], part);
  AddQuad(mesh, p[3], p[2], p[6], p[7], part);
  AddQuad(mesh, p[0], p[3], p[7], p[4], part);
  AddQuad(mesh, p[1], p[5], p[6], p[2], part);
}

// A floor 1 m down and `count` slabs on a 4 m grid (parts 1..count, or all static).
level::MeshData SlabLevel(size_t count, bool parts) {
  level::MeshData mesh;
  AddQuad(&mesh, {-300, -1, -300}, {-300, -1, 300}, {300, -1, 300}, {300, -1, -300}, 0);
  const size_t side = static_cast<size_t>(std::ceil(std::sqrt(static_cast<double>(count))));
  for (size_t i = 0; i < count; ++i) {
    AddSlab(&mesh, 4.0f * static_cast<float>(i % side), 4.0f * static_cast<float>(i / side),
            parts ? static_cast<uint32_t>(i + 1) : 0u);
  }
  if (!parts) mesh.part_ids.clear();
  return mesh;
}

std::shared_ptr<const level::Level> Build(const level::EmbreeDevice& device,
                                          const level::MeshData& mesh, const char* id) {
  auto built =
      level::Level::Build(device, mesh, std::vector<uint8_t>(mesh.triangle_count(), 0), id, 1, id);
  return built.ok() ? *built : nullptr;
}

}  // namespace

MovingFigures MeasureMoving(bool quick) {
  MovingFigures out;
  level::EmbreeDevice device;
  out.parts = 100;
  out.characters = quick ? 200 : 1000;
  const int passes = quick ? 5 : 31;
  auto moving_level = Build(device, SlabLevel(out.parts, true), "moving");
  auto static_level = Build(device, SlabLevel(out.parts, false), "static");
  if (!moving_level || !static_level) return out;
  level::PosedLevel posed(moving_level);

  // Characters standing on the slabs (10 per slab at 100 slabs), two feet each.
  const size_t side = static_cast<size_t>(std::ceil(std::sqrt(static_cast<double>(out.parts))));
  std::vector<core::FootInput> feet(2 * out.characters);
  std::vector<core::CharacterInput> inputs(out.characters);
  for (size_t c = 0; c < out.characters; ++c) {
    const size_t slab = c % out.parts;
    const float x =
        4.0f * static_cast<float>(slab % side) - 0.6f + 0.12f * static_cast<float>(c / out.parts);
    const float z = 4.0f * static_cast<float>(slab / side);
    for (size_t f = 0; f < 2; ++f) {
      core::FootInput& foot = feet[2 * c + f];
      foot.ankle_position = {x, 0.08f, z + (f == 0 ? -0.1f : 0.1f)};
      foot.toe_position = foot.ankle_position + glm::vec3(0.0f, -0.05f, 0.13f);
      foot.contact_weight = 1.0f;
    }
    inputs[c].character_id = c;
    inputs[c].root_position = {x, 0.0f, z};
    inputs[c].feet = std::span<const core::FootInput>(&feet[2 * c], 2);
  }
  const core::SolverSettings settings;
  std::vector<core::CharacterState> static_states(out.characters), moving_states(out.characters);
  std::vector<core::CharacterOutput> outputs(out.characters);
  std::vector<core::PartMotion> motions(out.parts);

  std::vector<double> static_us, moving_us, recommit_us, ratios;
  for (int pass = 0; pass < passes; ++pass) {
    const double t = pass / 60.0;
    for (core::CharacterInput& in : inputs) in.time_s = t;
    // Static frame.
    double start = ThreadCpuSeconds();
    for (size_t c = 0; c < out.characters; ++c) {
      core::SolveCharacter(*static_level, settings, inputs[c], &static_states[c], &outputs[c]);
    }
    const double static_s = ThreadCpuSeconds() - start;
    // Moving frame: every part bobs a millimeter (all 100 transforms change), then the solve.
    start = ThreadCpuSeconds();
    for (size_t p = 0; p < out.parts; ++p) {
      motions[p].part_id = static_cast<uint32_t>(p + 1);
      motions[p].position = {0.0f, 0.001f * static_cast<float>(pass % 2), 0.0f};
    }
    (void)posed.SetParts(motions, "parts");
    const double recommit_s = ThreadCpuSeconds() - start;
    for (size_t c = 0; c < out.characters; ++c) {
      core::SolveCharacter(posed, settings, inputs[c], &moving_states[c], &outputs[c]);
    }
    const double moving_s = ThreadCpuSeconds() - start;
    if (pass == 0) continue;  // first frames snap (no history): not the steady state
    static_us.push_back(1e6 * static_s);
    moving_us.push_back(1e6 * moving_s);
    recommit_us.push_back(1e6 * recommit_s);
    ratios.push_back(moving_s / static_s);
  }
  out.static_frame_us = Median(static_us);
  out.moving_frame_us = Median(moving_us);
  out.recommit_us = Median(recommit_us);
  out.moving_over_static = Median(ratios);

  // Memory: 1,000 parts against the same triangles all static.
  const int64_t before = device.allocated_bytes();
  auto thousand = Build(device, SlabLevel(1000, true), "thousand");
  auto thousand_static = Build(device, SlabLevel(1000, false), "thousand_static");
  if (thousand && thousand_static) {
    out.parts_level_bytes = thousand->info().memory_bytes;
    out.static_level_bytes = thousand_static->info().memory_bytes;
    const int64_t held = device.allocated_bytes();
    level::PosedLevel top(thousand);
    out.posed_top_level_bytes =
        static_cast<uint64_t>(std::max<int64_t>(device.allocated_bytes() - held, 0));
  }
  (void)before;
  return out;
}

}  // namespace footfall::bench
