#include "common/tracking/dynamic_feedback.hpp"

#include <cmath>

#include "common/validation.hpp"

namespace piconet::tracking {

void DynamicFeedbackGains::validate() const {
  require_positive("k_p1", k_p1);
  require_positive("k_p2", k_p2);
  require_positive("k_d1", k_d1);
  require_positive("k_d2", k_d2);
  require_positive("xi_min", xi_min);
}

double guarded_xi(double xi, double xi_min) {
  if (std::abs(xi) >= xi_min) return xi;
  return std::signbit(xi) ? -xi_min : xi_min;
}

DynamicFeedbackOutput dynamic_compensator(double theta, double xi, Point r, double xi_min) {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  DynamicFeedbackOutput out;
  out.twist.v = xi;
  out.twist.omega = (r.y * c - r.x * s) / guarded_xi(xi, xi_min);
  out.a = r.x * c + r.y * s;
  return out;
}

DynamicFeedbackOutput dynamic_feedback(const Pose& actual, const DynamicFeedbackState& state,
                                       const Reference& ref, const DynamicFeedbackGains& gains) {
  const double xi = state.xi;
  const double dx = xi * std::cos(actual.theta);
  const double dy = xi * std::sin(actual.theta);
  const FlatOutput& f = ref.flat;
  const Point r{f.ddp.x + gains.k_p1 * (f.p.x - actual.x) + gains.k_d1 * (f.dp.x - dx),
                f.ddp.y + gains.k_p2 * (f.p.y - actual.y) + gains.k_d2 * (f.dp.y - dy)};
  return dynamic_compensator(actual.theta, xi, r, gains.xi_min);
}

DynamicFeedbackState step(const DynamicFeedbackState& state, const DynamicFeedbackOutput& output,
                          double dt) {
  return DynamicFeedbackState{state.xi + output.a * dt};
}

}  // namespace piconet::tracking
