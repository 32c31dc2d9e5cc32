#include "server/tools/svg_render.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <map>
#include <numbers>
#include <optional>
#include <span>
#include <string_view>
#include <tuple>

namespace footfall::tools {

namespace {

using core::GroundHit;
using core::GroundRay;
using level::kCeilingLayer;
using level::kGroundLayer;
using level::kRampLayer;
using level::kStepsLayer;

constexpr uint32_t kRampMask = 1u << kRampLayer;
constexpr uint32_t kCeilingMask = 1u << kCeilingLayer;
constexpr uint32_t kFloorMask = ~(kRampMask | kCeilingMask);  // what feet and bodies stand on

// Design-space scales (the SVG's viewBox units are pixels at width_px = the design width).
constexpr float kMaxTopPxPerM = 22.0f;
constexpr float kMaxProfilePxPerM = 44.0f;
constexpr float kMargin = 20.0f;
constexpr float kHeader = 64.0f;
constexpr float kColumnGap = 36.0f;
constexpr float kTopMaxWidthPx = 560.0f, kTopMaxHeightPx = 1100.0f;
constexpr float kProfileMaxWidthPx = 720.0f;
constexpr const char* kFont = "DejaVu Sans, Helvetica, Arial, sans-serif";

struct Rgb {
  float r = 0, g = 0, b = 0;
};

Rgb Scale(Rgb c, float k) { return {c.r * k, c.g * k, c.b * k}; }

// #rrggbb, each channel rounded to a multiple of 4 so that nearly equal cells merge.
std::string Hex(Rgb c) {
  const auto q = [](float v) {
    const int i = static_cast<int>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f / 4.0f)) * 4;
    return std::min(i, 255);
  };
  char text[8];
  std::snprintf(text, sizeof(text), "#%02x%02x%02x", q(c.r), q(c.g), q(c.b));
  return text;
}

Rgb LayerColor(uint32_t layer) {
  switch (layer) {
    case kGroundLayer:
      return {0.60f, 0.70f, 0.52f};  // sage
    case kStepsLayer:
      return {0.88f, 0.62f, 0.34f};  // sandstone
    case kRampLayer:
      return {0.20f, 0.47f, 0.86f};  // blue
    case kCeilingLayer:
      return {0.66f, 0.28f, 0.74f};  // purple
    default: {
      // A hue of its own per layer, at the ground's saturation and value.
      const float h = std::fmod(static_cast<float>(layer) * 47.0f, 360.0f) / 60.0f;
      const float x = 1.0f - std::abs(std::fmod(h, 2.0f) - 1.0f);
      const float v = 0.72f, s = 0.40f, c = v * s, m = v - c;
      const int sector = static_cast<int>(h);
      const float rgb[6][3] = {{c, x, 0}, {x, c, 0}, {0, c, x}, {0, x, c}, {x, 0, c}, {c, 0, x}};
      return {rgb[sector][0] + m, rgb[sector][1] + m, rgb[sector][2] + m};
    }
  }
}

std::string Num(float v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", static_cast<double>(v));
  std::string s = text;
  if (s.size() > 2 && s.substr(s.size() - 2) == ".0") s.resize(s.size() - 2);
  if (s == "-0") s = "0";
  return s;
}

