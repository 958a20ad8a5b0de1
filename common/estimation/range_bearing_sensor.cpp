#include "common/estimation/range_bearing_sensor.hpp"

#include <cmath>
#include <numbers>

#include "common/link/seeded_uniform.hpp"

namespace piconet::estimation {

RangeBearing measure_exact(const Pose& own, const Pose& target, bool with_heading) {
  const double dx = target.x - own.x;
  const double dy = target.y - own.y;
  RangeBearing z;
  z.range = std::hypot(dx, dy);
  z.bearing = wrap_angle(std::atan2(dy, dx) - own.theta);
  if (with_heading) z.heading = wrap_angle(target.theta - own.theta);
  return z;
}

double standard_normal(std::uint64_t stream, long k, std::size_t n, int j) {
  using link::mix_seed;
  const std::uint64_t base =
      mix_seed(mix_seed(stream ^ mix_seed(static_cast<std::uint64_t>(k))) ^
               mix_seed((static_cast<std::uint64_t>(n) << 8) | static_cast<std::uint64_t>(j)));
  // Two uniforms in (0, 1]: 53 bits each, plus one ulp of 2^-53 so log() is finite.
  const double u1 = (static_cast<double>(mix_seed(base) >> 11) + 1.0) * 0x1.0p-53;
  const double u2 = static_cast<double>(mix_seed(base ^ 0xD1B54A32D192ED03ULL) >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

std::uint64_t sensor_stream(std::uint64_t seed, std::string_view follower) {
  std::uint64_t h = 0xCBF29CE484222325ULL;  // FNV-1a 64
  for (const char c : follower) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001B3ULL;
  }
  return link::mix_seed(seed ^ link::mix_seed(h));
}

RangeBearingSensor::RangeBearingSensor(const SensingSpec& spec, std::string_view follower,
                                       double dt)
    : spec_(spec), stream_(sensor_stream(spec.seed, follower)), period_(spec.period(dt)) {}

RangeBearing RangeBearingSensor::measure(long k, std::size_t n, const Pose& own,
                                         const Pose& target) const {
  RangeBearing z = measure_exact(own, target, spec_.heading_sigma.has_value());
  z.range += spec_.range_sigma * standard_normal(stream_, k, n, 0);
  z.bearing = wrap_angle(z.bearing + spec_.bearing_sigma * standard_normal(stream_, k, n, 1));
  if (z.heading) {
    z.heading = wrap_angle(*z.heading + *spec_.heading_sigma * standard_normal(stream_, k, n, 2));
  }
  return z;
}

}  // namespace piconet::estimation
