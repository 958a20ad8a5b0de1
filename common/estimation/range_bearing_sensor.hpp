#pragma once
// A follower's range-bearing sensor (common/estimation/sensing_spec.hpp):
// what it measures of a followed robot's true pose, and the noise it adds.
//
//   dx = x_l - x_f, dy = y_l - y_f
//   r    = sqrt(dx^2 + dy^2)             + range_sigma   n_1   [m]
//   beta = wrap(atan2(dy, dx) - theta_f) + bearing_sigma n_2   [rad]
//   psi  = wrap(theta_l - theta_f)       + heading_sigma n_3   [rad] (if measured)
// with (x_f, y_f, theta_f) the follower's pose, (x_l, y_l, theta_l) the
// followed robot's, n_j standard normal.
//
// The noise is counter-based: n_j of step k and followed robot n is a
// function of (seed, follower name, k, n, j) alone (splitmix64 of those, then
// Box-Muller), so simulate() and a follower process draw the same numbers
// whatever else they draw, and a step skipped draws nothing.

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "common/estimation/sensing_spec.hpp"
#include "common/pose.hpp"

namespace piconet::estimation {

/// One measurement of one followed robot.
struct RangeBearing {
  double range = 0.0;             ///< r [m]
  double bearing = 0.0;           ///< beta [rad], in the follower's frame
  std::optional<double> heading;  ///< psi [rad], relative heading
};

/// The noise-free measurement of `target` from `own`.
RangeBearing measure_exact(const Pose& own, const Pose& target, bool with_heading);

/// A standard normal number from (stream, k, n, j): Box-Muller on two
/// uniforms in (0, 1] from splitmix64 of the four.
double standard_normal(std::uint64_t stream, long k, std::size_t n, int j);

/// The noise stream of a follower: its spec's seed mixed with its name
/// (FNV-1a), so followers that share a seed do not share their noise.
std::uint64_t sensor_stream(std::uint64_t seed, std::string_view follower);

class RangeBearingSensor {
 public:
  RangeBearingSensor(const SensingSpec& spec, std::string_view follower, double dt);

  /// Whether the sensor measures at step k (k a multiple of the period).
  bool measures_at(long k) const { return k % period_ == 0; }
  /// The noisy measurement of followed robot n at step k.
  RangeBearing measure(long k, std::size_t n, const Pose& own, const Pose& target) const;

  const SensingSpec& spec() const { return spec_; }

 private:
  SensingSpec spec_;
  std::uint64_t stream_;
  long period_;
};

}  // namespace piconet::estimation