std::string Escape(std::string_view text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string Text(float x, float y, std::string_view text, float size, std::string_view extra = "") {
  return "<text x=\"" + Num(x) + "\" y=\"" + Num(y) + "\" font-size=\"" + Num(size) + "\"" +
         (extra.empty() ? "" : " " + std::string(extra)) + ">" + Escape(text) + "</text>\n";
}

GroundRay Vertical(float x, float y, float z, float dir_y, float length_m, uint32_t mask) {
  GroundRay ray;
  ray.origin = {x, y, z};
  ray.direction = {0.0f, dir_y, 0.0f};
  ray.max_distance_m = length_m;
  ray.layer_mask = mask;
  return ray;
}

// Rectangles of equal color in a grid of color ids (-1: nothing), merged along rows and then
// down columns, as one SVG path per color in grid units.
std::string MergedRects(const std::vector<int>& ids, int width, int height,
                        const std::vector<std::string>& colors, std::string_view attributes) {
  struct Rect {
    int x, y, w, h;
  };
  std::vector<std::vector<Rect>> by_color(colors.size());
  std::map<std::tuple<int, int, int>, size_t> open;  // (x0, x1, color) -> rect in by_color
  for (int j = 0; j < height; ++j) {
    std::map<std::tuple<int, int, int>, size_t> next;
    for (int i = 0; i < width;) {
      const int id = ids[static_cast<size_t>(j * width + i)];
      int end = i + 1;
      while (end < width && ids[static_cast<size_t>(j * width + end)] == id) ++end;
      if (id >= 0) {
        const auto key = std::make_tuple(i, end, id);
        auto it = open.find(key);
        if (it != open.end()) {
          ++by_color[static_cast<size_t>(id)][it->second].h;
          next.emplace(key, it->second);
        } else {
          by_color[static_cast<size_t>(id)].push_back({i, j, end - i, 1});
          next.emplace(key, by_color[static_cast<size_t>(id)].size() - 1);
        }
      }
      i = end;
    }
    open.swap(next);
  }
  std::string svg;
  for (size_t c = 0; c < colors.size(); ++c) {
    if (by_color[c].empty()) continue;
    svg += "<path fill=\"" + colors[c] + "\" " + std::string(attributes) + " d=\"";
    for (const Rect& r : by_color[c]) {
      svg += "M" + std::to_string(r.x) + " " + std::to_string(r.y) + "h" + std::to_string(r.w) +
             "v" + std::to_string(r.h) + "h-" + std::to_string(r.w) + "z";
    }
    svg += "\"/>\n";
  }
  return svg;
}

// Ramer-Douglas-Peucker: drops points within `epsilon` (pixels) of the simplified line.
void Simplify(const std::vector<glm::vec2>& points, size_t first, size_t last, float epsilon,
              std::vector<bool>& keep) {
  if (last <= first + 1) return;
  const glm::vec2 a = points[first];
  const glm::vec2 ab = points[last] - a;
  const float length = glm::length(ab);
  float worst = -1.0f;
  size_t worst_index = first;
  for (size_t i = first + 1; i < last; ++i) {
    const glm::vec2 ap = points[i] - a;
    const float d = length > 0.0f ? std::abs(ab.x * ap.y - ab.y * ap.x) / length : glm::length(ap);
    if (d > worst) {
      worst = d;
      worst_index = i;
    }
  }
  if (worst <= epsilon) return;
  keep[worst_index] = true;
  Simplify(points, first, worst_index, epsilon, keep);
  Simplify(points, worst_index, last, epsilon, keep);
}

std::string PointList(const std::vector<glm::vec2>& points) {
  std::vector<bool> keep(points.size(), false);
  if (points.empty()) return "";
  keep.front() = keep.back() = true;
  Simplify(points, 0, points.size() - 1, 0.3f, keep);
  std::string out;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!keep[i]) continue;
    out += Num(points[i].x) + "," + Num(points[i].y) + " ";
  }
  if (!out.empty()) out.pop_back();
  return out;
}

struct TopView {
  float min_x, min_z, max_x, max_z;  // world, meters
  float px_per_m;
  float left, top;  // design pixels
  float PxX(float x) const { return left + (x - min_x) * px_per_m; }
  float PxY(float z) const { return top + (z - min_z) * px_per_m; }
  float width() const { return (max_x - min_x) * px_per_m; }
  float height() const { return (max_z - min_z) * px_per_m; }
};

// Cells: the requested size, coarser when the level is large (at most ~300 x 550 cells).
float TopCellM(const RenderOptions& options, const TopView& view) {
  return std::max(
      {options.top_cell_m, (view.max_x - view.min_x) / 300.0f, (view.max_z - view.min_z) / 550.0f});
}

