// Separation-separation controller: Eq. (9) against finite differences of
// Eq. (8), the closed-loop decay of both separations, the comparison with
// the printed Eq. (43), the guard at sin(gamma_1 - gamma_2) = 0, validation.
#include "common/formation/ssc.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>

#include "common/formation/relative.hpp"
#include "common/unicycle.hpp"
#include "property_test_support.hpp"
#include "validation_test_support.hpp"

namespace piconet::formation {
namespace {

using test::cases;
using test::follower_with_castor;

// Robots 1 and 2 seen from a castor point c: robot i at distance l_i in the
// direction a_i + pi (so the direction from robot i to c is a_i).
struct Layout {
  Pose r1, r2, follower;
};
Layout layout(Point c, double l_1, double a_1, double l_2, double a_2, double th_1, double th_2,
              double th_f, double d) {
  return {{c.x - l_1 * std::cos(a_1), c.y - l_1 * std::sin(a_1), th_1},
          {c.x - l_2 * std::cos(a_2), c.y - l_2 * std::sin(a_2), th_2},
          follower_with_castor(c, th_f, d)};
}

TEST(SscRelativeDynamics, Equation9MatchesFiniteDifferencesOfEquation8) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> v(-2.0, 2.0), w(-2.0, 2.0), d_dist(0.2, 1.5),
      ang(-std::numbers::pi, std::numbers::pi);
  const double h = 1e-5;
  for (int i = 0; i < cases(300); ++i) {
    const RobotState r1{test::random_pose(rng, 5.0), {v(rng), w(rng)}};
    const RobotState r2{test::random_pose(rng, 5.0), {v(rng), w(rng)}};
    const double d = d_dist(rng);
    const Pose f = follower_with_castor({v(rng), v(rng)}, ang(rng), d);
    const Twist u_f{v(rng), w(rng)};
    const SscRelative a = ssc_relative(r1.pose, r2.pose, f, d);
    const SscRelative b =
        ssc_relative(integrate(r1.pose, r1.twist, 2 * h), integrate(r2.pose, r2.twist, 2 * h),
                     integrate(f, u_f, 2 * h), d);
    const RobotState r1_mid{integrate(r1.pose, r1.twist, h), r1.twist};
    const RobotState r2_mid{integrate(r2.pose, r2.twist, h), r2.twist};
    const SeparationRates rate =
        ssc_relative_dynamics(r1_mid, r2_mid, integrate(f, u_f, h), u_f, d);
    EXPECT_NEAR((b.l_1 - a.l_1) / (2 * h), rate.l_1_dot, 1e-6 * (1.0 + std::abs(rate.l_1_dot)));
    EXPECT_NEAR((b.l_2 - a.l_2) / (2 * h), rate.l_2_dot, 1e-6 * (1.0 + std::abs(rate.l_2_dot)));
  }
}

// Away from the guard the law solves Eq. (9) for l_i' = k_i (l_id - l_i).
TEST(Ssc, LinearisesBothSeparationsExactly) {
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> v(-2.0, 2.0), w(-2.0, 2.0), k(0.2, 3.0), sep(0.5, 4.0);
  int checked = 0;
  for (int i = 0; i < cases(500); ++i) {
    const RobotState r1{test::random_pose(rng, 5.0), {v(rng), w(rng)}};
    const RobotState r2{test::random_pose(rng, 5.0), {v(rng), w(rng)}};
    const SscTarget target{2.0 + sep(rng), 2.0 + sep(rng), 1.0, 1e-3};
    const SscGains gains{k(rng), k(rng)};
    const Pose f = test::random_pose(rng, 5.0);
    const SscRelative z = ssc_relative(r1.pose, r2.pose, f, target.d);
    if (std::abs(std::sin(z.gamma_2 - z.gamma_1)) < 0.05) continue;
    ++checked;
    const Twist u_f = ssc(r1, r2, f, target, gains);
    const SeparationRates rate = ssc_relative_dynamics(r1, r2, f, u_f, target.d);
    const double scale = 1.0 + std::abs(u_f.v) + std::abs(u_f.omega);
    EXPECT_NEAR(rate.l_1_dot, gains.k_1 * (target.l_1d - z.l_1), 1e-10 * scale);
    EXPECT_NEAR(rate.l_2_dot, gains.k_2 * (target.l_2d - z.l_2), 1e-10 * scale);
  }
  EXPECT_GT(checked, cases(500) / 2);
}

struct SscClosedLoop {
  double e_1_0, e_2_0, e_1_T, e_2_T;
};

// Robot 1 on random held inputs (v_1 > 0, bounded omega_1), re-drawn every
// 0.25 s; robot 2 on inputs within +-0.02 of robot 1's, so the pair keeps
// nearly the distance 2 sqrt 3 of the Eq. (49) triangle (the desired
// castor point sees them 120 deg apart, sin(gamma_2 - gamma_1) ~ 0.87);
// the follower on the SSC law, its castor point up to 0.4 m off in x and y.
SscClosedLoop run_ssc_closed_loop(std::uint64_t seed, double dt, double T, const SscGains& gains) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> v(0.3, 1.5), w(-0.5, 0.5), off(-0.4, 0.4), ang(-0.3, 0.3),
      heading(-std::numbers::pi, std::numbers::pi), dv(-0.02, 0.02);
  const SscTarget target{2.0, 2.0, 1.0, 1e-3};
  const double th = heading(rng);
  // The desired castor point (origin) at bearing 240 deg from robot 1 and
  // 120 deg from robot 2, both robots heading th.
  const Layout lay = layout({0.0, 0.0}, target.l_1d, th + 4 * std::numbers::pi / 3, target.l_2d,
                            th + 2 * std::numbers::pi / 3, th, th, th, target.d);
  RobotState r1{lay.r1, {v(rng), w(rng)}};
  RobotState r2{lay.r2, {r1.twist.v + dv(rng), r1.twist.omega + dv(rng)}};
  Pose f = follower_with_castor({off(rng), off(rng)}, th + ang(rng), target.d);
  auto errors = [&] {
    const SscRelative z = ssc_relative(r1.pose, r2.pose, f, target.d);
    return std::pair{target.l_1d - z.l_1, target.l_2d - z.l_2};
  };
  const auto [e_1_0, e_2_0] = errors();
  const long steps = std::lround(T / dt);
  const long redraw = std::lround(0.25 / dt);
  for (long k = 0; k < steps; ++k) {
    if (k > 0 && k % redraw == 0) {
      r1.twist = {v(rng), w(rng)};
      r2.twist = {r1.twist.v + dv(rng), r1.twist.omega + dv(rng)};
    }
    const Twist u_f = ssc(r1, r2, f, target, gains);
    f = integrate(f, u_f, dt);
    r1.pose = integrate(r1.pose, r1.twist, dt);
    r2.pose = integrate(r2.pose, r2.twist, dt);
  }
  const auto [e_1_T, e_2_T] = errors();
  return {e_1_0, e_2_0, e_1_T, e_2_T};
}

