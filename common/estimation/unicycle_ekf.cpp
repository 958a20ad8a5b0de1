#include "common/estimation/unicycle_ekf.hpp"

#include <cassert>
#include <cmath>

#include "common/unicycle.hpp"

namespace piconet::estimation {

namespace {

/// d sinc(h) / dh = (h cos h - sin h) / h^2; its series -h/3 + h^3/30 below 1e-3.
double sinc_derivative(double h) {
  if (std::abs(h) < 1e-3) return -h / 3.0 + h * h * h / 30.0;
  return (h * std::cos(h) - std::sin(h)) / (h * h);
}

}  // namespace

EkfState transition(const EkfState& s, double dt) {
  const Pose p = integrate(Pose{s(0), s(1), s(2)}, Twist{s(3), s(4)}, dt);
  EkfState out;
  out << p.x, p.y, p.theta, s(3), s(4);
  return out;
}

EkfCovariance transition_jacobian(const EkfState& s, double dt) {
  const double theta = s(2);
  const double v = s(3);
  const double h = 0.5 * s(4) * dt;
  const double a = theta + h;
  const double c = sinc(h);
  const double dc = sinc_derivative(h);
  const double ca = std::cos(a);
  const double sa = std::sin(a);
  EkfCovariance f = EkfCovariance::Identity();
  f(0, 2) = -v * dt * c * sa;
  f(0, 3) = dt * c * ca;
  f(0, 4) = 0.5 * v * dt * dt * (dc * ca - c * sa);
  f(1, 2) = v * dt * c * ca;
  f(1, 3) = dt * c * sa;
  f(1, 4) = 0.5 * v * dt * dt * (dc * sa + c * ca);
  f(2, 4) = dt;
  return f;
}

MeasurementVector measurement(const EkfState& s, const Pose& own, bool with_heading) {
  const RangeBearing z = measure_exact(own, Pose{s(0), s(1), s(2)}, with_heading);
  return as_vector(z);
}

MeasurementJacobian measurement_jacobian(const EkfState& s, const Pose& own, bool with_heading) {
  const double dx = s(0) - own.x;
  const double dy = s(1) - own.y;
  const double r2 = dx * dx + dy * dy;
  const double r = std::sqrt(r2);
  assert(r > 0.0);
  MeasurementJacobian hj = MeasurementJacobian::Zero(with_heading ? 3 : 2, 5);
  hj(0, 0) = dx / r;
  hj(0, 1) = dy / r;
  hj(1, 0) = -dy / r2;
  hj(1, 1) = dx / r2;
  if (with_heading) hj(2, 2) = 1.0;
  return hj;
}

MeasurementVector as_vector(const RangeBearing& z) {
  MeasurementVector out(z.heading ? 3 : 2);
  out(0) = z.range;
  out(1) = z.bearing;
  if (z.heading) out(2) = *z.heading;
  return out;
}

UnicycleEkf::UnicycleEkf(const SensingSpec& spec) : spec_(spec) {}

void UnicycleEkf::initialize(const Pose& own, const RangeBearing& z) {
  const double alpha = own.theta + z.bearing;
  const double ca = std::cos(alpha);
  const double sa = std::sin(alpha);
  s_ << own.x + z.range * ca, own.y + z.range * sa,
      z.heading ? wrap_angle(own.theta + *z.heading) : own.theta, 0.0, 0.0;
  Eigen::Matrix2d j;
  j << ca, -z.range * sa, sa, z.range * ca;
  const Eigen::Matrix2d r = Eigen::Vector2d(spec_.range_sigma * spec_.range_sigma,
                                            spec_.bearing_sigma * spec_.bearing_sigma)
                                .asDiagonal();
  p_.setZero();
  p_.topLeftCorner<2, 2>() = j * r * j.transpose();
  const double heading_sigma = z.heading ? *spec_.heading_sigma : kInitialHeadingSigma;
  p_(2, 2) = heading_sigma * heading_sigma;
  p_(3, 3) = kInitialSpeedSigma * kInitialSpeedSigma;
  p_(4, 4) = kInitialTurnRateSigma * kInitialTurnRateSigma;
  initialized_ = true;
}

void UnicycleEkf::initialize(const EkfState& s, const EkfCovariance& p) {
  s_ = s;
  p_ = p;
  initialized_ = true;
}

void UnicycleEkf::predict(double dt) {
  assert(initialized_);
  const EkfCovariance f = transition_jacobian(s_, dt);
  // The inputs are held over the step and change only between steps: the
  // random walk enters v and omega alone.
  EkfCovariance q = EkfCovariance::Zero();
  q(3, 3) = spec_.accel_sigma * spec_.accel_sigma * dt;
  q(4, 4) = spec_.angular_accel_sigma * spec_.angular_accel_sigma * dt;
  s_ = transition(s_, dt);
  p_ = f * p_ * f.transpose() + q;
}

void UnicycleEkf::update(const Pose& own, const RangeBearing& z) {
  assert(initialized_);
  // At the sensor's own position the bearing has no derivative: no update
  // (two robots in contact; the recorder reports the collision).
  if (std::hypot(s_(0) - own.x, s_(1) - own.y) < 1e-6) return;
  const bool with_heading = z.heading.has_value();
  const MeasurementJacobian hj = measurement_jacobian(s_, own, with_heading);
  MeasurementVector y = as_vector(z) - measurement(s_, own, with_heading);
  y(1) = wrap_angle(y(1));
  if (with_heading) y(2) = wrap_angle(y(2));
  MeasurementVector noise(y.size());
  noise(0) = spec_.range_sigma * spec_.range_sigma;
  noise(1) = spec_.bearing_sigma * spec_.bearing_sigma;
  if (with_heading) noise(2) = *spec_.heading_sigma * *spec_.heading_sigma;
  const auto r = noise.asDiagonal();
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3> s =
      hj * p_ * hj.transpose() + Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>(r);
  const Eigen::Matrix<double, 5, Eigen::Dynamic, 0, 5, 3> k = p_ * hj.transpose() * s.inverse();
  s_ += k * y;
  s_(2) = wrap_angle(s_(2));
  const EkfCovariance a = EkfCovariance::Identity() - k * hj;
  p_ = a * p_ * a.transpose() +
       k * Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>(r) * k.transpose();
}

formation::RobotState UnicycleEkf::estimate() const {
  return {Pose{s_(0), s_(1), wrap_angle(s_(2))}, Twist{s_(3), s_(4)}};
}

double UnicycleEkf::nees(const EkfState& truth) const {
  EkfState e = truth - s_;
  e(2) = wrap_angle(e(2));
  return e.dot(p_.ldlt().solve(e));
}

}  // namespace piconet::estimation
