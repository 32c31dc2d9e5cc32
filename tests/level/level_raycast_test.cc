// Level::Build and Level::CastRays against analytic geometry: known planes, boxes and grids.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>
#include <random>
#include <thread>
#include <vector>

#include "server/level/level.h"

namespace footfall::level {
namespace {

using core::GroundHit;
using core::GroundRay;

EmbreeDevice& Device() {
  static EmbreeDevice device;
  return device;
}

// Appends the quad a-b-c-d (two triangles abc, acd) to `mesh`, its four vertices unshared.
void AddQuad(MeshData& mesh, glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d) {
  const auto base = static_cast<uint32_t>(mesh.vertex_count());
  for (const glm::vec3& p : {a, b, c, d})
    mesh.positions.insert(mesh.positions.end(), {p.x, p.y, p.z});
  mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
}

// A horizontal square at height y, half size h, centered on the Y axis.
MeshData HorizontalSquare(float y, float h = 10.0f) {
  MeshData mesh;
  AddQuad(mesh, {-h, y, -h}, {-h, y, h}, {h, y, h}, {h, y, -h});
  return mesh;
}

// The closed box [-1, 1]^3, 12 triangles.
MeshData Box() {
  MeshData mesh;
  const glm::vec3 c[8] = {{-1, -1, -1}, {1, -1, -1}, {1, -1, 1}, {-1, -1, 1},
                          {-1, 1, -1},  {1, 1, -1},  {1, 1, 1},  {-1, 1, 1}};
  AddQuad(mesh, c[0], c[1], c[2], c[3]);
  AddQuad(mesh, c[4], c[7], c[6], c[5]);
  AddQuad(mesh, c[0], c[4], c[5], c[1]);
  AddQuad(mesh, c[3], c[2], c[6], c[7]);
  AddQuad(mesh, c[0], c[3], c[7], c[4]);
  AddQuad(mesh, c[1], c[5], c[6], c[2]);
  return mesh;
}

// An n x n grid of quads with shared vertices, each split along its (i, j)-(i+1, j+1) diagonal.
// Vertex (i, j) is at `origin + i * du + j * dv`.
MeshData Grid(int n, glm::vec3 origin, glm::vec3 du, glm::vec3 dv) {
  MeshData mesh;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      const glm::vec3 p = origin + static_cast<float>(i) * du + static_cast<float>(j) * dv;
      mesh.positions.insert(mesh.positions.end(), {p.x, p.y, p.z});
    }
  }
  const auto at = [n](int i, int j) { return static_cast<uint32_t>(i * (n + 1) + j); };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      mesh.indices.insert(mesh.indices.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      mesh.indices.insert(mesh.indices.end(), {at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  return mesh;
}

std::shared_ptr<const Level> BuildOrDie(const MeshData& mesh, std::vector<uint8_t> layers = {}) {
  if (layers.empty()) layers.assign(mesh.triangle_count(), 0);
  auto level = Level::Build(Device(), mesh, layers, "test", 1, "test.obj");
  EXPECT_TRUE(level.ok()) << level.status().message();
  return level.ok() ? *level : nullptr;
}

GroundHit Cast(const Level& level, const GroundRay& ray) {
  GroundHit hit;
  level.CastRays({&ray, 1}, {&hit, 1});
  return hit;
}

GroundRay Ray(glm::vec3 origin, glm::vec3 direction, float max_distance_m,
              uint32_t layer_mask = core::kAllLayers) {
  GroundRay ray;
  ray.origin = origin;
  ray.direction = direction;
  ray.max_distance_m = max_distance_m;
  ray.layer_mask = layer_mask;
  return ray;
}

//          O  origin (1, 3, 2), direction (0.5, -3, 0.25): not unit
//           \                                                   .
//            \ d = |t|                       plane through (0, 0.5, 0),
//   __________X__________  <- tilted, normal n = normalize(0.2, 1, -0.1)
TEST(LevelRaycastTest, RayHitsATiltedPlaneAtTheKnownDistanceEvenWithANonUnitDirection) {
  const glm::vec3 n = glm::normalize(glm::vec3(0.2f, 1.0f, -0.1f));
  const glm::vec3 q(0.0f, 0.5f, 0.0f);  // a point of the plane
  const glm::vec3 u = glm::normalize(glm::cross(n, glm::vec3(0, 0, 1)));
  const glm::vec3 v = glm::cross(n, u);
  const float h = 20.0f;
  MeshData mesh;
  AddQuad(mesh, q - h * u - h * v, q + h * u - h * v, q + h * u + h * v, q - h * u + h * v);
  const auto level = BuildOrDie(mesh);

  const glm::vec3 origin(1.0f, 3.0f, 2.0f);
  const glm::vec3 direction(0.5f, -3.0f, 0.25f);
  const glm::vec3 unit = glm::normalize(direction);
  const float expected_m = glm::dot(n, q - origin) / glm::dot(n, unit);
  ASSERT_GT(expected_m, 0.0f);

  const GroundHit hit = Cast(*level, Ray(origin, direction, 10.0f));
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.distance_m, expected_m, 1e-5f);
  EXPECT_NEAR(glm::distance(hit.point, origin + unit * expected_m), 0.0f, 1e-5f);
  EXPECT_NEAR(glm::dot(hit.point - q, n), 0.0f, 1e-5f);  // on the plane
  EXPECT_NEAR(glm::dot(hit.normal, n), 1.0f, 1e-6f);     // seen from above: n itself
  EXPECT_LT(hit.triangle_index, 2u);
}

//        O (above)            the same tilted plane seen from both sides: the normal
//        |                    is unit and points back at the ray's origin each time.
//   -----X------  plane
//        |
//        O (below)
TEST(LevelRaycastTest, TheNormalIsUnitAndFacesTheRayFromAboveAndFromBelow) {
  MeshData mesh = Grid(4, {-2.0f, 0.0f, -2.0f}, {1.0f, 0.3f, 0.0f}, {0.0f, -0.1f, 1.0f});
  const auto level = BuildOrDie(mesh);
  const glm::vec3 plane_normal =
      glm::normalize(glm::cross(glm::vec3(0.0f, -0.1f, 1.0f), glm::vec3(1.0f, 0.3f, 0.0f)));
  for (const float side : {1.0f, -1.0f}) {
    const glm::vec3 direction(0.05f, -side, 0.02f);
    const GroundHit hit = Cast(*level, Ray({0.3f, side * 5.0f, 0.4f}, direction, 20.0f));
    ASSERT_TRUE(hit.hit) << "side " << side;
    EXPECT_NEAR(glm::length(hit.normal), 1.0f, 1e-6f);
    EXPECT_LE(glm::dot(hit.normal, direction), 0.0f);
    EXPECT_NEAR(std::abs(glm::dot(hit.normal, plane_normal)), 1.0f, 1e-5f);
  }
}

//   O           O ->         O           O (dir 0)     O (NaN)
//   |                        |
//   | 1 m max                | max 0
//   v
//   ...  2 m  ...
//   ---------------------- plane y = 0 -----------------------
TEST(LevelRaycastTest, AMissIsAMiss) {
  const auto level = BuildOrDie(HorizontalSquare(0.0f));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<GroundRay> misses = {
      Ray({0, 2, 0}, {0, -1, 0}, 1.0f),        // the plane is beyond max distance
      Ray({0, 2, 0}, {0, 1, 0}, 100.0f),       // pointing away
      Ray({0, 2, 0}, {1, 0, 0}, 100.0f),       // parallel to it
      Ray({0, 2, 0}, {0, -1, 0}, 0.0f),        // zero length
      Ray({0, 2, 0}, {0, -1, 0}, -3.0f),       // negative length
      Ray({0, 2, 0}, {0, 0, 0}, 100.0f),       // zero direction
      Ray({nan, 2, 0}, {0, -1, 0}, 100.0f),    // NaN origin
      Ray({0, 2, 0}, {0, -inf, 0}, 100.0f),    // infinite direction
      Ray({0, 2, 0}, {0, -1, 0}, nan),         // NaN length
      Ray({20, 2, 0}, {0, -1, 0}, 100.0f),     // beside the square
      Ray({0, 2, 0}, {0, -1, 0}, 100.0f, 0u),  // sees no layer
  };
  std::vector<GroundHit> hits(misses.size());
  hits.front().hit = true;  // must be overwritten
  level->CastRays(misses, hits);
  for (size_t i = 0; i < misses.size(); ++i) EXPECT_FALSE(hits[i].hit) << "ray " << i;
  // And one by one (the single-ray path).
  for (size_t i = 0; i < misses.size(); ++i) EXPECT_FALSE(Cast(*level, misses[i]).hit) << i;
  // Exactly reaching the plane is a hit: the range is inclusive.
  EXPECT_TRUE(Cast(*level, Ray({0, 2, 0}, {0, -1, 0}, 2.0f)).hit);
}

//   O  mask: all -> hits y = 2 (layer 2); mask 1 << 1 -> hits y = 1; mask 1 << 3 -> miss
//   |
//   ====== y = 2, layer 2
//   ------ y = 1, layer 1
TEST(LevelRaycastTest, TheLayerMaskHidesALayer) {
  MeshData mesh = HorizontalSquare(1.0f);
  const MeshData upper = HorizontalSquare(2.0f);
  const auto base = static_cast<uint32_t>(mesh.vertex_count());
  mesh.positions.insert(mesh.positions.end(), upper.positions.begin(), upper.positions.end());
  for (uint32_t index : upper.indices) mesh.indices.push_back(base + index);
  const auto level = BuildOrDie(mesh, {1, 1, 2, 2});
  EXPECT_EQ(level->info().layer_triangle_counts[1], 2u);
  EXPECT_EQ(level->info().layer_triangle_counts[2], 2u);

  const GroundHit all = Cast(*level, Ray({0, 3, 0}, {0, -1, 0}, 10.0f));
  ASSERT_TRUE(all.hit);
  EXPECT_NEAR(all.distance_m, 1.0f, 1e-6f);
  EXPECT_EQ(all.layer, 2u);
  EXPECT_GE(all.triangle_index, 2u);

  const GroundHit lower = Cast(*level, Ray({0, 3, 0}, {0, -1, 0}, 10.0f, 1u << 1));
  ASSERT_TRUE(lower.hit);
  EXPECT_NEAR(lower.distance_m, 2.0f, 1e-6f);
  EXPECT_EQ(lower.layer, 1u);
  EXPECT_LT(lower.triangle_index, 2u);

  EXPECT_FALSE(Cast(*level, Ray({0, 3, 0}, {0, -1, 0}, 10.0f, 1u << 3)).hit);
}

//   +-------------+
//   |             |
//   |   O------>  X  inner face x = 1: distance 0.8, normal (-1, 0, 0) (facing the ray)
//   |  (0.2, ..)  |
//   +-------------+  the closed box [-1, 1]^3
TEST(LevelRaycastTest, ARayStartingInsideAClosedBoxHitsTheInnerFace) {
  const auto level = BuildOrDie(Box());
  const GroundHit hit = Cast(*level, Ray({0.2f, 0.3f, -0.1f}, {2.0f, 0.0f, 0.0f}, 5.0f));
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.distance_m, 0.8f, 1e-6f);
  EXPECT_NEAR(hit.point.x, 1.0f, 1e-6f);
  EXPECT_NEAR(hit.normal.x, -1.0f, 1e-6f);
  EXPECT_NEAR(hit.normal.y, 0.0f, 1e-6f);
  EXPECT_NEAR(hit.normal.z, 0.0f, 1e-6f);

  const GroundHit down = Cast(*level, Ray({0.2f, 0.3f, -0.1f}, {0.0f, -1.0f, 0.0f}, 5.0f));
  ASSERT_TRUE(down.hit);
  EXPECT_NEAR(down.distance_m, 1.3f, 1e-6f);
  EXPECT_NEAR(down.normal.y, 1.0f, 1e-6f);  // the floor's inside faces up, at the ray
}

//             O          from outside (above, below, beside): the face it enters through, a
//             |          front face (its outward normal faces the ray)
//        +----X----+
//   O -> X    O -> X     from inside (down, up, sideways): the face it leaves through, a back
//        |    |    |     face
//        +----X----+     the closed box [-1, 1]^3, wound outward (counter-clockwise seen from
//             ^          outside, as OBJ and glTF expect)
//             O
TEST(LevelRaycastTest, FrontFaceIsTrueFromOutsideAClosedBoxAndFalseFromInside) {
  const auto level = BuildOrDie(Box());
  struct Case {
    glm::vec3 origin, direction;
    float y;
    bool front_face;
  };
  for (const Case& c : {Case{{0.2f, 3.0f, -0.1f}, {0, -1, 0}, 1.0f, true},
                        Case{{0.2f, 0.3f, -0.1f}, {0, -1, 0}, -1.0f, false},
                        Case{{0.2f, 0.3f, -0.1f}, {0, 1, 0}, 1.0f, false},
                        Case{{0.2f, -3.0f, -0.1f}, {0, 1, 0}, -1.0f, true},
                        Case{{-4.0f, 0.3f, -0.1f}, {1, 0, 0}, 0.3f, true},
                        Case{{0.2f, 0.3f, -0.1f}, {1, 0, 0}, 0.3f, false}}) {
    // One by one (the single-ray path) and as a packet of 16 equal rays (the packet path).
    const GroundRay ray = Ray(c.origin, c.direction, 10.0f);
    const GroundHit hit = Cast(*level, ray);
    ASSERT_TRUE(hit.hit);
    EXPECT_NEAR(hit.point.y, c.y, 1e-6f);
    EXPECT_EQ(hit.front_face, c.front_face) << "from " << c.origin.x << " " << c.origin.y;
    EXPECT_LE(glm::dot(hit.normal, c.direction), 0.0f);  // the normal faces the ray either way
    const std::vector<GroundRay> rays(16, ray);
    std::vector<GroundHit> hits(rays.size());
    level->CastRays(rays, hits);
    for (const GroundHit& h : hits) {
      ASSERT_TRUE(h.hit);
      EXPECT_EQ(h.front_face, c.front_face);
    }
  }
}

// A triangulated, tilted plane; rays cross it exactly at a shared vertex (where 6 triangles
// meet), on a shared axis edge and on a shared diagonal edge, from straight above and slanted:
//
//     +-----+-----+
//     |   / |   / |     X  vertex: 6 triangles share it
//     | /   O /   |     -  axis edge: 2 triangles share it
//     +-----X--O--+     /  diagonal edge: 2 triangles share it
//     |   / |   / |
//     | /   | /   |     None may slip through the crack between its neighbours.
//     +-----+-----+
TEST(LevelRaycastTest, RaysExactlyThroughASharedVertexOrAlongASharedEdgeStillHit) {
  const int n = 16;
  const glm::vec3 origin(-1.3f, 0.7f, -0.9f);
  const glm::vec3 du(0.173f, 0.021f, 0.0f);
  const glm::vec3 dv(0.0f, -0.013f, 0.161f);
  const auto level = BuildOrDie(Grid(n, origin, du, dv));
  const auto point = [&](float i, float j) { return origin + i * du + j * dv; };

  std::vector<glm::vec3> targets;
  for (int i = 1; i < n; ++i) {
    for (int j = 1; j < n; ++j) {
      const auto fi = static_cast<float>(i);
      const auto fj = static_cast<float>(j);
      targets.push_back(point(fi, fj));                  // shared vertex
      targets.push_back(point(fi + 0.5f, fj));           // shared edge along u
      targets.push_back(point(fi, fj + 0.5f));           // shared edge along v
      targets.push_back(point(fi + 0.5f, fj + 0.5f));    // shared diagonal
      targets.push_back(point(fi + 0.25f, fj + 0.25f));  // on the diagonal, off-center
    }
  }
  int misses = 0;
  for (const glm::vec3& direction :
       {glm::vec3(0, -1, 0), glm::vec3(0.3f, -1, 0.2f), glm::vec3(-0.7f, -1, 0.1f)}) {
    const glm::vec3 unit = glm::normalize(direction);
    std::vector<GroundRay> rays;
    for (const glm::vec3& target : targets) rays.push_back(Ray(target - 3.0f * unit, unit, 10.0f));
    std::vector<GroundHit> hits(rays.size());
    level->CastRays(rays, hits);
    for (size_t k = 0; k < hits.size(); ++k) {
      if (!hits[k].hit) {
        ++misses;
        continue;
      }
      EXPECT_NEAR(hits[k].distance_m, 3.0f, 1e-4f);
    }
  }
  EXPECT_EQ(misses, 0);
}

// A bumpy grid and a mix of hits, misses, masks and degenerate rays: packets of any fill give
// exactly what single rays give.
TEST(LevelRaycastTest, BatchSizes1To100GiveTheSameAnswersAsSingleRays) {
  MeshData mesh = Grid(40, {-4.0f, 0.0f, -4.0f}, {0.2f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.2f});
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    float* p = &mesh.positions[3 * v];
    p[1] = 0.3f * std::sin(1.7f * p[0]) * std::cos(1.1f * p[2]);
  }
  std::vector<uint8_t> layers(mesh.triangle_count());
  for (size_t t = 0; t < layers.size(); ++t) layers[t] = static_cast<uint8_t>(t % 3);
  const auto level = BuildOrDie(mesh, layers);

