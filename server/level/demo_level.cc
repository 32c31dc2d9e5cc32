#include "server/level/demo_level.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <initializer_list>
#include <numbers>
#include <string>
#include <unordered_map>
#include <utility>

namespace footfall::level {

namespace {

constexpr float kLanePitchM = 6.0f;    // lane center lines are this far apart along Z, meters
constexpr float kBumpTaperM = 0.6f;    // bumps fade to 0 over this distance from the field edge
constexpr float kPillarSizeM = 0.2f;   // square pillars under the ceiling slabs, meters
constexpr float kFlightRunInM = 2.0f;  // flat ground before every feature, meters

float Radians(float degrees) { return degrees * std::numbers::pi_v<float> / 180.0f; }

// 0 at d = 0, 1 from d = width on, smooth (C1) between.
float SmoothStep(float d, float width) {
  if (d <= 0.0f) return 0.0f;
  if (d >= width) return 1.0f;
  const float t = d / width;
  return t * t * (3.0f - 2.0f * t);
}

DemoLane Lane(std::string_view name, int index) {
  DemoLane lane;
  lane.name = name;
  lane.z_center_m = kLanePitchM * static_cast<float>(index);
  return lane;
}

DemoSlope Slope(std::string_view name, int index, float angle_deg) {
  DemoSlope slope;
  slope.lane = Lane(name, index);
  slope.angle_deg = angle_deg;
  slope.up_begin_x_m = kFlightRunInM;
  slope.up_end_x_m = 6.0f;
  slope.down_begin_x_m = 9.0f;
  slope.down_end_x_m = 13.0f;
  slope.top_y_m = (slope.up_end_x_m - slope.up_begin_x_m) * std::tan(Radians(angle_deg));
  return slope;
}

DemoStairs Stairs(std::string_view name, int index, bool has_ramp) {
  DemoStairs stairs;
  stairs.lane = Lane(name, index);
  stairs.has_ramp = has_ramp;
  stairs.first_riser_x_m = kFlightRunInM;
  const auto n = static_cast<float>(stairs.step_count);
  stairs.landing_begin_x_m = stairs.first_riser_x_m + (n - 1.0f) * stairs.run_m;
  stairs.landing_end_x_m = stairs.landing_begin_x_m + 1.5f;
  stairs.landing_y_m = n * stairs.rise_m;
  stairs.last_riser_x_m = stairs.landing_end_x_m + (n - 1.0f) * stairs.run_m;
  stairs.ramp_up_begin_x_m = stairs.first_riser_x_m - stairs.run_m;
  stairs.ramp_down_end_x_m = stairs.last_riser_x_m + stairs.run_m;
  stairs.ramp_angle_deg =
      std::atan2(stairs.rise_m, stairs.run_m) * 180.0f / std::numbers::pi_v<float>;
  return stairs;
}

DemoLevelLayout MakeLayout() {
  DemoLevelLayout layout;
  layout.flat = Lane("flat", 0);
  layout.slope10 = Slope("slope10", 1, 10.0f);
  layout.slope25 = Slope("slope25", 2, 25.0f);

  layout.bumps.lane = Lane("bumps", 3);
  layout.bumps.field_begin_x_m = kFlightRunInM;
  layout.bumps.field_end_x_m = 14.0f;
  layout.bumps.grid_step_m = 0.075f;
  layout.bumps.max_abs_height_m = 0.115f;  // the sum of the amplitudes in HeightAt

  layout.fake_stairs = Stairs("fake_stairs", 4, /*has_ramp=*/true);
  layout.step_stairs = Stairs("step_stairs", 5, /*has_ramp=*/false);

  layout.gap.lane = Lane("gap", 6);
  layout.gap.gap_begin_x_m = 6.0f;
  layout.gap.gap_end_x_m = 7.2f;
  layout.gap.floor_y_m = -2.0f;

  DemoCeiling& ceiling = layout.ceiling;
  ceiling.lane = Lane("ceiling", 7);
  const float zc = ceiling.lane.z_center_m;
  const float hw = ceiling.lane.half_width_m;
  ceiling.tunnel = {.begin_x_m = 4.0f,
                    .end_x_m = 8.0f,
                    .min_z_m = zc - hw,
                    .max_z_m = zc + hw,
                    .underside_y_m = 1.1f,
                    .top_y_m = 1.3f};
  ceiling.shelf = {.begin_x_m = 10.0f,
                   .end_x_m = 12.0f,
                   .min_z_m = zc,
                   .max_z_m = zc + hw,
                   .underside_y_m = 0.4f,
                   .top_y_m = 0.5f};

  layout.ground_min_x_m = -4.0f;
  layout.ground_max_x_m = 20.0f;
  layout.ground_min_z_m = -4.0f;
  layout.ground_max_z_m = ceiling.lane.z_center_m + 4.0f;
  return layout;
}

// Triangle soup with exact-coordinate vertex sharing (so surfaces built from the same numbers
// are watertight) and one MeshGroup per feature.
class MeshBuilder {
 public:
  void BeginGroup(std::string name, uint32_t layer) {
    MeshGroup group;
    group.names = {std::move(name)};
    group.first_triangle = static_cast<uint32_t>(mesh_.triangle_count());
    group.explicit_layer = static_cast<int32_t>(layer);
    mesh_.groups.push_back(std::move(group));
  }

