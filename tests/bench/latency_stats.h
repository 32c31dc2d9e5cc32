// Percentiles of a set of latency samples, in microseconds. Exact (sorted samples, nearest rank),
// so p99.9 of 10,000 samples is the 10th largest.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <vector>

namespace footfall::bench {

struct LatencySummary {
  size_t count = 0;
  double mean_us = 0.0;
  double p50_us = 0.0;
  double p90_us = 0.0;
  double p99_us = 0.0;
  double p999_us = 0.0;
  double max_us = 0.0;
};

// Nearest-rank percentile (q in [0, 1]) of sorted samples; 0 when empty.
inline double Percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const size_t rank = static_cast<size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::clamp<size_t>(rank, 1, sorted.size()) - 1];
}

inline LatencySummary Summarize(std::vector<double> samples_us) {
  LatencySummary s;
  s.count = samples_us.size();
  if (samples_us.empty()) return s;
  std::sort(samples_us.begin(), samples_us.end());
  s.mean_us = std::accumulate(samples_us.begin(), samples_us.end(), 0.0) /
              static_cast<double>(samples_us.size());
  s.p50_us = Percentile(samples_us, 0.50);
  s.p90_us = Percentile(samples_us, 0.90);
  s.p99_us = Percentile(samples_us, 0.99);
  s.p999_us = Percentile(samples_us, 0.999);
  s.max_us = samples_us.back();
  return s;
}

// The median of a few repeated measurements (rates, ratios); 0 when empty.
inline double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

}  // namespace footfall::bench
