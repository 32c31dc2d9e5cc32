#include "tests/bench/terrain.h"

#include <cmath>

namespace footfall::bench {

level::MeshData MakeTerrain(size_t min_triangles) {
  const size_t n = static_cast<size_t>(
      std::ceil(std::sqrt(static_cast<double>(std::max<size_t>(min_triangles, 2)) / 2.0)));
  constexpr float kQuadM = 0.5f;
  const float half_m = 0.5f * kQuadM * static_cast<float>(n);
  level::MeshData mesh;
  mesh.positions.reserve((n + 1) * (n + 1) * 3);
  for (size_t j = 0; j <= n; ++j) {
    for (size_t i = 0; i <= n; ++i) {
      const float x = static_cast<float>(i) * kQuadM - half_m;
      const float z = static_cast<float>(j) * kQuadM - half_m;
      const float y = 2.0f * std::sin(0.05f * x) * std::cos(0.07f * z) +
                      0.6f * std::sin(0.31f * x + 0.17f * z) + 0.15f * std::cos(1.3f * z);
      mesh.positions.insert(mesh.positions.end(), {x, y, z});
    }
  }
  mesh.indices.reserve(n * n * 6);
  const auto vertex = [n](size_t i, size_t j) { return static_cast<uint32_t>(j * (n + 1) + i); };
  for (size_t j = 0; j < n; ++j) {
    for (size_t i = 0; i < n; ++i) {
      mesh.indices.insert(mesh.indices.end(),
                          {vertex(i, j), vertex(i, j + 1), vertex(i + 1, j + 1), vertex(i, j),
                           vertex(i + 1, j + 1), vertex(i + 1, j)});
    }
  }
  level::MeshGroup group;
  group.names = {"terrain"};
  group.first_triangle = 0;
  group.triangle_count = static_cast<uint32_t>(mesh.triangle_count());
  mesh.groups.push_back(group);
  return mesh;
}

}  // namespace footfall::bench
