#include "tests/replay/terrain_gen.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

namespace footfall::replay {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
constexpr float kCurbDepth_m = 0.3f;

// A deterministic float in [0, 1) from a seed and an index (no <random> distribution, whose
// results differ between standard libraries).
float Hash01(uint32_t seed, uint32_t index) {
  uint32_t h = seed * 0x9E3779B9u ^ (index + 0x7F4A7C15u) * 0x85EBCA6Bu;
  h ^= h >> 16;
  h *= 0x7FEB352Du;
  h ^= h >> 15;
  h *= 0x846CA68Bu;
  h ^= h >> 16;
  return static_cast<float>(h >> 8) / static_cast<float>(1u << 24);
}

class MeshBuilder {
 public:
  explicit MeshBuilder(const std::string& group) { group_ = group; }

  uint32_t Vertex(const glm::vec3& p) {
    mesh_.positions.insert(mesh_.positions.end(), {p.x, p.y, p.z});
    return static_cast<uint32_t>(mesh_.positions.size() / 3 - 1);
  }
  // a b c d counter-clockwise seen from the side the face looks at.
  void Quad(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c, const glm::vec3& d) {
    const uint32_t ia = Vertex(a), ib = Vertex(b), ic = Vertex(c), id = Vertex(d);
    mesh_.indices.insert(mesh_.indices.end(), {ia, ib, ic, ia, ic, id});
  }
  // A heightfield over [lo, hi] (x, z) with cells of at most `cell_m`, shared vertices.
  void Heightfield(float x0, float z0, float x1, float z1, float cell_m,
                   const std::function<float(float, float)>& height) {
    const int nx = std::max(1, static_cast<int>(std::ceil((x1 - x0) / cell_m)));
    const int nz = std::max(1, static_cast<int>(std::ceil((z1 - z0) / cell_m)));
    const uint32_t base = static_cast<uint32_t>(mesh_.positions.size() / 3);
    for (int j = 0; j <= nz; ++j) {
      for (int i = 0; i <= nx; ++i) {
        const float x = x0 + (x1 - x0) * static_cast<float>(i) / static_cast<float>(nx);
        const float z = z0 + (z1 - z0) * static_cast<float>(j) / static_cast<float>(nz);
        Vertex({x, height(x, z), z});
      }
    }
    const auto at = [&](int i, int j) { return base + static_cast<uint32_t>(j * (nx + 1) + i); };
    for (int j = 0; j < nz; ++j) {
      for (int i = 0; i < nx; ++i) {
        // Seen from above (+Y), +Z then +X is counter-clockwise: (i,j) (i,j+1) (i+1,j+1) (i+1,j).
        const uint32_t a = at(i, j), b = at(i, j + 1), c = at(i + 1, j + 1), d = at(i + 1, j);
        mesh_.indices.insert(mesh_.indices.end(), {a, b, c, a, c, d});
      }
    }
  }
  // An axis-aligned box's top and four sides (no bottom).
  void Box(const glm::vec3& lo, const glm::vec3& hi) {
    const float x0 = lo.x, y0 = lo.y, z0 = lo.z, x1 = hi.x, y1 = hi.y, z1 = hi.z;
    Quad({x0, y1, z0}, {x0, y1, z1}, {x1, y1, z1}, {x1, y1, z0});  // top
    Quad({x0, y0, z0}, {x0, y1, z0}, {x1, y1, z0}, {x1, y0, z0});  // -Z side
    Quad({x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}, {x0, y0, z1});  // +Z side
    Quad({x0, y0, z1}, {x0, y1, z1}, {x0, y1, z0}, {x0, y0, z0});  // -X side
    Quad({x1, y0, z0}, {x1, y1, z0}, {x1, y1, z1}, {x1, y0, z1});  // +X side
  }
  level::MeshData Take() {
    level::MeshGroup g;
    g.names = {group_};
    g.first_triangle = 0;
    g.triangle_count = static_cast<uint32_t>(mesh_.indices.size() / 3);
    mesh_.groups = {g};
    return std::move(mesh_);
  }