  std::mt19937 rng(7);
  std::uniform_real_distribution<float> xz(-5.0f, 5.0f);
  std::uniform_real_distribution<float> tilt(-0.4f, 0.4f);
  std::vector<GroundRay> rays;
  for (int k = 0; k < 100; ++k) {
    GroundRay ray = Ray({xz(rng), 1.0f, xz(rng)}, {tilt(rng), -1.0f, tilt(rng)}, 2.0f);
    if (k % 5 == 1) ray.layer_mask = 0b011;
    if (k % 11 == 3) ray.direction = {0, 0, 0};
    if (k % 13 == 4) ray.max_distance_m = 0.2f;
    rays.push_back(ray);
  }
  std::vector<GroundHit> singles(rays.size());
  for (size_t k = 0; k < rays.size(); ++k) singles[k] = Cast(*level, rays[k]);
  int hit_count = 0;
  for (const GroundHit& h : singles) hit_count += h.hit ? 1 : 0;
  EXPECT_GT(hit_count, 50);
  EXPECT_LT(hit_count, 100);

  for (const size_t batch : {1u, 7u, 8u, 9u, 100u}) {
    std::vector<GroundHit> hits(rays.size());
    for (size_t begin = 0; begin < rays.size(); begin += batch) {
      const size_t count = std::min(batch, rays.size() - begin);
      level->CastRays(std::span(rays).subspan(begin, count), std::span(hits).subspan(begin, count));
    }
    for (size_t k = 0; k < rays.size(); ++k) {
      SCOPED_TRACE(testing::Message() << "batch " << batch << " ray " << k);
      ASSERT_EQ(hits[k].hit, singles[k].hit);
      if (!hits[k].hit) continue;
      EXPECT_NEAR(hits[k].distance_m, singles[k].distance_m, 1e-6f);
      EXPECT_EQ(hits[k].triangle_index, singles[k].triangle_index);
      EXPECT_EQ(hits[k].layer, singles[k].layer);
      EXPECT_NEAR(glm::distance(hits[k].normal, singles[k].normal), 0.0f, 1e-6f);
    }
  }
}

