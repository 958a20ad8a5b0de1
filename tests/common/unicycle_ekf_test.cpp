// The observer of a followed robot (common/estimation/): its Jacobians against
// finite differences, the sensor's seeded noise, and the filter's convergence
// and consistency (NEES, 3-sigma) on a leader driving a known path.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "common/estimation/follower_observer.hpp"
#include "common/estimation/range_bearing_sensor.hpp"
#include "common/estimation/unicycle_ekf.hpp"
#include "common/unicycle.hpp"

namespace piconet::estimation {
namespace {

EkfState state_of(double x, double y, double theta, double v, double omega) {
  EkfState s;
  s << x, y, theta, v, omega;
  return s;
}

TEST(UnicycleEkf, TransitionJacobianMatchesFiniteDifferences) {
  const double dt = 0.05;
  for (const EkfState& s : {state_of(1.0, -2.0, 0.3, 0.7, 0.4), state_of(0.0, 0.0, -2.9, 1.5, 0.0),
                            state_of(3.0, 1.0, 2.0, -0.4, -3.0), state_of(0, 0, 1.0, 0.2, 1e-7)}) {
    const EkfCovariance f = transition_jacobian(s, dt);
    for (int j = 0; j < 5; ++j) {
      const double h = 1e-6;
      EkfState plus = s, minus = s;
      plus(j) += h;
      minus(j) -= h;
      EkfState diff = transition(plus, dt) - transition(minus, dt);
      diff(2) = wrap_angle(diff(2));
      diff /= 2 * h;
      for (int i = 0; i < 5; ++i) {
        EXPECT_NEAR(f(i, j), diff(i), 1e-8) << "df_" << i << "/ds_" << j;
      }
    }
  }
}

TEST(UnicycleEkf, MeasurementJacobianMatchesFiniteDifferences) {
  const Pose own{0.5, -1.0, 0.8};
  for (const EkfState& s : {state_of(2.0, 1.0, 0.3, 0.7, 0.4), state_of(-1.0, -3.0, 3.0, 0, 0)}) {
    const MeasurementJacobian hj = measurement_jacobian(s, own, true);
    ASSERT_EQ(hj.rows(), 3);
    for (int j = 0; j < 5; ++j) {
      const double h = 1e-6;
      EkfState plus = s, minus = s;
      plus(j) += h;
      minus(j) -= h;
      MeasurementVector diff = measurement(plus, own, true) - measurement(minus, own, true);
      diff(1) = wrap_angle(diff(1));
      diff(2) = wrap_angle(diff(2));
      diff /= 2 * h;
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(hj(i, j), diff(i), 1e-8) << "dh_" << i << "/ds_" << j;
    }
    EXPECT_EQ(measurement_jacobian(s, own, false).rows(), 2);
  }
}

TEST(UnicycleEkf, TransitionIsTheRobotsExactArc) {
  const EkfState s = state_of(1.0, 2.0, 0.5, 0.3, 0.2);
  const EkfState next = transition(s, 0.1);
  const Pose p = integrate(Pose{1.0, 2.0, 0.5}, Twist{0.3, 0.2}, 0.1);
  EXPECT_EQ(next(0), p.x);
  EXPECT_EQ(next(1), p.y);
  EXPECT_EQ(next(2), p.theta);
  EXPECT_EQ(next(3), 0.3);
  EXPECT_EQ(next(4), 0.2);
}

TEST(RangeBearingSensor, NoiseIsSeededStandardNormalAndPerFollower) {
  SensingSpec spec;
  spec.seed = 7;
  const RangeBearingSensor a(spec, "f1", 0.01), b(spec, "f1", 0.01), c(spec, "f2", 0.01);
  const Pose own{0, 0, 0.3}, target{2, 1, 0.1};
  const RangeBearing za = a.measure(12, 0, own, target), zb = b.measure(12, 0, own, target);
  EXPECT_EQ(za.range, zb.range);
  EXPECT_EQ(za.bearing, zb.bearing);
  EXPECT_NE(za.range, c.measure(12, 0, own, target).range);
  EXPECT_NE(za.range, a.measure(13, 0, own, target).range);
  EXPECT_NE(za.range, a.measure(12, 1, own, target).range);
  // Mean 0, variance 1 over many draws (4 sigma of the sample statistics).
  const int count = 40000;
  double sum = 0, sum2 = 0;
  const std::uint64_t stream = sensor_stream(3, "f1");
  for (int k = 0; k < count; ++k) {
    const double n = standard_normal(stream, k, 0, 0);
    sum += n;
    sum2 += n * n;
  }
  EXPECT_NEAR(sum / count, 0.0, 4.0 / std::sqrt(count));
  EXPECT_NEAR(sum2 / count, 1.0, 4.0 * std::sqrt(2.0 / count));
}

TEST(RangeBearingSensor, RateMeasuresEveryPeriod) {
  SensingSpec spec;
  spec.rate_hz = 20.0;
  EXPECT_EQ(spec.period(0.01), 5);
  const RangeBearingSensor s(spec, "f1", 0.01);
  EXPECT_TRUE(s.measures_at(0));
  EXPECT_FALSE(s.measures_at(4));
  EXPECT_TRUE(s.measures_at(5));
  spec.rate_hz = 30.0;
  EXPECT_THROW(spec.check_rate(0.01), std::invalid_argument);
  spec.rate_hz = 200.0;
  EXPECT_THROW(spec.check_rate(0.01), std::invalid_argument);
  spec.rate_hz.reset();
  spec.range_sigma = -1;
  try {
    spec.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "range_sigma = -1: must be > 0");
  }
}

/// A leader on a known path: a speed and turn rate that vary smoothly,
/// v = 0.3 + 0.1 sin(0.2 t), omega = 0.25 sin(0.1 t), integrated exactly.
/// The observer at a follower that stays 2 m behind and to the side of it.
struct ObserverRun {
  std::vector<double> nees;            ///< per step
  std::vector<double> position_error;  ///< per step [m]
  std::vector<double> speed_error, turn_error, heading_error;
  int outside_3sigma = 0, checks = 0;
};

ObserverRun run_observer(std::uint64_t seed, bool with_heading, double duration, double dt) {
  SensingSpec spec;
  spec.mode = SensingMode::kObserved;
  spec.seed = seed;
  spec.range_sigma = 0.02;
  spec.bearing_sigma = 0.01;
  if (with_heading) spec.heading_sigma = 0.05;
  spec.accel_sigma = 0.05;
  spec.angular_accel_sigma = 0.05;
  FollowerObserver obs(spec, "f1", 1, dt);
  Pose leader{0, 0, 0};
  Twist held{};  // the twist that moved the leader over the last step
  ObserverRun run;
  const long steps = std::lround(duration / dt);
  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    const Pose own{leader.x - 2.0 * std::cos(leader.theta) + 1.0 * std::sin(leader.theta),
                   leader.y - 2.0 * std::sin(leader.theta) - 1.0 * std::cos(leader.theta),
                   leader.theta + 0.2};
    obs.step(k, own, std::span<const Pose>(&leader, 1));
    if (k > 0) {
      const UnicycleEkf& f = obs.filter(0);
      EkfState truth;
      truth << leader.x, leader.y, leader.theta, held.v, held.omega;
      run.nees.push_back(f.nees(truth));
      EkfState e = truth - f.state();
      e(2) = wrap_angle(e(2));
      run.position_error.push_back(std::hypot(e(0), e(1)));
      run.heading_error.push_back(std::abs(e(2)));
      run.speed_error.push_back(std::abs(e(3)));
      run.turn_error.push_back(std::abs(e(4)));
      for (int i = 0; i < 5; ++i) {
        ++run.checks;
        if (std::abs(e(i)) > 3.0 * std::sqrt(f.covariance()(i, i))) ++run.outside_3sigma;
      }
    }
    held = Twist{0.3 + 0.1 * std::sin(0.2 * t), 0.25 * std::sin(0.1 * t)};
    leader = integrate(leader, held, dt);
  }
  return run;
}