std::string RenderTopView(const level::Level& level, const TopView& view, float cell) {
  const level::LevelInfo& info = level.info();
  const float extent_x = view.max_x - view.min_x;
  const float extent_z = view.max_z - view.min_z;
  const int nx = std::max(1, static_cast<int>(std::ceil(extent_x / cell)));
  const int nz = std::max(1, static_cast<int>(std::ceil(extent_z / cell)));
  const float start_y = info.bounds_max.y + 1.0f;
  const float length_m = info.bounds_max.y - info.bounds_min.y + 2.0f;
  const float height_range = std::max(info.bounds_max.y - info.bounds_min.y, 1e-3f);
  const glm::vec3 light = glm::normalize(glm::vec3(-1.0f, 1.6f, -1.0f));  // from -X -Z, high
  const float flat_lambert = light.y;

  std::vector<std::string> palette;
  std::map<std::string, int> palette_index;
  const auto color_id = [&](const std::string& hex) {
    auto [it, inserted] = palette_index.try_emplace(hex, static_cast<int>(palette.size()));
    if (inserted) palette.push_back(hex);
    return it->second;
  };
  const int void_id = color_id("#33353d");

  std::vector<GroundHit> floor(static_cast<size_t>(nx * nz));
  std::vector<int> ramp_ids(floor.size(), -1);
  std::vector<int> ceiling_ids(floor.size(), -1);
  std::vector<GroundRay> rays(static_cast<size_t>(nx));
  std::vector<GroundHit> hits(rays.size());
  for (int j = 0; j < nz; ++j) {
    const float z = view.min_z + (static_cast<float>(j) + 0.5f) * cell;
    for (uint32_t mask : {kFloorMask, kRampMask, kCeilingMask}) {
      for (int i = 0; i < nx; ++i) {
        const float x = view.min_x + (static_cast<float>(i) + 0.5f) * cell;
        rays[static_cast<size_t>(i)] = Vertical(x, start_y, z, -1.0f, length_m, mask);
      }
      const size_t row = static_cast<size_t>(j * nx);
      if (mask == kFloorMask) {
        level.CastRays(rays, std::span(floor).subspan(row, static_cast<size_t>(nx)));
        continue;
      }
      level.CastRays(rays, hits);
      for (size_t i = 0; i < static_cast<size_t>(nx); ++i) {
        if (hits[i].hit) (mask == kRampMask ? ramp_ids : ceiling_ids)[row + i] = 0;
      }
    }
  }
  // Colors: layer color x hillshade x height tint, darkened along height steps (risers, walls)
  // so that edges read from above.
  std::vector<int> floor_ids(floor.size(), void_id);
  const auto height_at = [&](int i, int j) {
    const GroundHit& h = floor[static_cast<size_t>(j * nx + i)];
    return h.hit ? h.point.y : info.bounds_min.y - 10.0f;
  };
  for (int j = 0; j < nz; ++j) {
    for (int i = 0; i < nx; ++i) {
      const GroundHit& hit = floor[static_cast<size_t>(j * nx + i)];
      if (!hit.hit) continue;
      const float lambert = std::max(0.0f, glm::dot(hit.normal, light));
      float shade = std::clamp(0.35f + 0.65f * lambert / flat_lambert, 0.3f, 1.25f);
      const float t = (hit.point.y - info.bounds_min.y) / height_range;
      shade *= 0.80f + 0.36f * t;
      const float y = hit.point.y;
      const bool edge = (i > 0 && height_at(i - 1, j) - y > 0.08f) ||
                        (j > 0 && height_at(i, j - 1) - y > 0.08f) ||
                        (i + 1 < nx && height_at(i + 1, j) - y > 0.08f) ||
                        (j + 1 < nz && height_at(i, j + 1) - y > 0.08f);
      if (edge) shade *= 0.72f;  // the foot of a step: a drop-shadow line
      floor_ids[static_cast<size_t>(j * nx + i)] =
          color_id(Hex(Scale(LayerColor(hit.layer), shade)));
    }
  }
  std::string svg = "<g transform=\"translate(" + Num(view.left) + " " + Num(view.top) +
                    ") scale(" + std::to_string(view.px_per_m * cell) +
                    ")\" shape-rendering=\"crispEdges\">\n";
  svg += MergedRects(floor_ids, nx, nz, palette, "");
  // The ramp as blue hatching, so the steps under it stay visible (6 px stripes).
  const float hatch = 6.0f / (view.px_per_m * cell);
  svg += "<defs><pattern id=\"ramp-hatch\" patternUnits=\"userSpaceOnUse\" width=\"" +
         std::to_string(hatch) + "\" height=\"" + std::to_string(hatch) +
         "\" patternTransform=\"rotate(45)\"><rect width=\"" + std::to_string(hatch) +
         "\" height=\"" + std::to_string(hatch) + "\" fill=\"" + Hex(LayerColor(kRampLayer)) +
         "\" fill-opacity=\"0.15\"/><rect width=\"" + std::to_string(hatch * 0.35f) +
         "\" height=\"" + std::to_string(hatch) + "\" fill=\"" + Hex(LayerColor(kRampLayer)) +
         "\" fill-opacity=\"0.85\"/></pattern></defs>\n";
  svg += MergedRects(ramp_ids, nx, nz, {"url(#ramp-hatch)"}, "");
  svg += MergedRects(ceiling_ids, nx, nz, {Hex(LayerColor(kCeilingLayer))}, "fill-opacity=\"0.6\"");
  svg += "</g>\n";
  svg += "<rect x=\"" + Num(view.left) + "\" y=\"" + Num(view.top) + "\" width=\"" +
         Num(view.width()) + "\" height=\"" + Num(view.height()) +
         "\" fill=\"none\" stroke=\"#555\"/>\n";
  return svg;
}

