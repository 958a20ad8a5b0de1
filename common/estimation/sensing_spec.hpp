#pragma once
// What a follower knows of the robots it follows (scenarios/README.md,
// "Sensing"): told by the link (`communicated`, the paper's set-up), seen by
// its own sensor and estimated (`observed`), or told when the link's news is
// fresh and estimated in between (`fused`).
//
// The sensor is on the follower's body, at the midpoint of its rear axle: per
// followed robot it measures the range r [m] and the bearing beta [rad] of
// that robot's (x, y) from its own pose (a lidar or a camera), and with
// heading_sigma given also that robot's heading relative to its own (a camera
// reading a marker on the robot, or a lidar fitting its outline). Every
// measurement has additive Gaussian noise of the given standard deviations,
// drawn from the seed (common/estimation/range_bearing_sensor.hpp), at
// rate_hz: at the steps k = 0, m, 2m, ... with m = 1 / (rate_hz dt).

#include <cstdint>
#include <optional>

namespace piconet::estimation {

enum class SensingMode { kCommunicated, kObserved, kFused };

/// "communicated", "observed", "fused".
const char* sensing_mode_name(SensingMode mode);

struct SensingSpec {
  SensingMode mode = SensingMode::kCommunicated;
  /// Measurements per second [Hz]; 1 / (rate_hz dt) must be a whole number
  /// of steps. Absent: every step.
  std::optional<double> rate_hz;
  double range_sigma = 0.02;    ///< range noise [m], > 0
  double bearing_sigma = 0.01;  ///< bearing noise [rad], > 0
  /// Relative heading noise [rad], > 0; absent: no heading is measured.
  std::optional<double> heading_sigma;
  /// The noise's seed (mixed with the follower's name), < 2^63.
  std::uint64_t seed = 1;
  /// The observer's process noise: white acceleration [m/s^2] and angular
  /// acceleration [rad/s^2] of the followed robot, > 0.
  double accel_sigma = 0.1;
  double angular_accel_sigma = 0.1;

  /// Throws std::invalid_argument "range_sigma = -1: must be > 0" (the
  /// first field that breaks its rule; every value finite and > 0).
  void validate() const;
  /// Throws std::invalid_argument "rate_hz = 30: ..." unless 1 / (rate_hz dt)
  /// is a whole number of steps >= 1 (`dt` [s], the run's step).
  void check_rate(double dt) const;
  /// Steps between measurements: round(1 / (rate_hz dt)), 1 without a rate.
  long period(double dt) const;
  friend bool operator==(const SensingSpec&, const SensingSpec&) = default;
};

}  // namespace piconet::estimation
