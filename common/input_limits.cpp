#include "common/input_limits.hpp"

#include <algorithm>
#include <cmath>

#include "common/validation.hpp"

namespace piconet {

void InputLimits::validate() const {
  if (v_max) require_positive("v_max", *v_max);
  if (omega_max) require_positive("omega_max", *omega_max);
}

Twist saturate(const Twist& u, const InputLimits& limits) {
  double s = 1.0;
  if (limits.v_max && std::abs(u.v) > *limits.v_max) s = *limits.v_max / std::abs(u.v);
  if (limits.omega_max && std::abs(u.omega) > *limits.omega_max) {
    s = std::min(s, *limits.omega_max / std::abs(u.omega));
  }
  if (s == 1.0) return u;
  Twist out{s * u.v, s * u.omega};
  if (limits.v_max) out.v = std::clamp(out.v, -*limits.v_max, *limits.v_max);
  if (limits.omega_max) out.omega = std::clamp(out.omega, -*limits.omega_max, *limits.omega_max);
  return out;
}

}  // namespace piconet