double max_after(const std::vector<double>& v, std::size_t from) {
  double m = 0;
  for (std::size_t i = from; i < v.size(); ++i) m = std::max(m, v[i]);
  return m;
}

TEST(UnicycleEkf, ReproducibleFromItsSeed) {
  const ObserverRun a = run_observer(11, false, 5.0, 0.01), b = run_observer(11, false, 5.0, 0.01);
  const ObserverRun c = run_observer(12, false, 5.0, 0.01);
  EXPECT_EQ(a.position_error, b.position_error);
  EXPECT_EQ(a.nees, b.nees);
  EXPECT_NE(a.position_error, c.position_error);
}

// Convergence on the known path: after 10 s the estimate is within these
// bounds at every step of every seed (the largest errors measured over the 20
// seeds are about 2/3 of them): position 3 cm, speed 0.08 m/s, turn rate
// 0.15 rad/s, heading 0.15 rad from range and bearing only (observable from
// the path's direction alone) and 0.05 rad with the heading measured. Against
// the filter's own covariance: at most 1 % of the error components beyond 3
// sigma (0.27 % for a Gaussian), and a mean NEES below 6.5 (not
// overconfident; its 5 degrees of freedom give 5 for a consistent filter). The
// path's inputs are smooth, not the model's random walk, so the filter is
// conservative here (NEES about 2.7); the random-walk test below checks NEES = 5.
void check_convergence(bool with_heading) {
  const double dt = 0.01;
  const std::size_t burn_in = 1000;  // 10 s
  double nees_sum = 0;
  long nees_count = 0;
  int outside = 0, checks = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const ObserverRun run = run_observer(seed, with_heading, 60.0, dt);
    EXPECT_LT(max_after(run.position_error, burn_in), 0.03) << "seed " << seed;
    EXPECT_LT(max_after(run.heading_error, burn_in), with_heading ? 0.05 : 0.15) << "seed " << seed;
    EXPECT_LT(max_after(run.speed_error, burn_in), 0.08) << "seed " << seed;
    EXPECT_LT(max_after(run.turn_error, burn_in), 0.15) << "seed " << seed;
    for (std::size_t i = burn_in; i < run.nees.size(); ++i) nees_sum += run.nees[i];
    nees_count += static_cast<long>(run.nees.size() - burn_in);
    outside += run.outside_3sigma;
    checks += run.checks;
  }
  const double mean_nees = nees_sum / static_cast<double>(nees_count);
  EXPECT_LT(mean_nees, 6.5);
  EXPECT_LT(static_cast<double>(outside) / checks, 0.01);
  std::printf("mean NEES %.3f, outside 3 sigma %.4f\n", mean_nees,
              static_cast<double>(outside) / checks);
}