  uint32_t Vertex(const glm::vec3& p) {
    const Key key{std::bit_cast<uint32_t>(p.x), std::bit_cast<uint32_t>(p.y),
                  std::bit_cast<uint32_t>(p.z)};
    auto [it, inserted] = vertices_.try_emplace(key, static_cast<uint32_t>(mesh_.vertex_count()));
    if (inserted) mesh_.positions.insert(mesh_.positions.end(), {p.x, p.y, p.z});
    return it->second;
  }

  // Zero-area triangles (the corner of a trapezoid that starts at height 0) are dropped.
  void Triangle(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
    const glm::vec3 n = glm::cross(b - a, c - a);
    if (glm::dot(n, n) == 0.0f) return;
    mesh_.indices.insert(mesh_.indices.end(), {Vertex(a), Vertex(b), Vertex(c)});
    ++mesh_.groups.back().triangle_count;
  }

  // a, b, c, d in order around a planar quad.
  void Quad(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c, const glm::vec3& d) {
    Triangle(a, b, c);
    Triangle(a, c, d);
  }

  // The top strip of a profile (x, y) extruded from z0 to z1 and, with `sides`, the vertical
  // faces under it at z0 and z1 down to y = 0. Vertical profile segments become risers.
  void Profile(std::initializer_list<glm::vec2> xy, float z0, float z1, bool sides) {
    Profile(std::vector<glm::vec2>(xy), z0, z1, sides);
  }
  void Profile(const std::vector<glm::vec2>& xy, float z0, float z1, bool sides) {
    for (size_t i = 0; i + 1 < xy.size(); ++i) {
      const glm::vec2 p = xy[i];
      const glm::vec2 q = xy[i + 1];
      Quad({p.x, p.y, z1}, {q.x, q.y, z1}, {q.x, q.y, z0}, {p.x, p.y, z0});
      if (!sides || p.x == q.x) continue;
      for (float z : {z0, z1}) Quad({p.x, 0.0f, z}, {q.x, 0.0f, z}, {q.x, q.y, z}, {p.x, p.y, z});
    }
  }

