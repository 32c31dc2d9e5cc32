#include "client/src/session_internals.h"

#include <algorithm>
#include <cmath>

namespace footfall::client {

Backoff::Backoff(std::chrono::milliseconds min, std::chrono::milliseconds max, uint64_t seed)
    : min_(min), max_(std::max(min, max)), random_(static_cast<uint32_t>(seed ^ (seed >> 32))) {}

std::chrono::milliseconds Backoff::Next() {
  // min * 2^n without overflow: stop doubling once max is reached.
  double base = static_cast<double>(min_.count());
  for (int i = 0; i < attempts_ && base < static_cast<double>(max_.count()); ++i) base *= 2.0;
  base = std::min(base, static_cast<double>(max_.count()));
  ++attempts_;
  std::uniform_real_distribution<double> jitter(0.8, 1.2);
  const double ms = std::min(base * jitter(random_), static_cast<double>(max_.count()));
  return std::chrono::milliseconds(static_cast<int64_t>(std::llround(ms)));
}

float FadeScale(Clock::duration since_fade_begin, Clock::duration fade_time) {
  if (since_fade_begin <= Clock::duration::zero()) return 1.0f;
  if (fade_time <= Clock::duration::zero() || since_fade_begin >= fade_time) return 0.0f;
  const double t = std::chrono::duration<double>(since_fade_begin).count() /
                   std::chrono::duration<double>(fade_time).count();
  return static_cast<float>(1.0 - t);
}

void ScaleWeights(float scale, CorrectionFrame* frame) {
  if (scale >= 1.0f) return;
  for (CharacterCorrection& c : frame->characters) {
    c.pelvis_offset = {c.pelvis_offset.x * scale, c.pelvis_offset.y * scale,
                       c.pelvis_offset.z * scale};
    for (FootCorrection& f : c.feet) {
      f.position_weight *= scale;
      f.rotation_weight *= scale;
    }
  }
}

void RttWindow::Add(double ms) {
  if (capacity_ == 0) return;
  if (samples_.size() < capacity_) {
    samples_.push_back(ms);
  } else {
    samples_[next_] = ms;
  }
  next_ = (next_ + 1) % capacity_;
}

double RttWindow::Percentile(std::vector<double>* samples, double p) {
  if (samples->empty()) return 0.0;
  const double rank = std::ceil(p / 100.0 * static_cast<double>(samples->size()));
  const size_t index =
      static_cast<size_t>(std::clamp(rank, 1.0, static_cast<double>(samples->size()))) - 1;
  std::nth_element(samples->begin(), samples->begin() + static_cast<ptrdiff_t>(index),
                   samples->end());
  return (*samples)[index];
}

}  // namespace footfall::client