TEST(UnicycleEkf, ConvergesFromRangeAndBearing) { check_convergence(false); }

TEST(UnicycleEkf, ConvergesWithHeading) { check_convergence(true); }

// Consistency where the filter's model is the truth: the followed robot's
// speed and turn rate are random walks of the filter's own process noise
// (v_k+1 = v_k + accel_sigma sqrt(dt) n), driven by a seeded generator apart
// from the sensor's. Over 50 seeds x 40 s (after 10 s) the mean NEES must be
// within 5 +- 15 % (the samples are correlated in time, so the interval is
// wider than the chi-square one of independent samples; we measured 5.44, the
// first-order linearisation's slight overconfidence), and at most 1 % of the
// components beyond 3 sigma (measured 0.31 %, 0.27 % for a Gaussian).
TEST(UnicycleEkf, ConsistentWhenTheModelIsTheTruth) {
  const double dt = 0.01;
  SensingSpec spec;
  spec.mode = SensingMode::kObserved;
  spec.accel_sigma = 0.1;
  spec.angular_accel_sigma = 0.1;
  double nees_sum = 0;
  long count = 0;
  int outside = 0, checks = 0;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    spec.seed = seed;
    FollowerObserver obs(spec, "f1", 1, dt);
    const std::uint64_t inputs = sensor_stream(seed, "the leader's inputs");
    Pose leader{0, 0, 0};
    Twist twist{0.3, 0.0};
    for (long k = 0; k <= 5000; ++k) {
      const Pose own{leader.x - 2.0 * std::cos(leader.theta),
                     leader.y - 2.0 * std::sin(leader.theta) - 1.0, leader.theta};
      obs.step(k, own, std::span<const Pose>(&leader, 1));
      if (k >= 1000) {
        const UnicycleEkf& f = obs.filter(0);
        EkfState truth;
        truth << leader.x, leader.y, leader.theta, twist.v, twist.omega;
        nees_sum += f.nees(truth);
        ++count;
        EkfState e = truth - f.state();
        e(2) = wrap_angle(e(2));
        for (int i = 0; i < 5; ++i) {
          ++checks;
          if (std::abs(e(i)) > 3.0 * std::sqrt(f.covariance()(i, i))) ++outside;
        }
      }
      leader = integrate(leader, twist, dt);
      twist.v += spec.accel_sigma * std::sqrt(dt) * standard_normal(inputs, k, 0, 0);
      twist.omega += spec.angular_accel_sigma * std::sqrt(dt) * standard_normal(inputs, k, 0, 1);
    }
  }
  const double mean_nees = nees_sum / static_cast<double>(count);
  std::printf("mean NEES %.3f, outside 3 sigma %.4f\n", mean_nees,
              static_cast<double>(outside) / checks);
  EXPECT_GT(mean_nees, 4.25);
  EXPECT_LT(mean_nees, 5.75);
  EXPECT_LT(static_cast<double>(outside) / checks, 0.01);
}

TEST(FollowerObserver, WhichStatesTheLawTakes) {
  SensingSpec spec;
  FollowerObserver communicated(spec, "f", 1, 0.01);
  EXPECT_FALSE(communicated.uses_estimate(std::nullopt));
  EXPECT_FALSE(communicated.uses_estimate(StaleAction::kBrake));
  spec.mode = SensingMode::kObserved;
  FollowerObserver observed(spec, "f", 1, 0.01);
  EXPECT_TRUE(observed.uses_estimate(std::nullopt));
  EXPECT_TRUE(observed.uses_estimate(StaleAction::kFresh));
  spec.mode = SensingMode::kFused;
  FollowerObserver fused(spec, "f", 1, 0.01);
  EXPECT_FALSE(fused.uses_estimate(std::nullopt));
  EXPECT_FALSE(fused.uses_estimate(StaleAction::kFresh));
  EXPECT_TRUE(fused.uses_estimate(StaleAction::kHold));
  EXPECT_TRUE(fused.uses_estimate(StaleAction::kWaiting));
}

}  // namespace
}  // namespace piconet::estimation
