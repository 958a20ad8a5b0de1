#include "common/estimation/sensing_spec.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "common/trace.hpp"

namespace piconet::estimation {

const char* sensing_mode_name(SensingMode mode) {
  switch (mode) {
    case SensingMode::kCommunicated:
      return "communicated";
    case SensingMode::kObserved:
      return "observed";
    case SensingMode::kFused:
      return "fused";
  }
  return "communicated";
}

namespace {

void require_positive(const char* field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(std::string(field) + " = " + format_number(value) +
                                ": must be > 0");
  }
}

}  // namespace

void SensingSpec::validate() const {
  if (rate_hz) require_positive("rate_hz", *rate_hz);
  require_positive("range_sigma", range_sigma);
  require_positive("bearing_sigma", bearing_sigma);
  if (heading_sigma) require_positive("heading_sigma", *heading_sigma);
  require_positive("accel_sigma", accel_sigma);
  require_positive("angular_accel_sigma", angular_accel_sigma);
  if (seed > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    throw std::invalid_argument("seed = " + std::to_string(seed) +
                                ": must be < 2^63 (the agree carries it as an integer)");
  }
}

void SensingSpec::check_rate(double dt) const {
  if (rate_hz) {
    const double steps = 1.0 / (*rate_hz * dt);
    if (!(steps >= 1.0 - 1e-9) || std::abs(steps - std::round(steps)) > 1e-9 * steps) {
      throw std::invalid_argument("rate_hz = " + format_number(*rate_hz) +
                                  ": 1 / (rate_hz dt) must be a whole number of steps >= 1 (dt = " +
                                  format_number(dt) + " s)");
    }
  }
}

long SensingSpec::period(double dt) const {
  if (!rate_hz) return 1;
  return std::max(1L, std::lround(1.0 / (*rate_hz * dt)));
}

}  // namespace piconet::estimation
