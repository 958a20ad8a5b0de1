#pragma once
// Cascaded systems controller (Lefeber et al.), paper Eq. (22) and Eq. (23).
#include "common/feedforward.hpp"
#include "common/pose.hpp"

namespace piconet::tracking {

struct CascadedGains {
  double c_1 = 216.9;   ///< > 0 [1/s] (Table 1)
  double c_2 = 1.355;   ///< > 0 [1/s]
  double c_3 = -0.414;  ///< > -1
  bool use_sin_e3 = false;  ///< false: Eq. (22), true: Eq. (23)
  void validate() const;
};

Twist cascaded(const Pose& actual, const Reference& ref, const CascadedGains& gains);

}  // namespace piconet::tracking