  // An axis-aligned box; without `bottom` its floor face is left out (it stands on the ground).
  void Box(const glm::vec3& lo, const glm::vec3& hi, bool bottom) {
    const glm::vec3 c[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, lo.y, hi.z},
                            {lo.x, lo.y, hi.z}, {lo.x, hi.y, lo.z}, {hi.x, hi.y, lo.z},
                            {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
    Quad(c[4], c[7], c[6], c[5]);  // top
    if (bottom) Quad(c[0], c[1], c[2], c[3]);
    Quad(c[0], c[4], c[5], c[1]);  // -z
    Quad(c[3], c[2], c[6], c[7]);  // +z
    Quad(c[0], c[3], c[7], c[4]);  // -x
    Quad(c[1], c[5], c[6], c[2]);  // +x
  }

  MeshData Finish() && { return std::move(mesh_); }

 private:
  using Key = std::array<uint32_t, 3>;
  struct KeyHash {
    size_t operator()(const Key& k) const {
      return (size_t{k[0]} * 0x9E3779B97F4A7C15ull) ^ (size_t{k[1]} * 0xC2B2AE3D27D4EB4Full) ^
             (size_t{k[2]} * 0x165667B19E3779F9ull);
    }
  };
  MeshData mesh_;
  std::unordered_map<Key, uint32_t, KeyHash> vertices_;
};

struct Rect {
  float min_x, max_x, min_z, max_z;
  bool Contains(float x, float z) const { return x > min_x && x < max_x && z > min_z && z < max_z; }
};

// The ground plane y = 0 over the layout's extent, with rectangular holes (the bumps field and
// the pit), triangulated on the grid of every rectangle edge so the holes' borders are edges.
void AddGround(MeshBuilder& b, const DemoLevelLayout& layout, const std::vector<Rect>& holes) {
  std::vector<float> xs = {layout.ground_min_x_m, layout.ground_max_x_m};
  std::vector<float> zs = {layout.ground_min_z_m, layout.ground_max_z_m};
  for (const Rect& hole : holes) {
    xs.insert(xs.end(), {hole.min_x, hole.max_x});
    zs.insert(zs.end(), {hole.min_z, hole.max_z});
  }
  for (std::vector<float>* v : {&xs, &zs}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  }
  b.BeginGroup("ground", kGroundLayer);
  for (size_t i = 0; i + 1 < xs.size(); ++i) {
    for (size_t j = 0; j + 1 < zs.size(); ++j) {
      const float cx = 0.5f * (xs[i] + xs[i + 1]);
      const float cz = 0.5f * (zs[j] + zs[j + 1]);
      bool in_hole = false;
      for (const Rect& hole : holes) in_hole = in_hole || hole.Contains(cx, cz);
      if (in_hole) continue;
      b.Quad({xs[i], 0.0f, zs[j]}, {xs[i], 0.0f, zs[j + 1]}, {xs[i + 1], 0.0f, zs[j + 1]},
             {xs[i + 1], 0.0f, zs[j]});
    }
  }
}

void AddSlope(MeshBuilder& b, const DemoSlope& s) {
  b.BeginGroup(std::string(s.lane.name), kGroundLayer);
  const float z0 = s.lane.z_center_m - s.lane.half_width_m;
  const float z1 = s.lane.z_center_m + s.lane.half_width_m;
  b.Profile({{s.up_begin_x_m, 0.0f},
             {s.up_end_x_m, s.top_y_m},
             {s.down_begin_x_m, s.top_y_m},
             {s.down_end_x_m, 0.0f}},
            z0, z1, /*sides=*/true);
}

void AddBumps(MeshBuilder& b, const DemoBumps& bumps) {
  b.BeginGroup(std::string(bumps.lane.name), kGroundLayer);
  const float x0 = bumps.field_begin_x_m;
  const float length = bumps.field_end_x_m - x0;
  const float z0 = bumps.lane.z_center_m - bumps.lane.half_width_m;
  const float width = 2.0f * bumps.lane.half_width_m;
  const int nx = static_cast<int>(std::lround(length / bumps.grid_step_m));
  const int nz = static_cast<int>(std::lround(width / bumps.grid_step_m));
  // x0 + length * i / n: the last column lands exactly on the field edge (the ground hole edge).
  const auto at = [&](int i, int j) {
    const float x = x0 + length * (static_cast<float>(i) / static_cast<float>(nx));
    const float z = z0 + width * (static_cast<float>(j) / static_cast<float>(nz));
    return glm::vec3(x, bumps.HeightAt(x, z), z);
  };
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < nz; ++j) b.Quad(at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
  }
}

// The steps of one flight pair and the landing between them as one profile (x, y), in order.
std::vector<glm::vec2> StepsUp(const DemoStairs& s) {
  std::vector<glm::vec2> xy;
  for (uint32_t i = 0; i < s.step_count; ++i) {
    const float x = s.first_riser_x_m + static_cast<float>(i) * s.run_m;
    xy.push_back({x, static_cast<float>(i) * s.rise_m});
    xy.push_back({x, static_cast<float>(i + 1) * s.rise_m});
  }
  xy.back().x = s.landing_begin_x_m;  // the same number the landing uses: no crack
  xy[xy.size() - 2].x = s.landing_begin_x_m;
  return xy;
}

std::vector<glm::vec2> StepsDown(const DemoStairs& s) {
  std::vector<glm::vec2> xy;
  for (uint32_t j = 0; j < s.step_count; ++j) {
    const float x = s.landing_end_x_m + static_cast<float>(j) * s.run_m;
    xy.push_back({x, static_cast<float>(s.step_count - j) * s.rise_m});
    xy.push_back({x, static_cast<float>(s.step_count - j - 1) * s.rise_m});
  }
  xy.front().y = s.landing_y_m;
  return xy;
}

void AddStairs(MeshBuilder& b, const DemoStairs& s) {
  const float z0 = s.lane.z_center_m - s.lane.half_width_m;
  const float z1 = s.lane.z_center_m + s.lane.half_width_m;
  const std::string name(s.lane.name);
  const uint32_t steps_layer = s.has_ramp ? kStepsLayer : kGroundLayer;
  b.BeginGroup(s.has_ramp ? name + "_steps" : name, steps_layer);
  b.Profile(StepsUp(s), z0, z1, /*sides=*/true);
  b.Profile(StepsDown(s), z0, z1, /*sides=*/true);
  if (s.has_ramp) b.BeginGroup(name + "_landing", kGroundLayer);
  b.Profile({{s.landing_begin_x_m, s.landing_y_m}, {s.landing_end_x_m, s.landing_y_m}}, z0, z1,
            /*sides=*/true);
  if (!s.has_ramp) return;
  // The ramp touches every nosing: the line through (riser x, top of that riser).
  b.BeginGroup(name + "_ramp", kRampLayer);
  b.Profile({{s.ramp_up_begin_x_m, 0.0f}, {s.landing_begin_x_m, s.landing_y_m}}, z0, z1,
            /*sides=*/false);
  b.Profile({{s.landing_end_x_m, s.landing_y_m}, {s.ramp_down_end_x_m, 0.0f}}, z0, z1,
            /*sides=*/false);
}

void AddGap(MeshBuilder& b, const DemoGap& g) {
  b.BeginGroup(std::string(g.lane.name), kGroundLayer);
  const float x0 = g.gap_begin_x_m, x1 = g.gap_end_x_m, y = g.floor_y_m;
  const float z0 = g.lane.z_center_m - g.lane.half_width_m;
  const float z1 = g.lane.z_center_m + g.lane.half_width_m;
  b.Quad({x0, y, z0}, {x0, y, z1}, {x1, y, z1}, {x1, y, z0});        // floor
  b.Quad({x0, 0.0f, z0}, {x0, y, z0}, {x1, y, z0}, {x1, 0.0f, z0});  // -z wall
  b.Quad({x0, 0.0f, z1}, {x1, 0.0f, z1}, {x1, y, z1}, {x0, y, z1});  // +z wall
  b.Quad({x0, 0.0f, z0}, {x0, 0.0f, z1}, {x0, y, z1}, {x0, y, z0});  // -x wall
  b.Quad({x1, 0.0f, z0}, {x1, y, z0}, {x1, y, z1}, {x1, 0.0f, z1});  // +x wall
}

void AddCeiling(MeshBuilder& b, const DemoCeiling& c) {
  b.BeginGroup("ceiling_tunnel", kCeilingLayer);
  const DemoSlab& t = c.tunnel;
  b.Box({t.begin_x_m, t.underside_y_m, t.min_z_m}, {t.end_x_m, t.top_y_m, t.max_z_m}, true);
  b.BeginGroup("ceiling_shelf", kCeilingLayer);
  const DemoSlab& s = c.shelf;
  b.Box({s.begin_x_m, s.underside_y_m, s.min_z_m}, {s.end_x_m, s.top_y_m, s.max_z_m}, true);

  // Pillars at the tunnel's four corners and under the shelf's outer (+Z) edge: all at the lane
  // edges, away from the walking line.
  b.BeginGroup("ceiling_pillars", kGroundLayer);
  const float p = kPillarSizeM;
  for (float x : {t.begin_x_m, t.end_x_m - p}) {
    for (float z : {t.min_z_m, t.max_z_m - p}) {
      b.Box({x, 0.0f, z}, {x + p, t.underside_y_m, z + p}, false);
    }
  }
  for (float x : {s.begin_x_m, s.end_x_m - p}) {
    b.Box({x, 0.0f, s.max_z_m - p}, {x + p, s.underside_y_m, s.max_z_m}, false);
  }
}

}  // namespace

float DemoSlope::HeightAt(float x_m) const {
  const float slope = std::tan(Radians(angle_deg));
  if (x_m <= up_begin_x_m || x_m >= down_end_x_m) return 0.0f;
  if (x_m < up_end_x_m) return (x_m - up_begin_x_m) * slope;
  if (x_m <= down_begin_x_m) return top_y_m;
  return (down_end_x_m - x_m) * slope;
}

float DemoBumps::HeightAt(float x_m, float z_m) const {
  const float u = x_m - field_begin_x_m;  // along the lane, meters
  const float v = z_m - lane.z_center_m;  // across it, meters
  const float length = field_end_x_m - field_begin_x_m;
  if (u <= 0.0f || u >= length || std::abs(v) >= lane.half_width_m) return 0.0f;
  const float taper = SmoothStep(std::min(u, length - u), kBumpTaperM) *
                      SmoothStep(lane.half_width_m - std::abs(v), kBumpTaperM);
  constexpr float k2pi = 2.0f * std::numbers::pi_v<float>;
  // Long gentle swells everywhere; shorter, sharper ripples that grow towards +X, so the
  // curvature varies along the walk (0.5x at the start, 1x at the end).
  const float rough = 0.5f + 0.5f * u / length;
  const float swell = 0.06f * std::cos(k2pi * u / 1.6f) * std::cos(k2pi * v / 1.2f);
  const float ripple = 0.035f * std::cos(k2pi * (0.6f * u + 0.8f * v) / 0.8f + 0.7f) +
                       0.02f * std::cos(k2pi * (u - 0.5f * v) / 0.45f + 1.9f);
  return taper * (swell + rough * ripple);
}

float DemoStairs::TreadHeightAt(float x_m) const {
  const auto n = static_cast<float>(step_count);
  if (x_m < first_riser_x_m || x_m > last_riser_x_m) return 0.0f;
  if (x_m < landing_begin_x_m) {
    const float i = std::floor((x_m - first_riser_x_m) / run_m);
    return (std::min(i, n - 1.0f) + 1.0f) * rise_m;
  }
  if (x_m <= landing_end_x_m) return landing_y_m;
  const float j = std::ceil((x_m - landing_end_x_m) / run_m) - 1.0f;
  return (n - 1.0f - std::max(j, 0.0f)) * rise_m;
}

float DemoStairs::RampHeightAt(float x_m) const {
  if (!has_ramp) return 0.0f;
  const float slope = rise_m / run_m;
  if (x_m > ramp_up_begin_x_m && x_m <= landing_begin_x_m) {
    return (x_m - ramp_up_begin_x_m) * slope;
  }
  if (x_m >= landing_end_x_m && x_m < ramp_down_end_x_m) return (ramp_down_end_x_m - x_m) * slope;
  return 0.0f;
}

std::vector<DemoLane> DemoLevelLayout::lanes() const {
  return {flat,     slope10.lane, slope25.lane, bumps.lane, fake_stairs.lane, step_stairs.lane,
          gap.lane, ceiling.lane};
}

const DemoLevelLayout& DemoLayout() {
  static const DemoLevelLayout layout = MakeLayout();
  return layout;
}

MeshData BuildDemoLevel() {
  const DemoLevelLayout& layout = DemoLayout();
  const auto footprint = [](const DemoLane& lane, float min_x, float max_x) {
    return Rect{min_x, max_x, lane.z_center_m - lane.half_width_m,
                lane.z_center_m + lane.half_width_m};
  };
  MeshBuilder b;
  AddGround(b, layout,
            {footprint(layout.bumps.lane, layout.bumps.field_begin_x_m, layout.bumps.field_end_x_m),
             footprint(layout.gap.lane, layout.gap.gap_begin_x_m, layout.gap.gap_end_x_m)});
  AddSlope(b, layout.slope10);
  AddSlope(b, layout.slope25);
  AddBumps(b, layout.bumps);
  AddStairs(b, layout.fake_stairs);
  AddStairs(b, layout.step_stairs);
  AddGap(b, layout.gap);
  AddCeiling(b, layout.ceiling);
  return std::move(b).Finish();
}

}  // namespace footfall::level
