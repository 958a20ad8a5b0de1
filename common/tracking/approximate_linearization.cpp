#include "common/tracking/approximate_linearization.hpp"

#include <cmath>

#include "common/tracking/tracking_error.hpp"
#include "common/validation.hpp"

namespace piconet::tracking {

void ApproximateLinearizationGains::validate() const {
  require_positive("zeta", zeta);
  require_positive("b", b);
}

Twist approximate_linearization(const Pose& actual, const Reference& ref,
                                const ApproximateLinearizationGains& gains) {
  const TrackingError e = tracking_error(actual, ref);
  const double a = std::sqrt(ref.omega_d * ref.omega_d + gains.b * ref.v_d * ref.v_d);
  const double k_1 = 2.0 * gains.zeta * a;
  const double k_3 = k_1;
  return Twist{ref.v_d * std::cos(e.e_3) + k_1 * e.e_1,
               ref.omega_d + gains.b * ref.v_d * e.e_2 + k_3 * e.e_3};
}

}  // namespace piconet::tracking
