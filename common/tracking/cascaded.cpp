#include "common/tracking/cascaded.hpp"

#include <cmath>

#include "common/tracking/tracking_error.hpp"
#include "common/validation.hpp"

namespace piconet::tracking {

void CascadedGains::validate() const {
  require_positive("c_1", c_1);
  require_positive("c_2", c_2);
  require_greater("c_3", c_3, -1.0);
}

Twist cascaded(const Pose& actual, const Reference& ref, const CascadedGains& gains) {
  const TrackingError e = tracking_error(actual, ref);
  const double heading_term = gains.use_sin_e3 ? std::sin(e.e_3) : e.e_3;
  return Twist{ref.v_d + gains.c_2 * e.e_1 - gains.c_3 * ref.omega_d * e.e_2,
               ref.omega_d + gains.c_1 * heading_term};
}

}  // namespace piconet::tracking
