#include "tests/replay/plots.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>
#include <map>

#include "tests/replay/svg.h"

namespace footfall::replay {

namespace {

constexpr float kWidth = 1100.0f;
constexpr float kMarginLeft = 64.0f;
constexpr float kRight = 20.0f;
constexpr float kPlotWidth = kWidth - kMarginLeft - kRight;
constexpr const char* kFootColor[kFeet] = {"#1f63b4", "#2a9d3a"};
constexpr const char* kFootName[kFeet] = {"left", "right"};
constexpr const char* kPenetrationColor = "#d62728";
constexpr const char* kFloatColor = "#ff8c00";
constexpr size_t kThin = 3;  // draw every kThin-th ordinary contact frame (all faulty ones)

std::vector<const ConfigurationResult*> ConfigsFor(const ScenarioResult& result,
                                                   ContactSource source) {
  std::vector<const ConfigurationResult*> out;
  for (const ConfigurationResult& c : result.configurations) {
    if (c.source == source || (c.name == "none" && c.source == ContactSource::kDerived)) {
      out.push_back(&c);
    }
  }
  return out;
}

struct PathFrame {
  glm::vec3 start{0.0f};
  glm::vec3 heading{1.0f, 0, 0};
  float Distance(const glm::vec3& p) const {
    return (p.x - start.x) * heading.x + (p.z - start.z) * heading.z;
  }
};

// Ticks at a round step covering [lo, hi].
std::vector<float> Ticks(float lo, float hi, int target) {
  const float span = std::max(1e-6f, hi - lo);
  const float raw = span / static_cast<float>(target);
  const float mag = std::pow(10.0f, std::floor(std::log10(raw)));
  float step = mag;
  for (float m : {1.0f, 2.0f, 5.0f, 10.0f}) {
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  }
  std::vector<float> ticks;
  for (float t = std::ceil(lo / step) * step; t <= hi + 1e-6f; t += step) ticks.push_back(t);
  return ticks;
}

std::string MetricsLine(const Metrics& m) {
  return fmt::format(
      "penetrating {:.1f}% (max {:.1f} cm) · floating {:.1f}% · sliding p95 {:.2f} cm · jitter p99 "
      "{:.2f} cm · overreach {:.1f}%",
      100.0f * m.penetration_frames_ratio, 100.0f * m.max_penetration_m,
      100.0f * m.float_frames_ratio, 100.0f * m.sliding_m_p95, 100.0f * m.jitter_m_p99,
      100.0f * m.overreach_frames_ratio);
}

glm::vec3 LowestSole(const FootSample& s) {
  size_t best = kHeel;
  float best_gap = std::numeric_limits<float>::infinity();
  for (size_t k = 0; k < kSolePoints; ++k) {
    const float gap = s.ground[k] ? s.sole_m[k].y - s.ground_y_m[k] : s.sole_m[k].y;
    if (gap < best_gap) best_gap = gap, best = k;
  }
  return s.sole_m[best];
}

// The signed contact error drawn in the strip: -depth when a sole point is under the ground,
// else the lowest sole point's height above it.
float ContactError(const FrameValues& v, size_t foot) {
  if (v.deepest_m[foot] > 0.0f) return -v.deepest_m[foot];
  return std::isnan(v.lowest_gap_m[foot]) ? 0.0f : v.lowest_gap_m[foot];
}

std::filesystem::path Save(const Svg& svg, const std::filesystem::path& path, bool png,
                           std::vector<std::filesystem::path>* written) {
  if (svg.Write(path)) {
    written->push_back(path);
    if (png) {
      const std::filesystem::path p = ConvertToPng(path);
      if (!p.empty()) written->push_back(p);
    }
  }
  return path;
}

void WriteProfile(const ScenarioResult& result, const ClipContacts& contacts, ContactSource source,
                  const std::filesystem::path& path, bool png,
                  std::vector<std::filesystem::path>* written) {
  const std::vector<const ConfigurationResult*> configs = ConfigsFor(result, source);
  const PathFrame frame{result.walks.front().start_m, result.walks.front().heading};
  // Extent along the path and in height, over every configuration.
  float d_lo = 1e9f, d_hi = -1e9f, y_lo = 1e9f, y_hi = -1e9f;
  for (const ConfigurationResult* c : configs) {
    for (const WalkerTrack& t : c->tracks) {
      for (const auto& feet : t.feet) {
        for (const FootSample& s : feet) {
          const glm::vec3 p = LowestSole(s);
          d_lo = std::min(d_lo, frame.Distance(p));
          d_hi = std::max(d_hi, frame.Distance(p));
          y_hi = std::max(y_hi, p.y);
          y_lo = std::min(y_lo, p.y);
        }
      }
    }
  }
  d_lo -= 0.2f;
  d_hi += 0.2f;
  const std::vector<ProfileSample> profile = GroundProfile(*result.level, result.spec.ik_layer_mask,
                                                           result.walks.front(), d_lo, d_hi, 0.01f);
  for (const ProfileSample& s : profile) {
    if (!s.hit) continue;
    y_lo = std::min(y_lo, s.height_m);
    y_hi = std::max(y_hi, s.height_m);
  }
  y_lo -= 0.05f;
  y_hi += 0.05f;

  constexpr float kHeader = 70.0f, kTitle = 20.0f, kProfileH = 190.0f, kGap = 8.0f;
  constexpr float kErrorH = 80.0f, kPanelGap = 30.0f;
  constexpr float kPanel = kTitle + kProfileH + kGap + kErrorH + kPanelGap;
  constexpr float kErrorRange_m = 0.10f;
  Svg svg(kWidth, kHeader + kPanel * static_cast<float>(configs.size()) + 30.0f);
  svg.Text(kMarginLeft, 24,
           fmt::format("{} — sole height along the path ({} contact)", result.spec.name,
                       ContactSourceName(source)),
           16, "start", "#111", "bold");
  svg.Text(kMarginLeft, 42, result.spec.title, 11.5f, "start", "#444");
  svg.Text(kMarginLeft, 57,
           "grey: ground under the path (IK layers) · lines: lowest sole point, left blue / right "
           "green · dots: contact frames · red: > 1 cm under the ground · orange: > 2 cm above",
           11.5f, "start", "#444");
  const auto X = [&](float d) { return kMarginLeft + (d - d_lo) / (d_hi - d_lo) * kPlotWidth; };
  for (size_t ci = 0; ci < configs.size(); ++ci) {
    const ConfigurationResult& c = *configs[ci];
    const float top = kHeader + kPanel * static_cast<float>(ci);
    const float ptop = top + kTitle;
    const auto Y = [&](float y) {
      return ptop + kProfileH - (y - y_lo) / (y_hi - y_lo) * kProfileH;
    };
    const float etop = ptop + kProfileH + kGap;
    const auto E = [&](float e) {
      const float clamped = std::clamp(e, -kErrorRange_m, kErrorRange_m);
      return etop + kErrorH * 0.5f - clamped / kErrorRange_m * (kErrorH * 0.5f);
    };
    svg.Text(kMarginLeft, top + 14, c.name, 13, "start", "#111", "bold");
    svg.Text(kMarginLeft + 190, top + 14, MetricsLine(c.metrics), 11.5f, "start", "#333");
    svg.Rect(kMarginLeft, ptop, kPlotWidth, kProfileH, "#f7f7f7", "#bbb", 0.8f);
    for (float t : Ticks(y_lo, y_hi, 4)) {
      svg.Line(kMarginLeft, Y(t), kMarginLeft + kPlotWidth, Y(t), "#ddd", 0.7f);
      svg.Text(kMarginLeft - 6, Y(t) + 4, fmt::format("{:.2f} m", t), 10, "end", "#555");
    }
    // Ground.
    std::vector<float> ground;
    for (const ProfileSample& s : profile) {
      if (!s.hit) continue;
      ground.insert(ground.end(), {X(s.distance_m), Y(s.height_m)});
    }
    if (ground.size() >= 4) {
      std::vector<float> poly = ground;
      poly.insert(poly.end(),
                  {ground[ground.size() - 2], ptop + kProfileH, ground[0], ptop + kProfileH});
      svg.Polygon(poly, "#d9cfbd", 1.0f);
      svg.Polyline(ground, "#8a7d66", 1.2f);
    }
    // Error strip frame.
    svg.Rect(kMarginLeft, etop, kPlotWidth, kErrorH, "#fbfbfb", "#bbb", 0.8f);
    svg.Line(kMarginLeft, E(0), kMarginLeft + kPlotWidth, E(0), "#999", 0.8f);
    svg.Line(kMarginLeft, E(-kPenetrationLimit_m), kMarginLeft + kPlotWidth,
             E(-kPenetrationLimit_m), kPenetrationColor, 0.8f, "4 3");
    svg.Line(kMarginLeft, E(kFloatLimit_m), kMarginLeft + kPlotWidth, E(kFloatLimit_m), kFloatColor,
             0.8f, "4 3");
    svg.Text(kMarginLeft - 6, E(kErrorRange_m) + 10, "+10 cm", 10, "end", "#555");
    svg.Text(kMarginLeft - 6, E(0) + 4, "0", 10, "end", "#555");
    svg.Text(kMarginLeft - 6, E(-kErrorRange_m), "−10 cm", 10, "end", "#555");
    svg.Text(kMarginLeft + 4, etop + 11, "contact error: sole − ground (clipped at ±10 cm)", 10,
             "start", "#666");
    for (size_t w = 0; w < c.tracks.size(); ++w) {
      const WalkerTrack& track = c.tracks[w];
      const std::vector<FrameValues> values = ComputeFrameValues(contacts, track);
      for (size_t foot = 0; foot < kFeet; ++foot) {
        std::vector<float> line;
        for (const auto& feet : track.feet) {
          const glm::vec3 p = LowestSole(feet[foot]);
          line.insert(line.end(), {X(frame.Distance(p)), Y(p.y)});
        }
        svg.Polyline(line, kFootColor[foot], 0.8f, 0.45f);
        for (size_t f = 0; f < track.feet.size(); ++f) {
          if (!contacts.feet[foot].contact[f]) continue;
          const glm::vec3 p = LowestSole(track.feet[f][foot]);
          const float e = ContactError(values[f], foot);
          const bool pen = values[f].deepest_m[foot] > kPenetrationLimit_m;
          const bool flo = !pen && e > kFloatLimit_m;
          if (!pen && !flo && f % kThin != 0) continue;
          const char* color = pen ? kPenetrationColor : flo ? kFloatColor : kFootColor[foot];
          const float r = pen || flo ? 2.4f : 1.5f;
          svg.Circle(X(frame.Distance(p)), Y(p.y), r, color, "none", 0.9f);
          svg.Circle(X(frame.Distance(p)), E(e), r, color, "none", 0.8f);
        }
      }
    }
    for (float t : Ticks(d_lo, d_hi, 12)) {
      svg.Line(X(t), etop + kErrorH, X(t), etop + kErrorH + 4, "#777", 0.8f);
      svg.Text(X(t), etop + kErrorH + 15, fmt::format("{:g} m", std::round(t * 100.0f) / 100.0f),
               10, "middle", "#555");
    }
  }
  svg.Text(kMarginLeft, kHeader + kPanel * static_cast<float>(configs.size()) + 10,
           fmt::format("distance along the path from the first walker's start (heading {:.0f}°), "
                       "{} walker(s), {} frames each",
                       std::atan2(frame.heading.z, frame.heading.x) * 180.0f / 3.14159265f,
                       result.walks.size(), result.walks.front().frames.size()),
           11, "start", "#444");
  Save(svg, path, png, written);
}

void WriteFootprints(const ScenarioResult& result, const ClipContacts& contacts,
                     ContactSource source, const std::filesystem::path& path, bool png,
                     std::vector<std::filesystem::path>* written) {
  const std::vector<const ConfigurationResult*> configs = ConfigsFor(result, source);
  float x_lo = 1e9f, x_hi = -1e9f, z_lo = 1e9f, z_hi = -1e9f;
  for (const ConfigurationResult* c : configs) {
    for (const WalkerTrack& t : c->tracks) {
      for (size_t f = 0; f < t.feet.size(); ++f) {
        for (const FootSample& s : t.feet[f]) {
          for (const glm::vec3& p : {s.sole_m[kHeel], s.sole_m[kTip], t.hips_m[f]}) {
            x_lo = std::min(x_lo, p.x), x_hi = std::max(x_hi, p.x);
            z_lo = std::min(z_lo, p.z), z_hi = std::max(z_hi, p.z);
          }
        }
      }
    }
  }
  x_lo -= 0.3f, x_hi += 0.3f, z_lo -= 0.3f, z_hi += 0.3f;
  float scale = kPlotWidth / (x_hi - x_lo);  // px per meter
  constexpr float kMaxPanelH = 420.0f;
  if ((z_hi - z_lo) * scale > kMaxPanelH) scale = kMaxPanelH / (z_hi - z_lo);
  const float panel_w = (x_hi - x_lo) * scale;
  const float panel_h = (z_hi - z_lo) * scale;
  constexpr float kHeader = 70.0f, kTitle = 34.0f, kGap = 20.0f, kColumnGap = 30.0f;
  const float panel = kTitle + panel_h + kGap;
  // Narrow panels (one walker on a real level) go side by side, up to three in a row.
  const size_t columns = std::clamp<size_t>(
      static_cast<size_t>((kPlotWidth + kColumnGap) / (panel_w + kColumnGap)), 1, 3);
  const size_t rows = (configs.size() + columns - 1) / columns;

  // Height tint of the ground, ~8 px cells on the IK layers, colors quantized and equal runs
  // along a row merged (so the SVG stays small and quick to render).
  const float cell_m = 8.0f / scale;
  const int nx = static_cast<int>(std::ceil((x_hi - x_lo) / cell_m));
  const int nz = static_cast<int>(std::ceil((z_hi - z_lo) / cell_m));
  std::vector<core::GroundRay> rays;
  float top_y = -1e9f;
  for (const PlacedWalk& w : result.walks) {
    for (const PlacedFrame& f : w.frames) top_y = std::max(top_y, f.root_m.y);
  }
  for (int j = 0; j < nz; ++j) {
    for (int i = 0; i < nx; ++i) {
      rays.push_back({.origin = {x_lo + (static_cast<float>(i) + 0.5f) * cell_m, top_y + 2.0f,
                                 z_lo + (static_cast<float>(j) + 0.5f) * cell_m},
                      .direction = {0.0f, -1.0f, 0.0f},
                      .max_distance_m = 50.0f,
                      .layer_mask = result.spec.ik_layer_mask});
    }
  }
  std::vector<core::GroundHit> hits(rays.size());
  result.level->CastRays(rays, hits);
  float h_lo = 1e9f, h_hi = -1e9f;
  for (const core::GroundHit& h : hits) {
    if (!h.hit) continue;
    h_lo = std::min(h_lo, h.point.y), h_hi = std::max(h_hi, h.point.y);
  }
  const auto color_of = [&](const core::GroundHit& h) -> std::string {
    if (!h.hit) return "#3a3f4a";
    const float t = h_hi > h_lo ? (h.point.y - h_lo) / (h_hi - h_lo) : 0.5f;
    const float shade = 0.6f + 0.4f * std::clamp(h.normal.y, 0.0f, 1.0f);
    const auto ch = [&](float a, float b) {
      const float v = std::clamp((a + (b - a) * t) * shade, 0.0f, 1.0f);
      return std::min(255, static_cast<int>(std::lround(v * 255.0f / 8.0f)) * 8);
    };
    return fmt::format("#{:02x}{:02x}{:02x}", ch(0.80f, 0.95f), ch(0.87f, 0.86f), ch(0.76f, 0.66f));
  };
  std::string tint;
  for (int j = 0; j < nz; ++j) {
    int i = 0;
    while (i < nx) {
      const std::string color = color_of(hits[static_cast<size_t>(j * nx + i)]);
      int k = i + 1;
      while (k < nx && color_of(hits[static_cast<size_t>(j * nx + k)]) == color) ++k;
      fmt::format_to(std::back_inserter(tint),
                     "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" "
                     "fill=\"{}\"/>\n",
                     static_cast<float>(i) * cell_m * scale, static_cast<float>(j) * cell_m * scale,
                     static_cast<float>(k - i) * cell_m * scale + 0.5f, cell_m * scale + 0.5f,
                     color);
      i = k;
    }
  }

  Svg svg(kWidth, kHeader + panel * static_cast<float>(rows) + 20.0f);
  svg.Text(kMarginLeft, 24,
           fmt::format("{} — planted footprints ({} contact)", result.spec.name,
                       ContactSourceName(source)),
           16, "start", "#111", "bold");
  svg.Text(kMarginLeft, 42,
           fmt::format("top view, +X right, +Z down · tint: ground height {:.2f} .. {:.2f} m · "
                       "dashed: hips",
                       h_lo, h_hi),
           11.5f, "start", "#444");
  svg.Text(
      kMarginLeft, 57,
      "every contact frame's sole (heel to toe tip) drawn faintly, left blue / right green: a "
      "crisp print is planted, a smear slides · red circles: worst frames (walker, frame, foot)",
      11.5f, "start", "#444");
  svg.Raw("<defs><g id=\"tint\">\n" + tint + "</g></defs>\n");
  for (size_t ci = 0; ci < configs.size(); ++ci) {
    const ConfigurationResult& c = *configs[ci];
    const float top = kHeader + panel * static_cast<float>(ci / columns);
    const float ptop = top + kTitle;
    const float left = kMarginLeft + static_cast<float>(ci % columns) * (panel_w + kColumnGap);
    const auto X = [&](float x) { return left + (x - x_lo) * scale; };
    const auto Z = [&](float z) { return ptop + (z - z_lo) * scale; };
    svg.Text(left, top + 14, c.name, 13, "start", "#111", "bold");
    svg.Text(left, top + 28,
             fmt::format(
                 "sliding p95 {:.2f} cm (max {:.2f}) · skating {:.1f}% · locked {:.0f}% of contact",
                 100.0f * c.metrics.sliding_m_p95, 100.0f * c.metrics.sliding_m_max,
                 100.0f * c.metrics.skating_ratio, 100.0f * c.metrics.locked_contact_ratio),
             10.0f, "start", "#333");
    svg.Raw(fmt::format("<use xlink:href=\"#tint\" transform=\"translate({:.2f},{:.2f})\"/>\n",
                        left, ptop));
    svg.Rect(left, ptop, panel_w, panel_h, "none", "#999", 0.8f);
    for (const WalkerTrack& t : c.tracks) {
      std::vector<float> hips;
      for (size_t f = 0; f < t.hips_m.size(); f += 2) {
        hips.insert(hips.end(), {X(t.hips_m[f].x), Z(t.hips_m[f].z)});
      }
      svg.Polyline(hips, "#555", 1.0f, 0.6f, "3 2");
      for (size_t foot = 0; foot < kFeet; ++foot) {
        const FootContacts& fc = contacts.feet[foot];
        for (size_t f = 0; f < t.feet.size(); ++f) {
          if (!fc.contact[f]) continue;
          const bool edge =
              f == 0 || !fc.contact[f - 1] || f + 1 == t.feet.size() || !fc.contact[f + 1];
          if (!edge && f % kThin != 0) continue;
          const FootSample& s = t.feet[f][foot];
          svg.Line(X(s.sole_m[kHeel].x), Z(s.sole_m[kHeel].z), X(s.sole_m[kTip].x),
                   Z(s.sole_m[kTip].z), kFootColor[foot], std::max(2.0f, 0.07f * scale), "", 0.12f);
        }
      }
    }
    std::map<std::string, int> shown;  // at most two circles per metric: readable
    for (const Location& l : c.metrics.worst) {
      if (++shown[l.metric] > 2) continue;
      svg.Circle(X(l.where_m.x), Z(l.where_m.z), 7, "none", kPenetrationColor, 0.9f, 1.5f);
      svg.Text(X(l.where_m.x) + 9, Z(l.where_m.z) - 6,
               fmt::format("{} w{} f{} {}", l.metric, l.walker, l.frame, kFootName[l.foot][0]),
               9.5f, "start", kPenetrationColor);
    }
    // Scale bar: 1 m.
    svg.Line(left + 8, ptop + panel_h - 10, left + 8 + scale, ptop + panel_h - 10, "#111", 2.0f);
    svg.Text(left + 8 + scale + 4, ptop + panel_h - 6, "1 m", 10, "start", "#111");
  }
  Save(svg, path, png, written);
}

}  // namespace

std::vector<std::filesystem::path> WritePlots(const ScenarioResult& result, const FootClip& clip,
                                              const ClipContacts& contacts, ContactSource source,
                                              const std::filesystem::path& dir, bool png) {
  (void)clip;
  std::vector<std::filesystem::path> written;
  const std::string suffix = source == ContactSource::kCurve ? "_curve" : "";
  WriteProfile(result, contacts, source, dir / ("profile" + suffix + ".svg"), png, &written);
  WriteFootprints(result, contacts, source, dir / ("footprints" + suffix + ".svg"), png, &written);
  return written;
}

std::vector<std::filesystem::path> WriteStairsRootPlot(const ScenarioResult& fake,
                                                       const ScenarioResult& step,
                                                       const std::filesystem::path& dir, bool png) {
  std::vector<std::filesystem::path> written;
  constexpr float kHeader = 64.0f, kPanelH = 230.0f, kGap = 40.0f;
  Svg svg(kWidth, kHeader + 2.0f * (kPanelH + kGap) + 20.0f);
  svg.Text(kMarginLeft, 24, "Fake stairs vs step stairs (seed IV-A): hips height along the path",
           16, "start", "#111", "bold");
  svg.Text(kMarginLeft, 44,
           "grey: the steps · dashed: the ramp the capsule glides on (fake stairs) · black: hips, "
           "none · purple: hips, toes+probes+lock+pelvis · all walkers",
           11.5f, "start", "#444");
  const ScenarioResult* results[2] = {&fake, &step};
  for (int k = 0; k < 2; ++k) {
    const ScenarioResult& r = *results[k];
    const ConfigurationResult* none = nullptr;
    const ConfigurationResult* full = nullptr;
    for (const ConfigurationResult& c : r.configurations) {
      if (c.source != ContactSource::kDerived) continue;
      if (c.name == "none") none = &c;
      if (c.name == "toes+probes+lock+pelvis") full = &c;
    }
    if (none == nullptr || full == nullptr) continue;
    const PathFrame frame{r.walks.front().start_m, r.walks.front().heading};
    float d_lo = 1e9f, d_hi = -1e9f, y_lo = 0.0f, y_hi = -1e9f;
    for (const WalkerTrack& t : none->tracks) {
      for (const glm::vec3& h : t.hips_m) {
        d_lo = std::min(d_lo, frame.Distance(h)), d_hi = std::max(d_hi, frame.Distance(h));
        y_hi = std::max(y_hi, h.y);
      }
    }
    const std::vector<ProfileSample> steps =
        GroundProfile(*r.level, r.spec.ik_layer_mask, r.walks.front(), d_lo, d_hi, 0.005f);
    const std::vector<ProfileSample> body =
        GroundProfile(*r.level, r.spec.body_layer_mask, r.walks.front(), d_lo, d_hi, 0.005f);
    const float top = kHeader + static_cast<float>(k) * (kPanelH + kGap);
    const auto X = [&](float d) { return kMarginLeft + (d - d_lo) / (d_hi - d_lo) * kPlotWidth; };
    const auto Y = [&](float y) {
      return top + 20 + kPanelH - (y - y_lo) / (y_hi + 0.05f - y_lo) * kPanelH;
    };
    svg.Text(kMarginLeft, top + 14,
             fmt::format("{} — root jitter (3rd difference of hips height) p99: none {:.2f} mm, "
                         "pelvis {:.2f} mm; largest hips jump per frame {:.1f} / {:.1f} mm",
                         r.spec.name, 1000.0f * none->metrics.root_jitter_d3_m_p99,
                         1000.0f * full->metrics.root_jitter_d3_m_p99,
                         1000.0f * none->metrics.root_jump_m_max,
                         1000.0f * full->metrics.root_jump_m_max),
             12, "start", "#111", "bold");
    svg.Rect(kMarginLeft, top + 20, kPlotWidth, kPanelH, "#f7f7f7", "#bbb", 0.8f);
    std::vector<float> g, b;
    for (const ProfileSample& s : steps) {
      if (s.hit) g.insert(g.end(), {X(s.distance_m), Y(s.height_m)});
    }
    for (const ProfileSample& s : body) {
      if (s.hit) b.insert(b.end(), {X(s.distance_m), Y(s.height_m)});
    }
    if (g.size() >= 4) {
      std::vector<float> poly = g;
      poly.insert(poly.end(), {g[g.size() - 2], top + 20 + kPanelH, g[0], top + 20 + kPanelH});
      svg.Polygon(poly, "#d9cfbd");
      svg.Polyline(g, "#8a7d66", 1.0f);
    }
    if (r.spec.name == "fake_stairs") svg.Polyline(b, "#2060c0", 1.0f, 0.8f, "5 3");
    for (float t : Ticks(y_lo, y_hi, 4)) {
      svg.Text(kMarginLeft - 6, Y(t) + 4, fmt::format("{:.1f} m", t), 10, "end", "#555");
    }
    for (const WalkerTrack& t : none->tracks) {
      std::vector<float> line;
      for (const glm::vec3& h : t.hips_m) line.insert(line.end(), {X(frame.Distance(h)), Y(h.y)});
      svg.Polyline(line, "#111", 1.0f, 0.9f);
    }
    for (const WalkerTrack& t : full->tracks) {
      std::vector<float> line;
      for (const glm::vec3& h : t.hips_m) line.insert(line.end(), {X(frame.Distance(h)), Y(h.y)});
      svg.Polyline(line, "#8e44ad", 1.0f, 0.9f);
    }
    for (float t : Ticks(d_lo, d_hi, 12)) {
      svg.Text(X(t), top + 20 + kPanelH + 14,
               fmt::format("{:g} m", std::round(t * 100.0f) / 100.0f), 10, "middle", "#555");
    }
  }
  Save(svg, dir / "stairs_root.svg", png, &written);
  return written;
}

}  // namespace footfall::replay
