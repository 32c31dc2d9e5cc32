// Movable parts of a Level (issue 14): each part its own scene, instanced in a top level that
// PosedLevel moves. Rays against moved parts must match the same mesh baked at the moved
// transform into a static level.
#include <gtest/gtest.h>

#include <cmath>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <random>
#include <vector>

#include "server/level/level.h"

namespace footfall::level {
namespace {

using core::GroundHit;
using core::GroundRay;
using core::PartMotion;

EmbreeDevice& Device() {
  static EmbreeDevice device;
  return device;
}

void AddQuad(MeshData& mesh, glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d, uint32_t part) {
  const auto base = static_cast<uint32_t>(mesh.vertex_count());
  for (const glm::vec3& p : {a, b, c, d})
    mesh.positions.insert(mesh.positions.end(), {p.x, p.y, p.z});
  mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  mesh.part_ids.insert(mesh.part_ids.end(), 2, part);
}

// A closed box of half sizes `h` centered on `c`, on `part`.
void AddBox(MeshData& mesh, glm::vec3 c, glm::vec3 h, uint32_t part) {
  const glm::vec3 p[8] = {c + glm::vec3(-h.x, -h.y, -h.z), c + glm::vec3(h.x, -h.y, -h.z),
                          c + glm::vec3(h.x, -h.y, h.z),   c + glm::vec3(-h.x, -h.y, h.z),
                          c + glm::vec3(-h.x, h.y, -h.z),  c + glm::vec3(h.x, h.y, -h.z),
                          c + glm::vec3(h.x, h.y, h.z),    c + glm::vec3(-h.x, h.y, h.z)};
  AddQuad(mesh, p[0], p[1], p[2], p[3], part);
  AddQuad(mesh, p[4], p[7], p[6], p[5], part);
  AddQuad(mesh, p[0], p[4], p[5], p[1], part);
  AddQuad(mesh, p[3], p[2], p[6], p[7], part);
  AddQuad(mesh, p[0], p[3], p[7], p[4], part);
  AddQuad(mesh, p[1], p[5], p[6], p[2], part);
}

// A floor (static) at y = 0 and two platforms: part 1 a 2 x 0.2 x 2 slab at the origin, part 7 a
// 1 m cube at (5, 0.5, 0) on layer 3.
MeshData PlatformLevel() {
  MeshData mesh;
  AddQuad(mesh, {-20, 0, -20}, {-20, 0, 20}, {20, 0, 20}, {20, 0, -20}, 0);
  AddBox(mesh, {0, 0.1f, 0}, {1, 0.1f, 1}, 1);
  AddBox(mesh, {5, 0.5f, 0}, {0.5f, 0.5f, 0.5f}, 7);
  return mesh;
}

std::vector<uint8_t> Layers(const MeshData& mesh) {
  std::vector<uint8_t> layers(mesh.triangle_count(), 0);
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    if (mesh.part_ids[t] == 7) layers[t] = 3;
  }
  return layers;
}

std::shared_ptr<const Level> Build(const MeshData& mesh, const std::string& id = "parts") {
  auto built = Level::Build(Device(), mesh, Layers(mesh), id, 1, id);
  EXPECT_TRUE(built.ok()) << built.status().message();
  return built.ok() ? *built : nullptr;
}

// The same mesh with every part's vertices moved by its motion, all static.
MeshData Baked(const MeshData& mesh, const std::vector<PartMotion>& motions) {
  MeshData baked = mesh;
  std::vector<uint8_t> moved(mesh.vertex_count(), 0);
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    for (const PartMotion& m : motions) {
      if (m.part_id != mesh.part_ids[t]) continue;
      for (int corner = 0; corner < 3; ++corner) {
        const uint32_t v = mesh.indices[3 * t + static_cast<size_t>(corner)];
        if (moved[v]) continue;
        moved[v] = 1;
        const glm::vec3 p(mesh.positions[3 * v], mesh.positions[3 * v + 1],
                          mesh.positions[3 * v + 2]);
        const glm::vec3 q = m.position + m.rotation * p;
        baked.positions[3 * v] = q.x;
        baked.positions[3 * v + 1] = q.y;
        baked.positions[3 * v + 2] = q.z;
      }
    }
  }
  baked.part_ids.clear();
  return baked;
}

