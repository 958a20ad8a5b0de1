#include "common/error_stats.hpp"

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

}  // namespace piconet