 private:
  std::string group_;
  level::MeshData mesh_;
};

std::function<float(float, float)> NoiseHeight(const TerrainSpec& s) {
  struct Wave {
    float kx, kz, phase;
  };
  std::vector<Wave> waves;
  for (int i = 0; i < kNoiseWaves; ++i) {
    const float direction = 2.0f * kPi * Hash01(s.seed, static_cast<uint32_t>(2 * i));
    const float phase = 2.0f * kPi * Hash01(s.seed, static_cast<uint32_t>(2 * i + 1));
    // Wavelengths spread over [0.7, 1.4] of the nominal one: no single ridge direction.
    const float lambda =
        s.wavelength_m * (0.7f + 0.7f * Hash01(s.seed + 7u, static_cast<uint32_t>(i)));
    const float k = 2.0f * kPi / lambda;
    waves.push_back({k * std::cos(direction), k * std::sin(direction), phase});
  }
  // The sum of n unit sines peaks near sqrt(n) * 1.5 in practice; scale so the peak is about A.
  const float scale = s.amplitude_m / (1.5f * std::sqrt(static_cast<float>(kNoiseWaves)));
  const glm::vec3 o = s.origin_m;
  return [waves, scale, o](float x, float z) {
    float h = 0.0f;
    for (const Wave& w : waves) h += std::sin(w.kx * (x - o.x) + w.kz * (z - o.z) + w.phase);
    return o.y + std::clamp(scale * h, -1.5f * scale * std::sqrt(float(kNoiseWaves)),
                            1.5f * scale * std::sqrt(float(kNoiseWaves)));
  };
}

std::function<float(float, float)> SlopeHeight(const TerrainSpec& s) {
  const float h = s.heading_deg * kPi / 180.0f;
  const float gradient = std::tan(s.angle_deg * kPi / 180.0f);
  const glm::vec3 o = s.origin_m;
  return [=](float x, float z) {
    return o.y + gradient * ((x - o.x) * std::cos(h) + (z - o.z) * std::sin(h));
  };
}

void AddStairs(const TerrainSpec& s, MeshBuilder* b) {
  const glm::vec3 o = s.origin_m;
  const float half = 0.5f * s.size_m;
  const int steps = std::max(3, static_cast<int>(std::floor(0.5f * s.size_m / s.tread_m)));
  const float flight = static_cast<float>(steps) * s.tread_m;
  const float x_first = o.x - 0.5f * flight;  // the first riser
  // Lower landing.
  b->Quad({o.x - half, o.y, o.z - half}, {o.x - half, o.y, o.z + half}, {x_first, o.y, o.z + half},
          {x_first, o.y, o.z - half});
  for (int k = 0; k < steps; ++k) {
    const float xa = x_first + static_cast<float>(k) * s.tread_m;
    const float xb = k + 1 == steps ? o.x + half : xa + s.tread_m;  // the last is the landing
    const float ya = o.y + static_cast<float>(k) * s.rise_m;
    const float yb = ya + s.rise_m;
    // Riser facing -X, then the tread.
    b->Quad({xa, ya, o.z + half}, {xa, yb, o.z + half}, {xa, yb, o.z - half}, {xa, ya, o.z - half});
    b->Quad({xa, yb, o.z - half}, {xa, yb, o.z + half}, {xb, yb, o.z + half}, {xb, yb, o.z - half});
  }
}

void AddCurbs(const TerrainSpec& s, float spacing_m, MeshBuilder* b) {
  const glm::vec3 o = s.origin_m;
  const float half = 0.5f * s.size_m;
  for (float x = o.x - half + spacing_m; x + kCurbDepth_m < o.x + half; x += spacing_m) {
    b->Box({x, o.y, o.z - half}, {x + kCurbDepth_m, o.y + s.rise_m, o.z + half});
  }
}

TerrainSpec Noise(float amplitude_m, float wavelength_m, uint32_t seed) {
  TerrainSpec t;
  t.kind = TerrainKind::kNoise;
  t.amplitude_m = amplitude_m;
  t.wavelength_m = wavelength_m;
  t.seed = seed;
  t.name = fmt::format("noise_a{:.0f}_w{:g}", amplitude_m * 100.0f, wavelength_m);
  return t;
}

TerrainSpec Slope(float angle_deg, float heading_deg) {
  TerrainSpec t;
  t.kind = TerrainKind::kSlope;
  t.angle_deg = angle_deg;
  t.heading_deg = heading_deg;
  t.name = fmt::format("slope{:.0f}_h{:.0f}", angle_deg, heading_deg);
  return t;
}

TerrainSpec Stairs(float rise_m, float tread_m) {
  TerrainSpec t;
  t.kind = TerrainKind::kStairs;
  t.rise_m = rise_m;
  t.tread_m = tread_m;
  t.name = fmt::format("stairs_r{:.0f}_t{:.0f}", rise_m * 100.0f, tread_m * 100.0f);
  return t;
}

}  // namespace