// Small squares side by side along X, on interleaved layers, with degenerate triangles between
// them (kept out of the scene): each hit names its triangle in load order and its layer.
TEST(LevelRaycastTest, TriangleIndexMapsBackToLoadOrderAcrossLayersAndDegenerateTriangles) {
  MeshData mesh;
  std::vector<uint8_t> layers;
  std::vector<glm::vec3> centers;  // of each real triangle, by triangle index (NaN: degenerate)
  for (int k = 0; k < 12; ++k) {
    const float x = static_cast<float>(k);
    const auto base = static_cast<uint32_t>(mesh.vertex_count());
    mesh.positions.insert(mesh.positions.end(), {x, 0, 0, x + 0.9f, 0, 0, x, 0, 0.9f});
    mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2});
    layers.push_back(static_cast<uint8_t>((k * 7) % 5));
    centers.push_back({x + 0.3f, 0.0f, 0.3f});
    if (k % 4 == 1) {  // a degenerate triangle: a repeated index
      mesh.indices.insert(mesh.indices.end(), {base, base, base + 1});
      layers.push_back(4);
      centers.push_back(glm::vec3(std::numeric_limits<float>::quiet_NaN()));
    }
  }
  const auto level = BuildOrDie(mesh, layers);
  uint64_t counted = 0;
  for (uint64_t c : level->info().layer_triangle_counts) counted += c;
  EXPECT_EQ(counted, mesh.triangle_count());  // degenerate ones count on their layer

  for (uint32_t t = 0; t < centers.size(); ++t) {
    if (std::isnan(centers[t].x)) continue;
    const GroundHit hit = Cast(*level, Ray(centers[t] + glm::vec3(0, 1, 0), {0, -1, 0}, 2.0f));
    ASSERT_TRUE(hit.hit) << "triangle " << t;
    EXPECT_EQ(hit.triangle_index, t);
    EXPECT_EQ(hit.layer, layers[t]);
  }
}