std::string RenderTopLabels(const RenderOptions& options, const TopView& view) {
  std::string svg;
  for (const TopLabel& label : options.labels) {
    if (label.arrow_end_x_m > label.arrow_begin_x_m) {
      svg += "<line x1=\"" + Num(view.PxX(label.arrow_begin_x_m)) + "\" y1=\"" +
             Num(view.PxY(label.z_m)) + "\" x2=\"" + Num(view.PxX(label.arrow_end_x_m)) +
             "\" y2=\"" + Num(view.PxY(label.z_m)) +
             "\" stroke=\"#fff\" stroke-width=\"1.2\" stroke-dasharray=\"5 4\" "
             "marker-end=\"url(#arrow)\" opacity=\"0.9\"/>\n";
    }
    const float size = label.small ? 10.0f : 12.5f;
    svg += Text(view.PxX(label.x_m), view.PxY(label.z_m) - (label.small ? 0.0f : 4.0f), label.text,
                size, std::string("class=\"halo\"") + (label.small ? "" : " font-weight=\"bold\""));
  }
  // Scale bar (5 m) and axes, bottom left.
  const float x0 = view.left + 10.0f;
  const float y0 = view.top + view.height() - 14.0f;
  const float five_m = 5.0f * view.px_per_m;
  svg += "<rect x=\"" + Num(x0) + "\" y=\"" + Num(y0) + "\" width=\"" + Num(five_m) +
         "\" height=\"5\" fill=\"#fff\" stroke=\"#222\" stroke-width=\"0.8\"/>\n";
  svg += Text(x0, y0 - 4.0f, "5 m", 10.0f, "class=\"halo\"");
  const float ax = view.left + view.width() - 62.0f;
  const float ay = view.top + view.height() - 48.0f;
  svg +=
      "<g stroke=\"#fff\" stroke-width=\"1.5\" marker-end=\"url(#arrow)\">"
      "<line x1=\"" +
      Num(ax) + "\" y1=\"" + Num(ay) + "\" x2=\"" + Num(ax + 30) + "\" y2=\"" + Num(ay) +
      "\"/><line x1=\"" + Num(ax) + "\" y1=\"" + Num(ay) + "\" x2=\"" + Num(ax) + "\" y2=\"" +
      Num(ay + 30) + "\"/></g>\n";
  svg += Text(ax + 34.0f, ay + 4.0f, "+X", 10.0f, "class=\"halo\"");
  svg += Text(ax - 6.0f, ay + 44.0f, "+Z", 10.0f, "class=\"halo\"");
  return svg;
}

struct Section {
  std::vector<float> x;
  std::vector<std::optional<GroundHit>> floor, ramp, ceiling_top, ceiling_under;
};

Section SampleSection(const level::Level& level, const ProfileSection& section, float step_m) {
  const level::LevelInfo& info = level.info();
  Section s;
  const int n = std::max(
      2, static_cast<int>(std::lround((section.end_x_m - section.begin_x_m) / step_m)) + 1);
  const float start_y = info.bounds_max.y + 1.0f;
  const float below_y = info.bounds_min.y - 1.0f;
  const float length_m = info.bounds_max.y - info.bounds_min.y + 2.0f;
  std::vector<GroundRay> rays;
  for (int i = 0; i < n; ++i) {
    const float x = section.begin_x_m + (section.end_x_m - section.begin_x_m) *
                                            static_cast<float>(i) / static_cast<float>(n - 1);
    s.x.push_back(x);
    rays.push_back(Vertical(x, start_y, section.z_m, -1.0f, length_m, kFloorMask));
    rays.push_back(Vertical(x, start_y, section.z_m, -1.0f, length_m, kRampMask));
    rays.push_back(Vertical(x, start_y, section.z_m, -1.0f, length_m, kCeilingMask));
    rays.push_back(Vertical(x, below_y, section.z_m, 1.0f, length_m, kCeilingMask));
  }
  std::vector<GroundHit> hits(rays.size());
  level.CastRays(rays, hits);
  const auto get = [&](size_t k) {
    return hits[k].hit ? std::optional<GroundHit>(hits[k]) : std::nullopt;
  };
  for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
    s.floor.push_back(get(4 * i));
    s.ramp.push_back(get(4 * i + 1));
    s.ceiling_top.push_back(get(4 * i + 2));
    s.ceiling_under.push_back(get(4 * i + 3));
  }
  return s;
}

