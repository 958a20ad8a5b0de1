#pragma once
// Statistics of an error norm over a run, as the paper's Tables 2-4 report
// them (mean, standard deviation, variance), plus max and final.

#include <cstddef>
#include <vector>

namespace piconet {

/// Summary of the error norm e_k [m] over the recorded steps k = 0..N-1:
/// mean, population standard deviation std = sqrt(var),
/// var = (1/N) sum (e_k - mean)^2, max, final = e_{N-1}. With no sample
/// every field is 0.
struct ErrorSummary {
  double mean = 0.0;
  double std = 0.0;
  double var = 0.0;
  double max = 0.0;
  double final = 0.0;
  std::size_t count = 0;
};

/// Running statistics by Welford's update (numerically stable in one pass):
/// mean_k = mean_{k-1} + (e_k - mean_{k-1}) / k,
/// M2_k = M2_{k-1} + (e_k - mean_{k-1}) (e_k - mean_k), var = M2 / N.
class RunningErrorStats {
 public:
  void add(double error);
  ErrorSummary summary() const;
  std::size_t count() const { return count_; }

 private:
  std::size_t count_ = 0;
  double mean_ = 0.0;
  double m2_ = 0.0;
  double max_ = 0.0;
  double last_ = 0.0;
};

/// p-th percentile (0..100) of samples by the nearest-rank method; 0 when
/// empty (the realtime clock's latencies and the link layer's).
double percentile(std::vector<double> samples, double p);

}  // namespace piconet
