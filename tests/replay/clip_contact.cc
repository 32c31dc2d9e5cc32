#include "tests/replay/clip_contact.h"

#include <algorithm>
#include <cmath>

namespace footfall::replay {

namespace {

float HorizontalSpeed(const glm::vec3& a, const glm::vec3& b, double dt_s) {
  return std::hypot(b.x - a.x, b.z - a.z) / static_cast<float>(dt_s);
}

}  // namespace

ClipContacts AnalyzeContacts(const FootClip& clip) {
  ClipContacts out;
  const size_t n = clip.frames.size();
  const auto min_phase_frames =
      static_cast<size_t>(std::ceil(kMinPhase_s / static_cast<float>(clip.frame_time_s)));
  for (size_t foot = 0; foot < kFeet; ++foot) {
    FootContacts& c = out.feet[foot];
    std::vector<glm::vec3> heel(n), ball(n), tip(n);
    for (size_t f = 0; f < n; ++f) {
      const ClipFootPose& p = clip.frames[f].feet[foot];
      heel[f] = HeelSole(p.ankle_m, p.rotation, clip.foot_height_m, clip.heel_back_m);
      ball[f] = BallSole(p.toe_m, p.rotation, clip.toe_height_m);
      tip[f] = TipSole(p.tip_m, p.rotation, clip.toe_height_m);
    }
    const auto down = [&](const std::vector<glm::vec3>& track, size_t f) {
      const size_t a = f == 0 ? 0 : f - 1;
      const size_t b = std::min(n - 1, f + 1);
      const float speed = HorizontalSpeed(track[a], track[b], clip.frame_time_s * double(b - a));
      return track[f].y - clip.floor_y_m <= kDownHeight_m && speed < kDownSpeed_mps;
    };
    c.contact.assign(n, 0);
    c.heel_down.assign(n, 0);
    c.ball_down.assign(n, 0);
    c.tip_down.assign(n, 0);
    for (size_t f = 0; f < n; ++f) {
      c.heel_down[f] = down(heel, f) ? 1 : 0;
      c.ball_down[f] = down(ball, f) ? 1 : 0;
      c.tip_down[f] = down(tip, f) ? 1 : 0;
      c.contact[f] = (c.heel_down[f] || c.ball_down[f] || c.tip_down[f]) ? 1 : 0;
    }
    // Fill short gaps, then drop short phases.
    for (size_t f = 0; f < n;) {
      if (c.contact[f]) {
        ++f;
        continue;
      }
      size_t g = f;
      while (g < n && !c.contact[g]) ++g;
      if (f > 0 && g < n && g - f <= kMaxGapFrames) std::fill(&c.contact[f], &c.contact[g], 1);
      f = g;
    }
    for (size_t f = 0; f < n;) {
      if (!c.contact[f]) {
        ++f;
        continue;
      }
      size_t g = f;
      while (g < n && c.contact[g]) ++g;
      if (g - f < min_phase_frames) {
        std::fill(&c.contact[f], &c.contact[g], 0);
      } else {
        c.phases.push_back({f, g});
      }
      f = g;
    }
    for (size_t f = 0; f < n; ++f) {
      if (!c.contact[f]) c.heel_down[f] = c.ball_down[f] = c.tip_down[f] = 0;
    }
    // Curve: 1 in contact, smoothstep down to 0 at kCurveRamp_s from the phase, or at the middle
    // of a shorter gap between two phases (an authored curve reaches 0 while the foot is up).
    c.curve.assign(n, 0.0f);
    const float ramp_frames = kCurveRamp_s / static_cast<float>(clip.frame_time_s);
    for (size_t i = 0; i < c.phases.size(); ++i) {
      const ContactPhase& phase = c.phases[i];
      const float gap_before =
          i == 0 ? 1e9f : static_cast<float>(phase.begin - c.phases[i - 1].end);
      const float gap_after =
          i + 1 == c.phases.size() ? 1e9f : static_cast<float>(c.phases[i + 1].begin - phase.end);
      const float before = std::min(ramp_frames, 0.5f * gap_before);
      const float after = std::min(ramp_frames, 0.5f * gap_after);
      const auto reach = static_cast<size_t>(std::ceil(std::max(before, after)));
      const size_t lo = phase.begin >= reach ? phase.begin - reach : 0;
      const size_t hi = std::min(n, phase.end + reach);
      for (size_t f = lo; f < hi; ++f) {
        float x = 1.0f;
        if (f < phase.begin) x = 1.0f - static_cast<float>(phase.begin - f) / before;
        if (f >= phase.end) x = 1.0f - static_cast<float>(f - phase.end + 1) / after;
        x = std::clamp(x, 0.0f, 1.0f);
        c.curve[f] = std::max(c.curve[f], x * x * (3.0f - 2.0f * x));
      }
    }
  }
  return out;
}

ClipContacts CutContacts(const ClipContacts& contacts, size_t cut) {
  ClipContacts out = contacts;
  for (FootContacts& c : out.feet) {
    std::vector<ContactPhase> phases;
    for (const ContactPhase& p : c.phases) {
      if (p.begin <= cut && cut < p.end) {
        if (p.begin < cut) phases.push_back({p.begin, cut});
        if (cut + 1 < p.end) phases.push_back({cut + 1, p.end});
      } else {
        phases.push_back(p);
      }
    }
    c.phases = std::move(phases);
    if (cut < c.contact.size()) c.contact[cut] = 0;  // no frame-to-frame step across the cut
  }
  return out;
}

}  // namespace footfall::replay
