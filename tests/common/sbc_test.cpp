// Separation-bearing controller: Eq. (7) against finite differences of
// Eq. (6), the closed-loop decay of the output errors, the comparison with
// the printed Eq. (42), the bearing switch of Eq. (48), validation.
#include "common/formation/sbc.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include "common/formation/relative.hpp"
#include "common/unicycle.hpp"
#include "property_test_support.hpp"
#include "validation_test_support.hpp"

namespace piconet::formation {
namespace {

using test::cases;

// A follower whose castor point is at separation l and bearing phi.
Pose follower_at(const Pose& leader, double l, double phi, double theta_f, double d) {
  return test::follower_with_castor(desired_castor_point(leader, l, phi), theta_f, d);
}

// Eq. (7) against central differences of Eq. (6) along the exact motion of
// both robots under random held inputs: the state at time h is the centre
// of the states at 0 and 2h.
TEST(SbcRelativeDynamics, Equation7MatchesFiniteDifferencesOfEquation6) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> sep(0.5, 5.0), ang(-std::numbers::pi, std::numbers::pi),
      v(-2.0, 2.0), w(-2.0, 2.0), d_dist(0.2, 1.5);
  const double h = 1e-5;
  for (int i = 0; i < cases(300); ++i) {
    const Pose leader0 = test::random_pose(rng, 5.0);
    const double d = d_dist(rng);
    const Pose follower0 = follower_at(leader0, sep(rng), ang(rng), ang(rng), d);
    const Twist u_l{v(rng), w(rng)};
    const Twist u_f{v(rng), w(rng)};
    const SeparationBearing a = separation_bearing(leader0, follower0, d);
    const SeparationBearing b =
        separation_bearing(integrate(leader0, u_l, 2 * h), integrate(follower0, u_f, 2 * h), d);
    const RobotState leader_mid{integrate(leader0, u_l, h), u_l};
    const SeparationBearingRate rate =
        sbc_relative_dynamics(leader_mid, integrate(follower0, u_f, h), u_f, d);
    const double scale = 1.0 + std::abs(rate.l_dot) + std::abs(rate.phi_dot);
    EXPECT_NEAR((b.l - a.l) / (2 * h), rate.l_dot, 1e-6 * scale);
    EXPECT_NEAR(wrap_angle(b.phi - a.phi) / (2 * h), rate.phi_dot, 1e-6 * scale);
  }
}

// The law solves G u_f = p - F u_l: put it into Eq. (7) and the outputs move
// as l' = k_1 (l_d - l), phi' = k_2 wrap(phi_d - phi), for any gamma.
TEST(Sbc, LinearisesTheOutputsExactly) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> sep(0.5, 5.0), ang(-std::numbers::pi, std::numbers::pi),
      v(-2.0, 2.0), w(-2.0, 2.0), k(0.2, 3.0);
  for (int i = 0; i < cases(500); ++i) {
    const SbcTarget target{2.0 + sep(rng), ang(rng), 1.0};
    const SbcGains gains{k(rng), k(rng)};
    const RobotState leader{test::random_pose(rng, 5.0), {v(rng), w(rng)}};
    const Pose follower = follower_at(leader.pose, sep(rng), ang(rng), ang(rng), target.d);
    const Twist u_f = sbc(leader, follower, target, gains);
    const SeparationBearingRate rate = sbc_relative_dynamics(leader, follower, u_f, target.d);
    const SeparationBearing z = separation_bearing(leader.pose, follower, target.d);
    EXPECT_NEAR(rate.l_dot, gains.k_1 * (target.l_d - z.l), 1e-9);
    EXPECT_NEAR(rate.phi_dot, gains.k_2 * wrap_angle(target.phi_d - z.phi), 1e-9);
  }
}

struct SbcClosedLoop {
  double e_l_0, e_phi_0, e_l_T, e_phi_T;
};

