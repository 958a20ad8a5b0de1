#include "common/error_stats.hpp"

#include <algorithm>
#include <cmath>

namespace piconet {

void RunningErrorStats::add(double error) {
  ++count_;
  const double delta = error - mean_;
  mean_ += delta / static_cast<double>(count_);
  m2_ += delta * (error - mean_);
  max_ = count_ == 1 ? error : std::fmax(max_, error);
  last_ = error;
}

ErrorSummary RunningErrorStats::summary() const {
  if (count_ == 0) return {};
  const double var = std::fmax(0.0, m2_ / static_cast<double>(count_));
  return {mean_, std::sqrt(var), var, max_, last_, count_};
}

double percentile(std::vector<double> samples, double p) {
  if (samples.empty()) return 0.0;
  std::sort(samples.begin(), samples.end());
  const auto n = samples.size();
  auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(n)));
  rank = std::clamp<std::size_t>(rank, 1, n);
  return samples[rank - 1];
}

}  // namespace piconet