std::vector<TerrainSpec> SweepTerrains() {
  std::vector<TerrainSpec> out = {
      Noise(0.02f, 0.3f, 11), Noise(0.05f, 0.6f, 12), Noise(0.10f, 1.0f, 13),
      Noise(0.10f, 2.5f, 14), Noise(0.30f, 5.0f, 15), Slope(5.0f, 0.0f),
      Slope(15.0f, 60.0f),    Slope(25.0f, 200.0f),   Slope(35.0f, 300.0f),
      Stairs(0.08f, 0.40f),   Stairs(0.15f, 0.30f),   Stairs(0.22f, 0.22f),
  };
  TerrainSpec curbs;
  curbs.kind = TerrainKind::kCurbs;
  curbs.rise_m = 0.12f;
  curbs.tread_m = 1.7f;
  curbs.name = "curbs_r12";
  out.push_back(curbs);
  TerrainSpec mixed = Noise(0.05f, 1.5f, 21);
  mixed.kind = TerrainKind::kMixed;
  mixed.angle_deg = 8.0f;
  mixed.heading_deg = 135.0f;
  mixed.rise_m = 0.10f;
  mixed.tread_m = 2.3f;
  mixed.origin_m = {4000.0f, 120.0f, -3000.0f};
  mixed.name = "mixed_far_4km";
  out.push_back(mixed);
  TerrainSpec far_noise = Noise(0.15f, 3.0f, 22);
  far_noise.origin_m = {-12000.0f, -40.0f, 9000.0f};
  far_noise.name = "noise_a15_w3_far_15km";
  out.push_back(far_noise);
  return out;
}

core::StatusOr<TerrainSpec> FindTerrain(const std::string& name) {
  std::string names;
  for (const TerrainSpec& t : SweepTerrains()) {
    if (t.name == name) return t;
    names += (names.empty() ? "" : ", ") + t.name;
  }
  return core::NotFound(fmt::format("no generated terrain '{}' (terrains: {})", name, names));
}

level::MeshData MakeTerrainMesh(const TerrainSpec& s) {
  MeshBuilder b(s.name);
  const glm::vec3 o = s.origin_m;
  const float half = 0.5f * s.size_m;
  const float x0 = o.x - half, x1 = o.x + half, z0 = o.z - half, z1 = o.z + half;
  switch (s.kind) {
    case TerrainKind::kNoise:
      b.Heightfield(x0, z0, x1, z1, std::min(0.05f, s.wavelength_m / 6.0f), NoiseHeight(s));
      break;
    case TerrainKind::kSlope:
      b.Heightfield(x0, z0, x1, z1, 0.5f, SlopeHeight(s));
      break;
    case TerrainKind::kStairs:
      AddStairs(s, &b);
      break;
    case TerrainKind::kCurbs:
      b.Heightfield(x0, z0, x1, z1, s.size_m, [&](float, float) { return o.y; });
      AddCurbs(s, s.tread_m, &b);
      break;
    case TerrainKind::kMixed: {
      const auto noise = NoiseHeight(s);
      const auto slope = SlopeHeight(s);
      // Noise over a gentle slope in the level's first half, flat with curbs in the second.
      b.Heightfield(x0, z0, x1, z1, std::min(0.05f, s.wavelength_m / 6.0f), [&](float x, float z) {
        const float ramp = std::clamp((o.x - x) / (0.5f * half), 0.0f, 1.0f);
        return noise(x, z) + ramp * (slope(x, z) - o.y);
      });
      for (float x = o.x + 1.0f; x + kCurbDepth_m < x1; x += s.tread_m) {
        // Curbs stand on the noise: their base sinks under its lowest point.
        b.Box({x, o.y - s.amplitude_m, z0}, {x + kCurbDepth_m, o.y + s.amplitude_m + s.rise_m, z1});
      }
      break;
    }
  }
  return b.Take();
}

}  // namespace footfall::replay