// Leader on held inputs (re-drawn every 0.25 s), follower on the SBC law,
// both held over each step of dt; errors at 0 and at T.
SbcClosedLoop run_sbc_closed_loop(std::uint64_t seed, double dt, double T, const SbcGains& gains) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> v(0.3, 1.5), w(-0.5, 0.5), off(-0.5, 0.5), ang(-0.4, 0.4),
      side(-std::numbers::pi, std::numbers::pi);
  const SbcTarget target{2.0, side(rng), 1.0};
  RobotState leader{test::random_pose(rng, 5.0), {v(rng), w(rng)}};
  Pose follower = follower_at(leader.pose, target.l_d + off(rng), target.phi_d + ang(rng),
                              leader.pose.theta + ang(rng), target.d);
  auto errors = [&] {
    const SeparationBearing z = separation_bearing(leader.pose, follower, target.d);
    return std::pair{target.l_d - z.l, wrap_angle(target.phi_d - z.phi)};
  };
  const auto [e_l_0, e_phi_0] = errors();
  const long steps = std::lround(T / dt);
  const long redraw = std::lround(0.25 / dt);
  for (long k = 0; k < steps; ++k) {
    if (k > 0 && k % redraw == 0) leader.twist = {v(rng), w(rng)};
    const Twist u_f = sbc(leader, follower, target, gains);
    follower = integrate(follower, u_f, dt);
    leader.pose = integrate(leader.pose, leader.twist, dt);
  }
  const auto [e_l_T, e_phi_T] = errors();
  return {e_l_0, e_phi_0, e_l_T, e_phi_T};
}

// With the leader at v_l > 0 and bounded omega_l, the errors decay as
// e(T) = e(0) exp(-k T). The inputs are held over each step, so the decay is
// exact only as dt -> 0: the deviation is O(dt) (checked below), up to about
// 3e-3 (|e(0)| + 0.1) at dt = 1e-3, T = 1 s; the tolerance is 5e-3 (|e(0)| + 0.1).
TEST(Sbc, ClosedLoopErrorsDecayExponentially) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> k(0.5, 2.0);
  const double dt = 1e-3, T = 1.0;
  for (int i = 0; i < cases(20); ++i) {
    const SbcGains gains{k(rng), k(rng)};
    const SbcClosedLoop r = run_sbc_closed_loop(100 + i, dt, T, gains);
    EXPECT_NEAR(r.e_l_T, r.e_l_0 * std::exp(-gains.k_1 * T), 5e-3 * (std::abs(r.e_l_0) + 0.1));
    EXPECT_NEAR(r.e_phi_T, r.e_phi_0 * std::exp(-gains.k_2 * T),
                5e-3 * (std::abs(r.e_phi_0) + 0.1));
  }
}

// The deviation from the exponential comes from the held inputs alone: it
// halves when dt halves (first order in dt).
TEST(Sbc, ClosedLoopDeviationIsFirstOrderInDt) {
  const SbcGains gains{1.0, 1.0};
  const double T = 1.0;
  auto deviation = [&](double dt) {
    const SbcClosedLoop r = run_sbc_closed_loop(7, dt, T, gains);
    return std::hypot(r.e_l_T - r.e_l_0 * std::exp(-T), r.e_phi_T - r.e_phi_0 * std::exp(-T));
  };
  const double coarse = deviation(2e-3);
  const double fine = deviation(1e-3);
  EXPECT_GT(coarse, 0.0);
  EXPECT_NEAR(coarse / fine, 2.0, 0.2);
}

// Eq. (6) as printed (the bearing not wrapped).
double paper_phi(const Pose& leader, const Pose& follower, double d) {
  return std::numbers::pi -
         std::atan2(follower.y + d * std::sin(follower.theta) - leader.y,
                    leader.x - follower.x - d * std::cos(follower.theta)) -
         leader.theta;
}