// e_i(T) = e_i(0) exp(-k_i T), to within the O(dt) deviation of the held
// inputs (checked below); tolerance 5e-3 (|e(0)| + 0.1) at dt = 1e-3, T = 1 s.
TEST(Ssc, ClosedLoopSeparationsDecayExponentially) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> k(0.5, 2.0);
  const double dt = 1e-3, T = 1.0;
  for (int i = 0; i < cases(20); ++i) {
    const SscGains gains{k(rng), k(rng)};
    const SscClosedLoop r = run_ssc_closed_loop(200 + i, dt, T, gains);
    EXPECT_NEAR(r.e_1_T, r.e_1_0 * std::exp(-gains.k_1 * T), 5e-3 * (std::abs(r.e_1_0) + 0.1));
    EXPECT_NEAR(r.e_2_T, r.e_2_0 * std::exp(-gains.k_2 * T), 5e-3 * (std::abs(r.e_2_0) + 0.1));
  }
}

TEST(Ssc, ClosedLoopDeviationIsFirstOrderInDt) {
  const SscGains gains{1.0, 1.0};
  const double T = 1.0;
  auto deviation = [&](double dt) {
    const SscClosedLoop r = run_ssc_closed_loop(5, dt, T, gains);
    return std::hypot(r.e_1_T - r.e_1_0 * std::exp(-T), r.e_2_T - r.e_2_0 * std::exp(-T));
  };
  const double coarse = deviation(2e-3);
  const double fine = deviation(1e-3);
  EXPECT_GT(coarse, 0.0);
  EXPECT_NEAR(coarse / fine, 2.0, 0.2);
}

// Eq. (43) as printed, recomputed independently from Eq. (8) and gamma_i.
struct PaperEq43 {
  double omega_f;          // the printed omega_f
  double v2_term;          // v_2 cos(phi_2f) cos(gamma_1) / (d sin(gamma_1 - gamma_2))
  double gamma_1, A_1, d;  // for the printed v_f
  double v_f(double omega) const {
    return (A_1 - d * omega * std::sin(gamma_1)) / std::cos(gamma_1);
  }
};