// Draws one section into the box starting at (left, top); returns its height in pixels.
float RenderSection(const level::Level& level, const RenderOptions& options,
                    const ProfileSection& section, float left, float top, float px_per_m,
                    std::string& svg) {
  const Section s = SampleSection(level, section, options.profile_step_m);
  float lo = 0.0f, hi = 0.5f;
  for (size_t i = 0; i < s.x.size(); ++i) {
    for (const auto* h : {&s.floor[i], &s.ramp[i], &s.ceiling_top[i]}) {
      if (*h) {
        lo = std::min(lo, (*h)->point.y);
        hi = std::max(hi, (*h)->point.y);
      }
    }
  }
  lo = std::floor(lo * 2.0f) / 2.0f - 0.25f;
  hi = std::ceil(hi * 2.0f) / 2.0f + 0.1f;
  const float title_h = 34.0f;
  const float plot_top = top + title_h;
  const float plot_h = (hi - lo) * px_per_m;
  const float plot_w = (section.end_x_m - section.begin_x_m) * px_per_m;
  const auto px = [&](float x) { return left + (x - section.begin_x_m) * px_per_m; };
  const auto py = [&](float y) { return plot_top + (hi - y) * px_per_m; };

  svg += Text(left, top + 14.0f, section.title, 13.0f, "font-weight=\"bold\"");
  svg += Text(left, top + 28.0f, section.note, 10.5f, "fill=\"#444\"");
  svg += "<rect x=\"" + Num(left) + "\" y=\"" + Num(plot_top) + "\" width=\"" + Num(plot_w) +
         "\" height=\"" + Num(plot_h) + "\" fill=\"#f5f6f8\" stroke=\"#bbb\"/>\n";
  // Height grid every 1, 2 or 5 m (by the section's height range), labelled on the right edge.
  const float grid_m = hi - lo <= 5.0f ? 1.0f : (hi - lo <= 12.0f ? 2.0f : 5.0f);
  for (float y = std::ceil(lo / grid_m) * grid_m; y <= hi; y += grid_m) {
    svg += "<line x1=\"" + Num(left) + "\" x2=\"" + Num(left + plot_w) + "\" y1=\"" + Num(py(y)) +
           "\" y2=\"" + Num(py(y)) + "\" stroke=\"#c8ccd4\" stroke-width=\"0.7\"" +
           (y == 0.0f ? "" : " stroke-dasharray=\"3 3\"") + "/>\n";
    svg += Text(left + plot_w + 4.0f, py(y) + 3.5f, Num(y) + " m", 9.0f, "fill=\"#666\"");
  }
  for (float x = std::ceil(section.begin_x_m / 2.0f) * 2.0f; x <= section.end_x_m; x += 2.0f) {
    svg += "<line x1=\"" + Num(px(x)) + "\" x2=\"" + Num(px(x)) + "\" y1=\"" +
           Num(plot_top + plot_h) + "\" y2=\"" + Num(plot_top + plot_h - 4.0f) +
           "\" stroke=\"#888\"/>\n";
  }

  // Runs of consecutive samples with a hit, as (first, last) index pairs.
  const auto runs = [&](const std::vector<std::optional<GroundHit>>& v) {
    std::vector<std::pair<size_t, size_t>> out;
    for (size_t i = 0; i < v.size();) {
      if (!v[i]) {
        ++i;
        continue;
      }
      size_t j = i;
      while (j + 1 < v.size() && v[j + 1]) ++j;
      out.push_back({i, j});
      i = j + 1;
    }
    return out;
  };
  const float base = plot_top + plot_h;
  // Solid under the floor line, then the line colored by layer.
  for (auto [a, b] : runs(s.floor)) {
    std::vector<glm::vec2> pts = {{px(s.x[a]), base}};
    for (size_t i = a; i <= b; ++i) pts.push_back({px(s.x[i]), py(s.floor[i]->point.y)});
    pts.push_back({px(s.x[b]), base});
    svg += "<polygon points=\"" + PointList(pts) + "\" fill=\"#d9cfbc\"/>\n";
    for (size_t i = a; i <= b;) {
      const uint32_t layer = s.floor[i]->layer;
      size_t j = i;
      while (j + 1 <= b && s.floor[j + 1]->layer == layer) ++j;
      std::vector<glm::vec2> line;
      for (size_t k = i; k <= std::min(j + 1, b); ++k) {
        line.push_back({px(s.x[k]), py(s.floor[k]->point.y)});
      }
      svg += "<polyline points=\"" + PointList(line) + "\" fill=\"none\" stroke=\"" +
             Hex(Scale(LayerColor(layer), 0.7f)) + "\" stroke-width=\"2.2\"/>\n";
      i = j + 1;
    }
  }
  for (auto [a, b] : runs(s.ramp)) {
    std::vector<glm::vec2> line;
    for (size_t i = a; i <= b; ++i) line.push_back({px(s.x[i]), py(s.ramp[i]->point.y)});
    svg += "<polyline points=\"" + PointList(line) + "\" fill=\"none\" stroke=\"" +
           Hex(LayerColor(kRampLayer)) + "\" stroke-width=\"2\" stroke-dasharray=\"6 3\"/>\n";
  }
  for (auto [a, b] : runs(s.ceiling_top)) {
    std::vector<glm::vec2> outline;
    for (size_t i = a; i <= b; ++i) outline.push_back({px(s.x[i]), py(s.ceiling_top[i]->point.y)});
    for (size_t i = b + 1; i-- > a;) {
      const float y = s.ceiling_under[i] ? s.ceiling_under[i]->point.y : s.ceiling_top[i]->point.y;
      outline.push_back({px(s.x[i]), py(y)});
    }
    svg += "<polygon points=\"" + PointList(outline) + "\" fill=\"" +
           Hex(LayerColor(kCeilingLayer)) + "\" fill-opacity=\"0.8\"/>\n";
  }
  return title_h + plot_h + 16.0f;
}