TEST(LevelRaycastTest, InfoReportsCountsBoundsLayersMeasuredMemoryAndBuildTime) {
  MeshData mesh = Grid(50, {-1.0f, 2.0f, 3.0f}, {0.1f, 0.0f, 0.0f}, {0.0f, 0.05f, 0.1f});
  mesh.positions.insert(mesh.positions.end(), {100.0f, 100.0f, 100.0f});  // unused: not in bounds
  auto built = Level::Build(Device(), mesh, std::vector<uint8_t>(mesh.triangle_count(), 5), "grid",
                            7, "grid.obj", /*parse_ms=*/12.5);
  ASSERT_TRUE(built.ok()) << built.status().message();
  const LevelInfo& info = (*built)->info();
  EXPECT_EQ(info.level_id, "grid");
  EXPECT_EQ(info.version, 7u);
  EXPECT_EQ(info.triangle_count, 5000u);
  EXPECT_EQ(info.vertex_count, 51u * 51u + 1u);
  EXPECT_NEAR(info.bounds_min.x, -1.0f, 1e-6f);
  EXPECT_NEAR(info.bounds_min.y, 2.0f, 1e-6f);
  EXPECT_NEAR(info.bounds_min.z, 3.0f, 1e-6f);
  EXPECT_NEAR(info.bounds_max.x, 4.0f, 1e-5f);
  EXPECT_NEAR(info.bounds_max.y, 4.5f, 1e-5f);
  EXPECT_NEAR(info.bounds_max.z, 8.0f, 1e-5f);
  ASSERT_EQ(info.layer_triangle_counts.size(), 32u);
  EXPECT_EQ(info.layer_triangle_counts[5], 5000u);
  EXPECT_EQ(info.layer_triangle_counts[0], 0u);
  // At least the index and vertex buffers Embree holds; at most a generous BVH on top.
  EXPECT_GE(info.memory_bytes, 5000u * 12u + 2602u * 12u);
  EXPECT_LE(info.memory_bytes, 5000u * 400u);
  EXPECT_GE(info.build_ms, 12.5);
}