PartMotion Motion(uint32_t id, glm::vec3 position, float yaw_deg, float roll_deg = 0.0f) {
  PartMotion m;
  m.part_id = id;
  m.position = position;
  m.rotation = glm::angleAxis(glm::radians(yaw_deg), glm::vec3(0, 1, 0)) *
               glm::angleAxis(glm::radians(roll_deg), glm::vec3(0, 0, 1));
  return m;
}

TEST(MovingParts, LevelCountsItsPartsAndSeesThemAtIdentity) {
  const MeshData mesh = PlatformLevel();
  auto level = Build(mesh);
  ASSERT_TRUE(level);
  EXPECT_EQ(level->info().part_ids, (std::vector<uint32_t>{1, 7}));
  EXPECT_EQ(level->info().triangle_count, 26u);
  EXPECT_EQ(level->info().layer_triangle_counts[3], 12u);
  EXPECT_EQ(level->PartIndex(7), 1);
  EXPECT_EQ(level->PartIndex(2), -1);
  EXPECT_EQ(level->PartIndex(0), -1);
  std::vector<float> positions;
  std::vector<uint32_t> indices;
  std::vector<uint8_t> layers;
  level->ExportMesh(&positions, &indices, &layers);
  EXPECT_EQ(indices.size(), 3u * 26u);
  EXPECT_EQ(layers.size(), 26u);
  for (uint32_t i : indices) EXPECT_LT(i, positions.size() / 3);

  GroundRay ray;
  ray.origin = {0, 2, 0};
  ray.max_distance_m = 5.0f;
  GroundHit hit;
  level->CastRays({&ray, 1}, {&hit, 1});
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.point.y, 0.2f, 1e-5f);
  EXPECT_EQ(hit.part_id, 1u);
  ASSERT_NE(level->FindPart(1), nullptr);
  EXPECT_EQ(level->FindPart(1)->part_id, 1u);
  ray.origin = {3, 2, 0};
  level->CastRays({&ray, 1}, {&hit, 1});
  ASSERT_TRUE(hit.hit);
  EXPECT_EQ(hit.part_id, 0u);
  EXPECT_NEAR(hit.point.y, 0.0f, 1e-6f);
}

TEST(MovingParts, RaysAgainstMovedPartsMatchTheBakedReference) {
  const MeshData mesh = PlatformLevel();
  auto level = Build(mesh);
  ASSERT_TRUE(level);
  const std::vector<PartMotion> motions = {Motion(1, {1.5f, 2.0f, -0.5f}, 30.0f, 10.0f),
                                           Motion(7, {-3.0f, 0.25f, 2.0f}, -75.0f, -5.0f)};
  auto reference = Build(Baked(mesh, motions), "baked");
  ASSERT_TRUE(reference);
  PosedLevel posed(level);
  ASSERT_TRUE(posed.SetParts(motions, "parts").ok());

  std::mt19937 random(14);
  std::uniform_real_distribution<float> xz(-4.0f, 4.0f);
  std::uniform_real_distribution<float> tilt(-0.4f, 0.4f);
  std::vector<GroundRay> rays(3000);
  for (GroundRay& r : rays) {
    r.origin = {xz(random), 4.0f, xz(random)};
    r.direction = glm::normalize(glm::vec3(tilt(random), -1.0f, tilt(random)));
    r.max_distance_m = 10.0f;
    r.layer_mask = random() % 4 == 0 ? ~(1u << 3) : core::kAllLayers;
  }
  std::vector<GroundHit> got(rays.size()), want(rays.size());
  posed.CastRays(rays, got);
  reference->CastRays(rays, want);
  size_t on_parts = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    ASSERT_EQ(got[i].hit, want[i].hit) << "ray " << i;
    if (!got[i].hit) continue;
    EXPECT_NEAR(got[i].distance_m, want[i].distance_m, 1e-4f) << "ray " << i;
    EXPECT_LT(glm::length(got[i].point - want[i].point), 1e-4f) << "ray " << i;
    EXPECT_GT(glm::dot(got[i].normal, want[i].normal), 0.9999f) << "ray " << i;
    EXPECT_EQ(got[i].layer, want[i].layer) << "ray " << i;
    EXPECT_EQ(got[i].triangle_index, want[i].triangle_index) << "ray " << i;
    EXPECT_EQ(got[i].front_face, want[i].front_face) << "ray " << i;
    EXPECT_EQ(got[i].part_id, mesh.part_ids[want[i].triangle_index]) << "ray " << i;
    if (got[i].part_id != 0) {
      ++on_parts;
      ASSERT_NE(posed.FindPart(got[i].part_id), nullptr);
    }
  }
  EXPECT_GT(on_parts, 100u);  // the comparison covered the parts, not only the floor
}