std::string RenderLegend(float left, float top, float cell_m) {
  struct Entry {
    Rgb color;
    float opacity;
    const char* text;
  };
  const Entry entries[] = {
      {LayerColor(kGroundLayer), 1.0f, "layer 0 ground: feet and body"},
      {LayerColor(kStepsLayer), 1.0f, "layer 1 steps: feet only (fake stairs)"},
      {LayerColor(kRampLayer), 0.6f, "layer 2 ramp: body only, over the steps (hatched)"},
      {LayerColor(kCeilingLayer), 0.6f, "layer 3 ceiling slabs"},
      {{0.2f, 0.21f, 0.24f}, 1.0f, "no ground (ray miss)"},
  };
  std::string svg = Text(left, top + 12.0f, "Legend", 13.0f, "font-weight=\"bold\"");
  float y = top + 22.0f;
  for (const Entry& e : entries) {
    svg += "<rect x=\"" + Num(left) + "\" y=\"" + Num(y) + "\" width=\"18\" height=\"12\" fill=\"" +
           Hex(e.color) + "\" fill-opacity=\"" + Num(e.opacity) + "\" stroke=\"#666\"/>\n";
    svg += Text(left + 26.0f, y + 10.0f, e.text, 11.0f);
    y += 18.0f;
  }
  svg += Text(left, y + 12.0f,
              "Top view: hillshade (light from -X -Z) and height tint, one ray per " +
                  Num(cell_m * 100.0f) + " cm cell.",
              10.5f, "fill=\"#444\"");
  svg += Text(left, y + 27.0f,
              "Sections: floor (solid, colored by layer), ramp (dashed), ceiling (purple); "
              "true scale.",
              10.5f, "fill=\"#444\"");
  return svg;
}

}  // namespace