// Eq. (42) as printed, recomputed independently (k_b = k_1 on the
// separation, k_d = k_2 on the bearing; the raw bearing error as printed).
Twist paper_eq42(const RobotState& leader, const Pose& follower, const SbcTarget& target,
                 const SbcGains& gains) {
  const double d = target.d;
  const double l = std::hypot(leader.pose.x - follower.x - d * std::cos(follower.theta),
                              leader.pose.y - follower.y - d * std::sin(follower.theta));
  const double phi = paper_phi(leader.pose, follower, d);
  const double gamma = phi + leader.pose.theta - follower.theta;
  const double k_b = gains.k_1, k_d = gains.k_2;
  const double v_l = leader.twist.v, omega_l = leader.twist.omega;
  const double rho = (k_b * (target.l_d - l) + v_l * std::cos(phi)) / std::cos(gamma);
  const double omega_f =
      std::cos(gamma) / d *
      (k_d * l * (target.phi_d - phi) - v_l * std::sin(phi) + l * omega_l + rho * std::sin(gamma));
  const double v_f = rho - d * omega_f * std::tan(gamma);
  return {v_f, omega_f};
}

TEST(Sbc, EqualsPrintedEquation42AwayFromCosGammaZero) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> sep(0.5, 5.0), ang(-std::numbers::pi, std::numbers::pi),
      v(-2.0, 2.0), w(-2.0, 2.0), k(0.2, 3.0), small(-1.0, 1.0);
  int compared = 0;
  for (int i = 0; i < cases(500); ++i) {
    const RobotState leader{test::random_pose(rng, 5.0), {v(rng), w(rng)}};
    const Pose follower = follower_at(leader.pose, sep(rng), ang(rng), ang(rng), 1.0);
    // phi_d within 1 rad of the printed (unwrapped) phi, so that the raw
    // error of Eq. (42) and our wrapped error agree.
    const SbcTarget target{2.0 + sep(rng), paper_phi(leader.pose, follower, 1.0) + small(rng), 1.0};
    const SbcGains gains{k(rng), k(rng)};
    const SeparationBearing z = separation_bearing(leader.pose, follower, target.d);
    const double gamma = relative_heading(leader.pose, follower, z.phi);
    if (std::abs(std::cos(gamma)) < 0.1) continue;
    ++compared;
    const Twist ours = sbc(leader, follower, target, gains);
    const Twist paper = paper_eq42(leader, follower, target, gains);
    EXPECT_NEAR(ours.v, paper.v, 1e-9 * (1.0 + std::abs(paper.v)));
    EXPECT_NEAR(ours.omega, paper.omega, 1e-9 * (1.0 + std::abs(paper.omega)));
  }
  EXPECT_GT(compared, cases(500) / 2);
}

// At gamma = +-pi/2 the printed form divides by cos(gamma) ~ 1e-16; ours is
// finite, continuous there, and still linearises the outputs.
TEST(Sbc, StaysFiniteAndExactAtCosGammaZero) {
  const SbcTarget target{2.0, std::numbers::pi / 3, 1.0};
  const SbcGains gains{1.0, 1.0};
  const RobotState leader{{0.5, -1.0, 0.3}, {1.0, 0.2}};
  for (double g : {std::numbers::pi / 2, -std::numbers::pi / 2}) {
    const double phi = 1.2;
    auto at = [&](double gamma) {
      return follower_at(leader.pose, 2.5, phi, leader.pose.theta + phi - gamma, target.d);
    };
    const Pose follower = at(g);
    const Twist u = sbc(leader, follower, target, gains);
    EXPECT_TRUE(std::isfinite(u.v) && std::isfinite(u.omega));
    const Twist paper = paper_eq42(leader, follower, target, gains);
    EXPECT_TRUE(!std::isfinite(paper.v) || std::abs(paper.v) > 1e3 ||
                std::abs(paper.v - u.v) > 1e-6)
        << "the printed form is expected to lose accuracy at cos(gamma) = 0";
    const SeparationBearingRate rate = sbc_relative_dynamics(leader, follower, u, target.d);
    const SeparationBearing z = separation_bearing(leader.pose, follower, target.d);
    EXPECT_NEAR(rate.l_dot, gains.k_1 * (target.l_d - z.l), 1e-9);
    EXPECT_NEAR(rate.phi_dot, gains.k_2 * wrap_angle(target.phi_d - z.phi), 1e-9);
    for (double eps : {1e-7, -1e-7}) {
      const Twist near = sbc(leader, at(g + eps), target, gains);
      EXPECT_NEAR(near.v, u.v, 1e-5);
      EXPECT_NEAR(near.omega, u.omega, 1e-5);
    }
  }
}

