#pragma once
// Approximate linearization, paper Eq. (21) with gains of Eq. (15).
#include "common/feedforward.hpp"
#include "common/pose.hpp"

namespace piconet::tracking {

struct ApproximateLinearizationGains {
  double zeta = 0.5;  ///< damping, > 0 (Table 1)
  double b = 2.0;     ///< [1/m^2] > 0 (Table 1)
  /// Throws std::invalid_argument naming the field and the rule.
  void validate() const;
};

Twist approximate_linearization(const Pose& actual, const Reference& ref,
                                const ApproximateLinearizationGains& gains);

}  // namespace piconet::tracking