TEST(MovingParts, PosesAreIndependentAndTheLevelNeverChanges) {
  auto level = Build(PlatformLevel());
  ASSERT_TRUE(level);
  PosedLevel up(level), away(level);
  const PartMotion lifted = Motion(1, {0, 3, 0}, 0);
  const PartMotion moved = Motion(1, {10, 0, 0}, 0);
  ASSERT_TRUE(up.SetParts({&lifted, 1}, "parts").ok());
  ASSERT_TRUE(away.SetParts({&moved, 1}, "parts").ok());
  GroundRay ray;
  ray.origin = {0, 5, 0};
  ray.max_distance_m = 10.0f;
  GroundHit a, b, c;
  up.CastRays({&ray, 1}, {&a, 1});
  away.CastRays({&ray, 1}, {&b, 1});
  level->CastRays({&ray, 1}, {&c, 1});
  EXPECT_NEAR(a.point.y, 3.2f, 1e-5f);
  EXPECT_EQ(a.part_id, 1u);
  EXPECT_NEAR(b.point.y, 0.0f, 1e-6f);  // the platform left: the floor
  EXPECT_EQ(b.part_id, 0u);
  EXPECT_NEAR(c.point.y, 0.2f, 1e-5f);  // the level itself stays at identity
}

TEST(MovingParts, UnknownPartIsNamedAndChangesNothing) {
  auto level = Build(PlatformLevel());
  ASSERT_TRUE(level);
  PosedLevel posed(level);
  const std::vector<PartMotion> parts = {Motion(1, {0, 3, 0}, 0), Motion(9, {0, 0, 0}, 0)};
  const core::Status status = posed.SetParts(parts, "parts");
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("parts[1].part_id 9 is not a part of level 'parts'"),
            std::string::npos)
      << status.message();
  EXPECT_EQ(posed.FindPart(1)->position, glm::vec3(0.0f));
}

TEST(MovingParts, ThousandPartsBuildOnceAndRecommitOnlyTheTopLevel) {
  MeshData mesh;
  AddQuad(mesh, {-200, 0, -200}, {-200, 0, 200}, {200, 0, 200}, {200, 0, -200}, 0);
  for (uint32_t i = 0; i < 1000; ++i) {
    AddBox(mesh,
           {static_cast<float>(i % 40) * 4.0f - 80.0f, 0.5f,
            static_cast<float>(i / 40) * 4.0f - 50.0f},
           {1, 0.5f, 1}, i + 1);
  }
  auto built = Level::Build(Device(), mesh, std::vector<uint8_t>(mesh.triangle_count(), 0),
                            "thousand", 1, "thousand");
  ASSERT_TRUE(built.ok()) << built.status().message();
  EXPECT_EQ((*built)->info().part_ids.size(), 1000u);
  EXPECT_GT((*built)->info().memory_bytes, 0u);
  PosedLevel posed(*built);
  std::vector<PartMotion> motions(1000);
  for (uint32_t i = 0; i < 1000; ++i) motions[i] = Motion(i + 1, {0, 1, 0}, 0);
  ASSERT_TRUE(posed.SetParts(motions, "parts").ok());
  GroundRay ray;
  ray.origin = {-80, 5, -50};
  ray.max_distance_m = 10.0f;
  GroundHit hit;
  posed.CastRays({&ray, 1}, {&hit, 1});
  ASSERT_TRUE(hit.hit);
  EXPECT_EQ(hit.part_id, 1u);
  EXPECT_NEAR(hit.point.y, 2.0f, 1e-5f);
}

}  // namespace
}  // namespace footfall::level
