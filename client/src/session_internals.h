// The small pure pieces of a Session, kept apart so they are tested on their own: reconnect
// backoff, the fade of the last correction, and the round-trip window. Internal.
#pragma once

#include <chrono>
#include <cstdint>
#include <random>
#include <vector>

#include "footfall/types.h"

namespace footfall::client {

using Clock = std::chrono::steady_clock;

// Exponential backoff: the n-th delay (from 0) is min(max, min * 2^n), times a jitter factor
// uniform in [0.8, 1.2] (so that many sessions of a restarted server do not retry in lockstep),
// and never above max. Reset() starts again from min (after a stream has been answered).
class Backoff {
 public:
  Backoff(std::chrono::milliseconds min, std::chrono::milliseconds max, uint64_t seed);
  std::chrono::milliseconds Next();
  void Reset() { attempts_ = 0; }
  int attempts() const { return attempts_; }

 private:
  std::chrono::milliseconds min_, max_;
  int attempts_ = 0;
  std::minstd_rand random_;
};

// The factor applied to the last correction's weights `since_fade_begin` after the server went
// away: 1 before (negative durations), falling linearly to 0 at `fade_time`, 0 after. A zero
// fade_time drops to 0 at once.
float FadeScale(Clock::duration since_fade_begin, Clock::duration fade_time);

// Scales the weights (position, rotation) and pelvis offsets of `frame` by `scale` in [0, 1].
void ScaleWeights(float scale, CorrectionFrame* frame);

// The last `capacity` round trips, milliseconds.
class RttWindow {
 public:
  explicit RttWindow(size_t capacity) : capacity_(capacity) { samples_.reserve(capacity); }
  void Add(double ms);
  const std::vector<double>& samples() const { return samples_; }
  // Percentile p in [0, 100] of `samples` (nearest rank); 0 when empty. Reorders `samples`.
  static double Percentile(std::vector<double>* samples, double p);

 private:
  size_t capacity_;
  size_t next_ = 0;
  std::vector<double> samples_;
};

}  // namespace footfall::client