PaperEq43 paper_eq43(const RobotState& r1, const RobotState& r2, const Pose& f,
                     const SscTarget& target, const SscGains& gains) {
  const double d = target.d;
  const double cx = f.x + d * std::cos(f.theta), cy = f.y + d * std::sin(f.theta);
  const double l_1 = std::hypot(r1.pose.x - cx, r1.pose.y - cy);
  const double l_2 = std::hypot(r2.pose.x - cx, r2.pose.y - cy);
  const double phi_1 =
      std::numbers::pi - std::atan2(cy - r1.pose.y, r1.pose.x - cx) - r1.pose.theta;
  const double phi_2 =
      std::numbers::pi - std::atan2(cy - r2.pose.y, r2.pose.x - cx) - r2.pose.theta;
  const double g_1 = phi_1 + r1.pose.theta - f.theta;
  const double g_2 = phi_2 + r2.pose.theta - f.theta;
  const double v_1 = r1.twist.v, v_2 = r2.twist.v;
  const double den = d * std::sin(g_1 - g_2);
  const double omega_f =
      (gains.k_1 * (target.l_1d - l_1) * std::cos(g_2) + v_1 * std::cos(phi_1) * std::cos(g_2)) /
          den +
      (v_2 * std::cos(phi_2) * std::cos(g_1) - gains.k_2 * (target.l_2d - l_2) * std::cos(g_1)) /
          den;
  const double A_1 = gains.k_1 * (target.l_1d - l_1) + v_1 * std::cos(phi_1);
  return {omega_f, v_2 * std::cos(phi_2) * std::cos(g_1) / den, g_1, A_1, d};
}

// Our omega_f is the printed one with the sign of its v_2 cos(phi_2)
// cos(gamma_1) term flipped: omega_paper - omega_ours = 2 * that term, and
// nothing else differs; the printed v_f (which divides by cos(gamma_1))
// evaluated with our omega_f equals our v_f where cos(gamma_1) is not small.
TEST(Ssc, DiffersFromPrintedEquation43ExactlyInTheV2Term) {
  std::mt19937_64 rng(24);
  std::uniform_real_distribution<double> v(0.2, 2.0), w(-2.0, 2.0), k(0.2, 3.0), sep(0.5, 4.0);
  int checked = 0;
  for (int i = 0; i < cases(500); ++i) {
    const RobotState r1{test::random_pose(rng, 5.0), {v(rng), w(rng)}};
    const RobotState r2{test::random_pose(rng, 5.0), {v(rng), w(rng)}};
    const SscTarget target{2.0 + sep(rng), 2.0 + sep(rng), 1.0, 1e-3};
    const SscGains gains{k(rng), k(rng)};
    const Pose f = test::random_pose(rng, 5.0);
    const SscRelative z = ssc_relative(r1.pose, r2.pose, f, target.d);
    if (std::abs(std::sin(z.gamma_2 - z.gamma_1)) < 0.05) continue;
    const Twist ours = ssc(r1, r2, f, target, gains);
    const PaperEq43 paper = paper_eq43(r1, r2, f, target, gains);
    const double scale = 1.0 + std::abs(paper.omega_f);
    EXPECT_NEAR(paper.omega_f - ours.omega, 2.0 * paper.v2_term, 1e-9 * scale);
    if (std::abs(paper.v2_term) > 0.05) {
      // The printed omega_f does not linearise l_2: its l_2' is off.
      const SeparationRates wrong =
          ssc_relative_dynamics(r1, r2, f, {paper.v_f(paper.omega_f), paper.omega_f}, target.d);
      EXPECT_GT(std::abs(wrong.l_2_dot - gains.k_2 * (target.l_2d - z.l_2)), 1e-3);
    }
    if (std::abs(std::cos(paper.gamma_1)) < 0.1) continue;
    ++checked;
    EXPECT_NEAR(paper.v_f(ours.omega), ours.v, 1e-9 * (1.0 + std::abs(ours.v)));
  }
  EXPECT_GT(checked, cases(500) / 3);
}