RenderOptions DemoRenderOptions(const level::DemoLevelLayout& layout) {
  RenderOptions options;
  options.title = "footfall demo level";
  char note[200];
  const auto lane_section = [&](const level::DemoLane& lane, const std::string& text,
                                float dz = 0.0f) {
    ProfileSection section;
    section.title = std::string(lane.name) + "   (z = " + Num(lane.z_center_m + dz) + " m)";
    section.note = text;
    section.z_m = lane.z_center_m + dz;
    section.begin_x_m = lane.begin_x_m;
    section.end_x_m = lane.end_x_m;
    options.sections.push_back(section);
    TopLabel label;
    label.text = std::string(lane.name);
    label.x_m = layout.ground_min_x_m + 0.2f;
    label.z_m = lane.z_center_m + 0.2f;
    label.arrow_begin_x_m = lane.begin_x_m;
    label.arrow_end_x_m = lane.end_x_m;
    options.labels.push_back(label);
  };
  const auto feature_label = [&](const level::DemoLane& lane, float x, const std::string& text) {
    TopLabel label;
    label.text = text;
    label.x_m = x;
    label.z_m = lane.z_center_m - lane.half_width_m - 0.25f;
    label.small = true;
    options.labels.push_back(label);
  };
  lane_section(layout.flat, "flat ground y = 0, x 0..16 m: the reference walk");
  for (const level::DemoSlope* s : {&layout.slope10, &layout.slope25}) {
    std::snprintf(note, sizeof(note),
                  "%.0f\u00b0 up x %.0f..%.0f, plateau %.2f m to x %.0f, down to x %.0f",
                  static_cast<double>(s->angle_deg), static_cast<double>(s->up_begin_x_m),
                  static_cast<double>(s->up_end_x_m), static_cast<double>(s->top_y_m),
                  static_cast<double>(s->down_begin_x_m), static_cast<double>(s->down_end_x_m));
    lane_section(s->lane, note);
    feature_label(s->lane, s->up_begin_x_m,
                  Num(s->angle_deg) + "\u00b0 slope, top " + Num(s->top_y_m * 100.0f) + " cm");
  }
  const level::DemoBumps& b = layout.bumps;
  std::snprintf(note, sizeof(note),
                "smooth bumps x %.0f..%.0f, |h| <= %.3f m, %.1f cm grid, rougher towards +X",
                static_cast<double>(b.field_begin_x_m), static_cast<double>(b.field_end_x_m),
                static_cast<double>(b.max_abs_height_m), static_cast<double>(b.grid_step_m * 100));
  lane_section(b.lane, note);
  feature_label(b.lane, b.field_begin_x_m, "bumps (sums of cosines)");
  for (const level::DemoStairs* s : {&layout.fake_stairs, &layout.step_stairs}) {
    std::snprintf(note, sizeof(note),
                  "%u steps, rise %.2f run %.2f from x %.2f, landing %.2f m x %.2f..%.2f%s",
                  s->step_count, static_cast<double>(s->rise_m), static_cast<double>(s->run_m),
                  static_cast<double>(s->first_riser_x_m), static_cast<double>(s->landing_y_m),
                  static_cast<double>(s->landing_begin_x_m),
                  static_cast<double>(s->landing_end_x_m),
                  s->has_ramp ? "; ramp (layer 2) over the nosings" : "; all layer 0");
    lane_section(s->lane, note);
    feature_label(s->lane, s->ramp_up_begin_x_m,
                  s->has_ramp ? "steps (layer 1) + ramp (layer 2)" : "steps on layer 0");
  }
  const level::DemoGap& g = layout.gap;
  std::snprintf(note, sizeof(note), "pit x %.1f..%.1f (%.1f m wide), floor at %.1f m",
                static_cast<double>(g.gap_begin_x_m), static_cast<double>(g.gap_end_x_m),
                static_cast<double>(g.gap_end_x_m - g.gap_begin_x_m),
                static_cast<double>(g.floor_y_m));
  lane_section(g.lane, note);
  feature_label(g.lane, g.gap_begin_x_m - 0.5f, "pit, floor " + Num(g.floor_y_m) + " m");
  const level::DemoCeiling& c = layout.ceiling;
  std::snprintf(note, sizeof(note),
                "tunnel x %.0f..%.0f at %.1f-%.1f m; shelf x %.0f..%.0f at %.1f-%.1f m "
                "(+Z half; section at +%.2f m)",
                static_cast<double>(c.tunnel.begin_x_m), static_cast<double>(c.tunnel.end_x_m),
                static_cast<double>(c.tunnel.underside_y_m), static_cast<double>(c.tunnel.top_y_m),
                static_cast<double>(c.shelf.begin_x_m), static_cast<double>(c.shelf.end_x_m),
                static_cast<double>(c.shelf.underside_y_m), static_cast<double>(c.shelf.top_y_m),
                static_cast<double>(0.5f * c.lane.half_width_m));
  lane_section(c.lane, note, 0.5f * c.lane.half_width_m);
  feature_label(c.lane, c.tunnel.begin_x_m, "tunnel " + Num(c.tunnel.underside_y_m) + " m");
  feature_label(c.lane, c.shelf.begin_x_m, "shelf " + Num(c.shelf.underside_y_m) + " m");
  return options;
}