// Each malformed mesh is refused with INVALID_ARGUMENT and a message that names the source and
// the offending element (knock out one input at a time).
TEST(LevelRaycastTest, InvalidMeshesAreRefusedWithNamedMessages) {
  const MeshData good = HorizontalSquare(0.0f);  // 4 vertices, 2 triangles
  const std::vector<uint8_t> two_layers = {0, 0};
  const auto expect_refused = [](const MeshData& mesh, const std::vector<uint8_t>& layers,
                                 const std::string& message) {
    auto built = Level::Build(Device(), mesh, layers, "bad", 1, "levels/bad.obj");
    ASSERT_FALSE(built.ok()) << message;
    EXPECT_EQ(built.status().code(), core::StatusCode::kInvalidArgument);
    EXPECT_EQ(built.status().message(), message);
  };

  MeshData out_of_range = good;
  out_of_range.indices[4] = 912;
  expect_refused(out_of_range, two_layers,
                 "levels/bad.obj: triangle 1 index 912 is beyond 4 vertices");

  MeshData nan_vertex = good;
  nan_vertex.positions[4] = std::numeric_limits<float>::quiet_NaN();
  expect_refused(nan_vertex, two_layers, "levels/bad.obj: vertex 1 is not finite (-10, nan, 10)");

  MeshData inf_vertex = good;
  inf_vertex.positions[9] = std::numeric_limits<float>::infinity();
  expect_refused(inf_vertex, two_layers, "levels/bad.obj: vertex 3 is not finite (inf, 0, -10)");

  expect_refused(MeshData{}, {}, "levels/bad.obj: no triangles");

  expect_refused(good, {0, 0, 0}, "levels/bad.obj: 3 layers for 2 triangles");
  expect_refused(good, {0, 32}, "levels/bad.obj: triangle 1 layer 32 is beyond 31");

  MeshData ragged = good;
  ragged.positions.pop_back();
  expect_refused(ragged, two_layers,
                 "levels/bad.obj: 11 vertex coordinates are not a multiple of 3");
}

