#include "tests/replay/evaluation.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <limits>

namespace footfall::replay {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr size_t kWorstPerMetric = 5;
constexpr float kGroundProbeAbove_m = 0.5f;
constexpr float kGroundProbeLength_m = 3.5f;

float Percentile(std::vector<float> values, float fraction) {
  if (values.empty()) return 0.0f;
  const size_t k = std::min(values.size() - 1,
                            static_cast<size_t>(fraction * static_cast<float>(values.size())));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

float Horizontal(const glm::vec3& a, const glm::vec3& b) {
  return std::hypot(a.x - b.x, a.z - b.z);
}

float Depth(const FootSample& s, size_t* deepest = nullptr) {
  float depth = 0.0f;
  for (size_t k = 0; k < kSolePoints; ++k) {
    if (s.ground[k] && s.ground_y_m[k] - s.sole_m[k].y > depth) {
      depth = s.ground_y_m[k] - s.sole_m[k].y;
      if (deepest != nullptr) *deepest = k;
    }
  }
  return depth;
}

float LowestGap(const FootSample& s) {
  float gap = std::numeric_limits<float>::infinity();
  for (size_t k = 0; k < kSolePoints; ++k) {
    if (s.ground[k]) gap = std::min(gap, s.sole_m[k].y - s.ground_y_m[k]);
  }
  return std::isinf(gap) ? kNaN : gap;
}

// Keeps the `count` largest by value, at most one per (walker, foot, phase-ish window).
void KeepWorst(std::vector<Location> candidates, size_t count, std::vector<Location>* out) {
  std::sort(candidates.begin(), candidates.end(),
            [](const Location& a, const Location& b) { return a.value_m > b.value_m; });
  std::vector<Location> kept;
  for (const Location& c : candidates) {
    bool near = false;
    for (const Location& k : kept) {
      near = near || (k.walker == c.walker && k.foot == c.foot &&
                      (k.frame > c.frame ? k.frame - c.frame : c.frame - k.frame) < 30);
    }
    if (near) continue;
    kept.push_back(c);
    if (kept.size() == count) break;
  }
  out->insert(out->end(), kept.begin(), kept.end());
}

bool Down(const FootContacts& c, size_t point, size_t f) {
  switch (point) {
    case kHeel:
      return c.heel_down[f] != 0;
    case kBall:
      return c.ball_down[f] != 0;
    default:
      return c.tip_down[f] != 0;
  }
}

}  // namespace

void MeasureGround(const core::GroundQuery& level, uint32_t ik_layer_mask, const PlacedWalk& placed,
                   WalkerTrack* track) {
  std::vector<core::GroundRay> rays;
  std::vector<core::GroundHit> hits;
  const size_t n = track->feet.size();
  rays.reserve(n * kFeet * kSolePoints);
  for (size_t f = 0; f < n; ++f) {
    for (size_t foot = 0; foot < kFeet; ++foot) {
      const FootSample& s = track->feet[f][foot];
      for (const glm::vec3& p : s.sole_m) {
        const float top = std::max(p.y, placed.frames[f].root_m.y) + kGroundProbeAbove_m;
        rays.push_back({.origin = {p.x, top, p.z},
                        .direction = {0.0f, -1.0f, 0.0f},
                        .max_distance_m = kGroundProbeLength_m,
                        .layer_mask = ik_layer_mask});
      }
    }
  }
  hits.resize(rays.size());
  level.CastRays(rays, hits);
  size_t i = 0;
  for (size_t f = 0; f < n; ++f) {
    for (size_t foot = 0; foot < kFeet; ++foot) {
      FootSample& s = track->feet[f][foot];
      for (size_t k = 0; k < kSolePoints; ++k, ++i) {
        s.ground[k] = hits[i].hit;
        s.ground_y_m[k] = hits[i].hit ? hits[i].point.y : 0.0f;
      }
    }
  }
}

std::vector<FrameValues> ComputeFrameValues(const ClipContacts& contacts,
                                            const WalkerTrack& track) {
  const size_t n = track.feet.size();
  std::vector<FrameValues> values(n);
  for (size_t foot = 0; foot < kFeet; ++foot) {
    const FootContacts& c = contacts.feet[foot];
    for (size_t f = 0; f < n; ++f) {
      values[f].lowest_gap_m[foot] = LowestGap(track.feet[f][foot]);
      values[f].deepest_m[foot] = Depth(track.feet[f][foot]);
    }
    for (const ContactPhase& phase : c.phases) {
      glm::vec2 drift(0.0f);  // horizontal displacement of the planted point since the phase began
      for (size_t f = phase.begin + 1; f < phase.end && f < n; ++f) {
        // The planted point moves by the smallest horizontal step among the sole points down in
        // both frames: a foot rolling over its ball (toe-off) or pivoting on its heel (a turn)
        // keeps that point still and does not slide.
        float best = std::numeric_limits<float>::infinity();
        glm::vec2 step(0.0f);
        for (size_t k = 0; k < kSolePoints; ++k) {
          if (!Down(c, k, f) || !Down(c, k, f - 1)) continue;
          const glm::vec3 d = track.feet[f][foot].sole_m[k] - track.feet[f - 1][foot].sole_m[k];
          const float length = std::hypot(d.x, d.z);
          if (length < best) best = length, step = glm::vec2(d.x, d.z);
        }
        drift += step;
        values[f].sliding_m[foot] = glm::length(drift);
      }
    }
  }
  return values;
}

Metrics ComputeMetrics(const FootClip& clip, const ClipContacts& contacts,
                       const std::vector<WalkerTrack>& tracks, double frame_time_s) {
  Metrics m;
  std::vector<float> sliding, jitter, jitter_d3, root_d3;
  std::vector<Location> worst_penetration, worst_float, worst_sliding, worst_jitter,
      worst_overreach;
  size_t penetrating = 0, floating = 0, overreach = 0, foot_frames = 0, skating = 0;
  size_t swing_frames = 0, swing_penetrating = 0, locked = 0, weighted = 0;
  double gap_sum = 0.0;
  const auto window =
      std::max<size_t>(1, static_cast<size_t>(std::lround(kSkatingWindow_s / frame_time_s)));
  for (size_t w = 0; w < tracks.size(); ++w) {
    const WalkerTrack& track = tracks[w];
    const size_t n = track.feet.size();
    m.frames += n;
    const std::vector<FrameValues> values = ComputeFrameValues(contacts, track);
    std::vector<uint8_t> skating_frame(n, 0);
    for (size_t foot = 0; foot < kFeet; ++foot) {
      const FootContacts& c = contacts.feet[foot];
      for (size_t f = 0; f < n; ++f) {
        const FootSample& s = track.feet[f][foot];
        ++foot_frames;
        const float reach = glm::length(s.ankle_m - s.hip_m);
        if (reach > clip.leg_length_m[foot] + kOverreachSlack_m) {
          ++overreach;
          worst_overreach.push_back(
              {"overreach", w, f, foot, reach - clip.leg_length_m[foot], s.ankle_m});
        }
        // GMD skating: a foot joint (ankle, toe base) low and fast, its speed over the window
        // ending at f; its height above the ground found under the sole point below it.
        if (f >= window) {
          const FootSample& p = track.feet[f - window][foot];
          const auto t = static_cast<float>(frame_time_s * static_cast<double>(window));
          const bool ankle = s.ground[kHeel] &&
                             s.ankle_m.y - s.ground_y_m[kHeel] < kSkatingHeight_m &&
                             Horizontal(s.ankle_m, p.ankle_m) / t > kSkatingSpeed_mps;
          const bool toe = s.ground[kBall] && s.toe_m.y - s.ground_y_m[kBall] < kSkatingHeight_m &&
                           Horizontal(s.toe_m, p.toe_m) / t > kSkatingSpeed_mps;
          if (ankle || toe) skating_frame[f] = 1;
        }
        const float depth = values[f].deepest_m[foot];
        if (!c.contact[f]) {
          ++swing_frames;
          if (depth > kPenetrationLimit_m) ++swing_penetrating;
          continue;
        }
        ++m.contact_frames;
        if (s.locked) ++locked;
        if (s.position_weight >= 0.5f) ++weighted;
        m.max_penetration_m = std::max(m.max_penetration_m, depth);
        if (depth > kPenetrationLimit_m) {
          ++penetrating;
          size_t deepest = kHeel;
          Depth(s, &deepest);
          const glm::vec3 where = s.sole_m[deepest];
          worst_penetration.push_back({"penetration", w, f, foot, depth, where});
        }
        const float gap = values[f].lowest_gap_m[foot];
        if (!std::isnan(gap)) {
          gap_sum += std::abs(gap);
          if (gap > kFloatLimit_m) {
            ++floating;
            worst_float.push_back({"float", w, f, foot, gap, s.ankle_m});
          }
        }
        sliding.push_back(values[f].sliding_m[foot]);
        worst_sliding.push_back({"sliding", w, f, foot, values[f].sliding_m[foot], s.ankle_m});
        // Jitter of what is planted: the sole point down in this and the previous frames that
        // moved least (a rolling foot's pivot, a planted foot's whole sole).
        if (f >= 1 && c.contact[f - 1]) {
          float jump = std::numeric_limits<float>::infinity();
          float d3 = std::numeric_limits<float>::infinity();
          for (size_t k = 0; k < kSolePoints; ++k) {
            if (!Down(c, k, f) || !Down(c, k, f - 1)) continue;
            const auto at = [&](size_t g) { return track.feet[g][foot].sole_m[k]; };
            jump = std::min(jump, glm::length(at(f) - at(f - 1)));
            if (f >= 3 && Down(c, k, f - 2) && Down(c, k, f - 3)) {
              d3 = std::min(d3,
                            glm::length(at(f) - 3.0f * at(f - 1) + 3.0f * at(f - 2) - at(f - 3)));
            }
          }
          if (!std::isinf(jump)) {
            jitter.push_back(jump);
            worst_jitter.push_back({"jitter", w, f, foot, jump, s.ankle_m});
          }
          if (!std::isinf(d3)) jitter_d3.push_back(d3);
        }
      }
    }
    for (size_t f = 0; f < n; ++f) skating += skating_frame[f];
    for (size_t f = 1; f < n; ++f) {
      m.root_jump_m_max =
          std::max(m.root_jump_m_max, std::abs(track.hips_m[f].y - track.hips_m[f - 1].y));
      if (f >= 3) {
        root_d3.push_back(std::abs(track.hips_m[f].y - 3.0f * track.hips_m[f - 1].y +
                                   3.0f * track.hips_m[f - 2].y - track.hips_m[f - 3].y));
      }
    }
  }
  const auto ratio = [](size_t a, size_t b) {
    return b == 0 ? 0.0f : static_cast<float>(a) / static_cast<float>(b);
  };
  m.penetration_frames_ratio = ratio(penetrating, m.contact_frames);
  m.float_frames_ratio = ratio(floating, m.contact_frames);
  m.overreach_frames_ratio = ratio(overreach, foot_frames);
  m.skating_ratio = ratio(skating, m.frames);
  m.swing_penetration_frames_ratio = ratio(swing_penetrating, swing_frames);
  m.locked_contact_ratio = ratio(locked, m.contact_frames);
  m.weighted_contact_ratio = ratio(weighted, m.contact_frames);
  m.mean_abs_contact_gap_m =
      m.contact_frames == 0 ? 0.0f : static_cast<float>(gap_sum / double(m.contact_frames));
  m.sliding_m_p95 = Percentile(sliding, 0.95f);
  m.sliding_m_max = sliding.empty() ? 0.0f : *std::max_element(sliding.begin(), sliding.end());
  m.jitter_m_p99 = Percentile(jitter, 0.99f);
  m.jitter_m_max = jitter.empty() ? 0.0f : *std::max_element(jitter.begin(), jitter.end());
  m.jitter_d3_m_p99 = Percentile(jitter_d3, 0.99f);
  m.root_jitter_d3_m_p99 = Percentile(root_d3, 0.99f);
  if (penetrating > 0) KeepWorst(worst_penetration, kWorstPerMetric, &m.worst);
  if (m.float_frames_ratio > 0.0f) KeepWorst(worst_float, kWorstPerMetric, &m.worst);
  if (m.sliding_m_p95 >= 0.01f) KeepWorst(worst_sliding, kWorstPerMetric, &m.worst);
  if (m.jitter_m_p99 >= 0.01f) KeepWorst(worst_jitter, kWorstPerMetric, &m.worst);
  if (overreach > 0) KeepWorst(worst_overreach, kWorstPerMetric, &m.worst);
  return m;
}

}  // namespace footfall::replay
