#pragma once
// Linearization of the error model (Kanayama et al.), paper Eq. (24).
#include "common/feedforward.hpp"
#include "common/pose.hpp"

namespace piconet::tracking {

struct ErrorModelGains {
  double K_x = 10.0;      ///< > 0 [1/s] (Table 1)
  double K_y = 0.0064;    ///< > 0 [1/m^2]
  double K_theta = 0.16;  ///< > 0 [1/m]
  void validate() const;
};

Twist error_model_linearization(const Pose& actual, const Reference& ref,
                                const ErrorModelGains& gains);

}  // namespace piconet::tracking
