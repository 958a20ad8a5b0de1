#include "common/tracking/error_model_linearization.hpp"

#include <cmath>

#include "common/tracking/tracking_error.hpp"
#include "common/validation.hpp"

namespace piconet::tracking {

void ErrorModelGains::validate() const {
  require_positive("K_x", K_x);
  require_positive("K_y", K_y);
  require_positive("K_theta", K_theta);
}

Twist error_model_linearization(const Pose& actual, const Reference& ref,
                                const ErrorModelGains& gains) {
  const TrackingError e = tracking_error(actual, ref);
  return Twist{ref.v_d * std::cos(e.e_3) + gains.K_x * e.e_1,
               ref.omega_d + ref.v_d * (gains.K_y * e.e_2 + gains.K_theta * std::sin(e.e_3))};
}

}  // namespace piconet::tracking