RenderOptions DefaultRenderOptions(const level::LevelInfo& info) {
  RenderOptions options;
  options.title = info.level_id;
  for (const float f : {0.25f, 0.5f, 0.75f}) {
    ProfileSection section;
    section.z_m = info.bounds_min.z + f * (info.bounds_max.z - info.bounds_min.z);
    section.title = "section z = " + Num(section.z_m) + " m";
    section.note = "along +X";
    section.begin_x_m = info.bounds_min.x;
    section.end_x_m = info.bounds_max.x;
    options.sections.push_back(section);
  }
  return options;
}

std::string RenderLevelSvg(const level::Level& level, const RenderOptions& options) {
  const level::LevelInfo& info = level.info();
  TopView view;
  const float pad = 0.3f;
  view.min_x = info.bounds_min.x - pad;
  view.max_x = info.bounds_max.x + pad;
  view.min_z = info.bounds_min.z - pad;
  view.max_z = info.bounds_max.z + pad;
  view.px_per_m = std::min({kMaxTopPxPerM, kTopMaxWidthPx / (view.max_x - view.min_x),
                            kTopMaxHeightPx / (view.max_z - view.min_z)});
  view.left = kMargin;
  view.top = kHeader;

  const float cell = TopCellM(options, view);
  std::string body = RenderTopView(level, view, cell);
  body += RenderTopLabels(options, view);

  float longest_m = 1.0f;
  for (const ProfileSection& s : options.sections) {
    longest_m = std::max(longest_m, s.end_x_m - s.begin_x_m);
  }
  const float profile_px_per_m = std::min(kMaxProfilePxPerM, kProfileMaxWidthPx / longest_m);
  const float column_left = view.left + view.width() + kColumnGap;
  float y = kHeader - 6.0f;
  for (const ProfileSection& s : options.sections) {
    y += RenderSection(level, options, s, column_left, y, profile_px_per_m, body);
  }
  body += RenderLegend(column_left, y + 4.0f, cell);
  y += 150.0f;

  const float width = column_left + longest_m * profile_px_per_m + 40.0f;
  const float height = std::max(view.top + view.height() + kMargin, y);
  const float out_width = options.width_px > 0 ? static_cast<float>(options.width_px) : width;
  const float out_height = out_width * height / width;

  char triangles[64];
  if (info.part_ids.empty()) {
    std::snprintf(triangles, sizeof(triangles), "%llu triangles",
                  static_cast<unsigned long long>(info.triangle_count));
  } else {  // parts are drawn where they were loaded (identity)
    std::snprintf(triangles, sizeof(triangles), "%llu triangles, %zu movable parts",
                  static_cast<unsigned long long>(info.triangle_count), info.part_ids.size());
  }
  std::string svg = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  svg += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + Num(out_width) + "\" height=\"" +
         Num(out_height) + "\" viewBox=\"0 0 " + Num(width) + " " + Num(height) +
         "\" font-family=\"" + kFont + "\">\n";
  svg += "<!-- Generated by footfall-render (server/tools) by ray casting the Level. -->\n";
  svg +=
      "<defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" "
      "markerWidth=\"7\" markerHeight=\"7\" orient=\"auto\"><path d=\"M0 0L10 5L0 10z\" "
      "fill=\"#fff\"/></marker>\n<style>.halo{fill:#111;stroke:#fff;stroke-width:3px;"
      "stroke-linejoin:round;paint-order:stroke}</style></defs>\n";
  svg += "<rect width=\"100%\" height=\"100%\" fill=\"#fff\"/>\n";
  svg += Text(kMargin, 30.0f, options.title, 20.0f, "font-weight=\"bold\"");
  svg += Text(kMargin, 48.0f,
              std::string(triangles) +
                  ", top view (left, +X right, +Z down) and sections "
                  "along +X (right), all by ray casts through Embree",
              11.5f, "fill=\"#444\"");
  svg += body;
  svg += "</svg>\n";
  return svg;
}

}  // namespace footfall::tools