// Eq. (48): phi_d jumps from pi/3 to pi + pi/3 (a bearing error of pi,
// through the wrap of phi at +-pi). The wrapped error decays as
// pi exp(-k_2 t) in magnitude and the formation settles on the new side.
TEST(Sbc, BearingSwitchOfEquation48ConvergesThroughTheWrap) {
  const SbcGains gains{1.0, 1.0};
  SbcTarget target{2.0, std::numbers::pi / 3, 1.0};
  RobotState leader{{0.0, 0.0, 0.0}, {1.0, 0.1}};
  Pose follower = follower_at(leader.pose, target.l_d, target.phi_d, 0.0, target.d);
  target.phi_d = std::numbers::pi + std::numbers::pi / 3;
  const double dt = 1e-3;
  double e_phi_at_2 = 0.0;
  double min_l = 1e9;
  const long steps = 12000;
  for (long k = 0; k < steps; ++k) {
    const SeparationBearing z = separation_bearing(leader.pose, follower, target.d);
    min_l = std::min(min_l, z.l);
    if (k == 2000) e_phi_at_2 = wrap_angle(target.phi_d - z.phi);
    const Twist u_f = sbc(leader, follower, target, gains);
    follower = integrate(follower, u_f, dt);
    leader.pose = integrate(leader.pose, leader.twist, dt);
  }
  const SeparationBearing z = separation_bearing(leader.pose, follower, target.d);
  EXPECT_NEAR(std::abs(e_phi_at_2), std::numbers::pi * std::exp(-2.0), 1e-2);
  EXPECT_NEAR(z.l, target.l_d, 1e-3);
  EXPECT_NEAR(wrap_angle(target.phi_d - z.phi), 0.0, 1e-3);
  EXPECT_GT(min_l, target.l_d - 1e-2);  // the castor point swings round at l ~ l_d
}

// The half-turn rule: a bearing error within kHalfTurnTolerance of +-pi is
// taken positive, whichever side of pi the rounding residual falls on.
TEST(Sbc, BearingErrorOfAHalfTurnIsAlwaysPositive) {
  EXPECT_NEAR(kHalfTurnThreshold, -3.141592652589793, 0.0);
  const double phi = std::numbers::pi / 3;
  for (double residual : {0.0, 1e-14, -1e-14, 4e-10, -4e-10, 9.9e-10, -9.9e-10}) {
    const double e = bearing_error(phi + std::numbers::pi + residual, phi);
    EXPECT_GT(e, std::numbers::pi - 1e-9) << residual;
    EXPECT_LE(e, std::numbers::pi + 1e-9) << residual;
    EXPECT_NEAR(e, std::numbers::pi + residual, 1e-14) << residual;
    // The same turn from the other side of the wrap: phi_d - phi near -pi.
    const double e_minus = bearing_error(phi - std::numbers::pi + residual, phi);
    EXPECT_NEAR(e_minus, std::numbers::pi + residual, 1e-14) << residual;
  }
  // Exactly pi stays pi (wrap_angle's (-pi, pi]); -pi + 1e-9 exactly is
  // within the tolerance, the next double above it is not.
  EXPECT_NEAR(bearing_error(std::numbers::pi, 0.0), std::numbers::pi, 0.0);
  EXPECT_NEAR(bearing_error(kHalfTurnThreshold, 0.0), kHalfTurnThreshold + 2 * std::numbers::pi,
              0.0);
  const double outside = std::nextafter(kHalfTurnThreshold, 0.0);
  EXPECT_NEAR(bearing_error(outside, 0.0), outside, 0.0);
  EXPECT_NEAR(bearing_error(-std::numbers::pi + 2e-9, 0.0), -std::numbers::pi + 2e-9, 1e-15);
  EXPECT_NEAR(bearing_error(std::numbers::pi - 2e-9, 0.0), std::numbers::pi - 2e-9, 1e-15);
  // Away from +-pi it is the wrapped difference.
  EXPECT_NEAR(bearing_error(0.5, -0.25), 0.75, 1e-15);
  EXPECT_NEAR(bearing_error(3.0, -3.0), 6.0 - 2 * std::numbers::pi, 1e-15);
}