// The guard: where |sin(gamma_2 - gamma_1)| < min_sin the denominator is
// replaced by min_sin with its sign; the result is finite, equals the
// Cramer formula with that denominator, and is continuous at the edge.
TEST(Ssc, GuardSaturatesTheDenominatorWithItsSign) {
  const SscGains gains{1.0, 1.0};
  const SscTarget target{2.0, 2.0, 1.0, 1e-2};
  const RobotState u1{{}, {1.0, 0.1}};
  const RobotState u2{{}, {0.8, -0.2}};
  auto at = [&](double delta) {  // directions to the castor differ by pi + delta
    const Layout lay =
        layout({1.0, 2.0}, 2.3, 0.4, 1.7, 0.4 + std::numbers::pi + delta, 0.1, -0.3, 0.5, 1.0);
    RobotState r1 = u1, r2 = u2;
    r1.pose = lay.r1;
    r2.pose = lay.r2;
    return std::tuple{r1, r2, lay.follower};
  };
  auto cramer = [&](double delta, double den) {
    const auto [r1, r2, f] = at(delta);
    const SscRelative z = ssc_relative(r1.pose, r2.pose, f, target.d);
    const double A_1 = gains.k_1 * (target.l_1d - z.l_1) + r1.twist.v * std::cos(z.phi_1);
    const double A_2 = gains.k_2 * (target.l_2d - z.l_2) + r2.twist.v * std::cos(z.phi_2);
    return Twist{(A_1 * std::sin(z.gamma_2) - A_2 * std::sin(z.gamma_1)) / den,
                 (A_2 * std::cos(z.gamma_1) - A_1 * std::cos(z.gamma_2)) / (target.d * den)};
  };
  for (double delta : {0.0, 0.5e-2, -0.5e-2, 0.999e-2, -0.999e-2}) {
    const auto [r1, r2, f] = at(delta);
    const SscRelative z = ssc_relative(r1.pose, r2.pose, f, target.d);
    const double s = std::sin(z.gamma_2 - z.gamma_1);
    ASSERT_LT(std::abs(s), target.min_sin);
    const Twist u = ssc(r1, r2, f, target, gains);
    ASSERT_TRUE(std::isfinite(u.v) && std::isfinite(u.omega));
    const Twist expected = cramer(delta, s >= 0.0 ? target.min_sin : -target.min_sin);
    EXPECT_NEAR(u.v, expected.v, 1e-9 * (1.0 + std::abs(expected.v)));
    EXPECT_NEAR(u.omega, expected.omega, 1e-9 * (1.0 + std::abs(expected.omega)));
  }
  // Just outside the guard the law is the exact one, continuous with inside.
  for (double sign : {1.0, -1.0}) {
    const double edge = std::asin(target.min_sin);
    const double inside = sign * edge * (1.0 - 1e-4), outside = sign * edge * (1.0 + 1e-4);
    const auto [r1, r2, f] = at(outside);
    const SscRelative z = ssc_relative(r1.pose, r2.pose, f, target.d);
    ASSERT_GT(std::abs(std::sin(z.gamma_2 - z.gamma_1)), target.min_sin);
    const Twist out = ssc(r1, r2, f, target, gains);
    const SeparationRates rate = ssc_relative_dynamics(r1, r2, f, out, target.d);
    EXPECT_NEAR(rate.l_1_dot, gains.k_1 * (target.l_1d - z.l_1), 1e-9 * (1 + std::abs(out.v)));
    EXPECT_NEAR(rate.l_2_dot, gains.k_2 * (target.l_2d - z.l_2), 1e-9 * (1 + std::abs(out.v)));
    const auto [q1, q2, g] = at(inside);
    const Twist in = ssc(q1, q2, g, target, gains);
    EXPECT_NEAR(in.v, out.v, 1e-2 * (1.0 + std::abs(out.v)));
    EXPECT_NEAR(in.omega, out.omega, 1e-2 * (1.0 + std::abs(out.omega)));
  }
}

TEST(SscGains, ValidateNamesFieldValueAndRule) {
  EXPECT_NO_THROW((SscGains{1.0, 1.0}.validate()));
  EXPECT_EQ(piconet::test::error_message([] {
              SscGains{-1.0, 1.0}.validate();
            }),
            "k_1 = -1: must be > 0");
  EXPECT_EQ(piconet::test::error_message([] {
              SscGains{1.0, 0.0}.validate();
            }),
            "k_2 = 0: must be > 0");
}

TEST(SscTarget, ValidateNamesFieldValueAndRule) {
  EXPECT_NO_THROW((SscTarget{2.0, 2.0, 1.0, 1e-3}.validate()));  // Eq. (49): l_id = 2d
  EXPECT_EQ(piconet::test::error_message([] {
              SscTarget{1.5, 2.0, 1.0, 1e-3}.validate();
            }),
            "l_1d = 1.5: must be >= 2 d = 2 (collision limit of paper section 2)");
  EXPECT_EQ(piconet::test::error_message([] {
              SscTarget{2.0, 0.5, 0.5, 1e-3}.validate();
            }),
            "l_2d = 0.5: must be >= 2 d = 1 (collision limit of paper section 2)");
  EXPECT_EQ(piconet::test::error_message([] {
              SscTarget{2.0, 2.0, 0.0, 1e-3}.validate();
            }),
            "d = 0: must be > 0");
  EXPECT_EQ(piconet::test::error_message([] {
              SscTarget{2.0, 2.0, 1.0, 0.0}.validate();
            }),
            "min_sin = 0: must be > 0 and < 1");
  EXPECT_EQ(piconet::test::error_message([] {
              SscTarget{2.0, 2.0, 1.0, 2.0}.validate();
            }),
            "min_sin = 2: must be > 0 and < 1");
  // min_sin = 1 would replace every denominator of Eq. (43).
  EXPECT_EQ(piconet::test::error_message([] {
              SscTarget{2.0, 2.0, 1.0, 1.0}.validate();
            }),
            "min_sin = 1: must be > 0 and < 1");
}

}  // namespace
}  // namespace piconet::formation