TEST(LevelRaycastTest, DegenerateTrianglesAreAcceptedAndNeverHit) {
  MeshData mesh;
  // Three collinear points and a repeated index: nothing to hit, but a valid level.
  mesh.positions = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  mesh.indices = {0, 1, 2, 1, 1, 2};
  const auto level = BuildOrDie(mesh);
  EXPECT_EQ(level->info().triangle_count, 2u);
  EXPECT_FALSE(Cast(*level, Ray({1, 1, 0}, {0, -1, 0}, 5.0f)).hit);
}

// A Level released while another build is measured (a frame dropping an old version during a hot
// replace) is freed after that build, so its freed bytes do not count against the new level.
TEST(LevelRaycastTest, ALevelReleasedDuringAMeasuredBuildIsFreedAfterItAndNotCounted) {
  auto old_level = BuildOrDie(Grid(20, {0, 0, 0}, {1, 0, 0}, {0, 0, 1}));
  const int64_t with_old = Device().allocated_bytes();
  const int64_t measured = Device().MeasureBuild([&] {
    old_level.reset();
    EXPECT_EQ(Device().allocated_bytes(), with_old);  // deferred, not yet freed
  });
  EXPECT_EQ(measured, 0);
  EXPECT_LT(Device().allocated_bytes(), with_old);  // freed once the build ended
}

// A committed Level is immutable: many threads casting at once all get the same answers.
TEST(LevelRaycastTest, ConcurrentCastsFromManyThreadsAgree) {
  const auto level = BuildOrDie(Grid(30, {-3, 0, -3}, {0.2f, 0.01f, 0}, {0, 0.02f, 0.2f}));
  std::vector<GroundRay> rays;
  for (int k = 0; k < 64; ++k) {
    rays.push_back(Ray({-2.5f + 0.08f * static_cast<float>(k), 2.0f, 0.3f}, {0, -1, 0}, 5.0f));
  }
  std::vector<GroundHit> expected(rays.size());
  level->CastRays(rays, expected);
  std::vector<std::thread> threads;
  std::atomic<int> mismatches{0};
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      std::vector<GroundHit> hits(rays.size());
      for (int round = 0; round < 200; ++round) {
        level->CastRays(rays, hits);
        for (size_t k = 0; k < hits.size(); ++k) {
          if (hits[k].hit != expected[k].hit || hits[k].distance_m != expected[k].distance_m) {
            mismatches.fetch_add(1);
          }
        }
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(mismatches.load(), 0);
}

}  // namespace
}  // namespace footfall::level