// Eq. (48) from a converged formation: phi_d = phi + pi +- 1e-14 gives the
// same command (the follower swings the positive way both times) and the
// bearing then rises through the wrap, never falls.
TEST(Sbc, BearingSwitchByPiTurnsThePositiveWayWhicheverTheResidual) {
  const SbcGains gains{1.0, 1.0};
  const RobotState leader0{{0.0, 0.0, 0.0}, {1.0, 0.1}};
  const Pose follower0 = follower_at(leader0.pose, 2.0, std::numbers::pi / 3, 0.0, 1.0);
  const double phi0 = separation_bearing(leader0.pose, follower0, 1.0).phi;
  const Twist plus = sbc(leader0, follower0, {2.0, phi0 + std::numbers::pi + 1e-14, 1.0}, gains);
  const Twist minus = sbc(leader0, follower0, {2.0, phi0 + std::numbers::pi - 1e-14, 1.0}, gains);
  EXPECT_NEAR(plus.v, minus.v, 1e-12);
  EXPECT_NEAR(plus.omega, minus.omega, 1e-12);
  for (double residual : {1e-14, -1e-14}) {
    RobotState leader = leader0;
    Pose follower = follower0;
    const SbcTarget target{2.0, phi0 + std::numbers::pi + residual, 1.0};
    const double dt = 1e-3;
    // Unwrapped bearing change: it rises by pi in the positive direction.
    double swept = 0.0;
    double previous = phi0;
    for (long k = 0; k < 12000; ++k) {
      follower = integrate(follower, sbc(leader, follower, target, gains), dt);
      leader.pose = integrate(leader.pose, leader.twist, dt);
      const double phi = separation_bearing(leader.pose, follower, target.d).phi;
      const double step = wrap_angle(phi - previous);
      EXPECT_GT(step, -1e-9) << residual << " at step " << k;
      swept += step;
      previous = phi;
    }
    EXPECT_NEAR(swept, std::numbers::pi, 1e-3) << residual;
  }
}

TEST(SbcGains, ValidateNamesFieldValueAndRule) {
  EXPECT_NO_THROW((SbcGains{1.0, 2.0}.validate()));
  EXPECT_EQ(piconet::test::error_message([] {
              SbcGains{-1.0, 1.0}.validate();
            }),
            "k_1 = -1: must be > 0");
  EXPECT_EQ(piconet::test::error_message([] {
              SbcGains{1.0, 0.0}.validate();
            }),
            "k_2 = 0: must be > 0");
  EXPECT_EQ(piconet::test::error_message([] {
              SbcGains{1.0, NAN}.validate();
            }),
            "k_2 = nan: must be > 0");
  EXPECT_EQ(piconet::test::error_message([] {
              SbcGains{INFINITY, 1.0}.validate();
            }),
            "k_1 = inf: must be finite");
}

TEST(SbcTarget, ValidateNamesFieldValueAndRule) {
  EXPECT_NO_THROW((SbcTarget{2.0, std::numbers::pi / 3, 1.0}.validate()));  // Eq. (47): l_d = 2d
  EXPECT_EQ(piconet::test::error_message([] {
              SbcTarget{1.5, 0.0, 1.0}.validate();
            }),
            "l_d = 1.5: must be >= 2 d = 2 (collision limit of paper section 2)");
  EXPECT_EQ(piconet::test::error_message([] {
              SbcTarget{2.0, 0.0, 0.0}.validate();
            }),
            "d = 0: must be > 0");
  EXPECT_EQ(piconet::test::error_message([] {
              SbcTarget{2.0, 0.0, -0.5}.validate();
            }),
            "d = -0.5: must be > 0");
  EXPECT_EQ(piconet::test::error_message([] {
              SbcTarget{INFINITY, 0.0, 1.0}.validate();
            }),
            "l_d = inf: must be finite");
  EXPECT_EQ(piconet::test::error_message([] {
              SbcTarget{2.0, NAN, 1.0}.validate();
            }),
            "phi_d = nan: must be finite");
}

}  // namespace
}  // namespace piconet::formation
