#include "common/trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace piconet {
namespace {

struct Named {
  std::string name;
  Trajectory trajectory;
};

std::vector<Named> all_trajectories() {
  return {{"eight", eight_trajectory()},
          {"sine", sine_trajectory()},
          {"paper_circle", paper_circle_trajectory()},
          {"circle", circle_trajectory(Point{1.0, -2.0}, 3.0, -0.4, 0.7)},
          {"line", line_trajectory(Point{1.0, 2.0}, Point{-0.5, 0.25})},
          {"lissajous", lissajous_trajectory(Point{0.5, 0.5}, Point{2.0, 1.0}, Point{0.3, 0.6},
                                             Point{0.1, -1.0})}};
}

TEST(Trajectory, DerivativesMatchCentralDifferences) {
  const double h = 1e-4;
  for (const Named& n : all_trajectories()) {
    for (double t : {0.0, 1.3, 17.0, 250.0}) {
      const FlatOutput f = n.trajectory.at(t);
      const FlatOutput fp = n.trajectory.at(t + h);
      const FlatOutput fm = n.trajectory.at(t - h);
      // Central difference error ~ h^2 |c'''| / 6 plus rounding |c| eps / h.
      EXPECT_NEAR(f.dp.x, (fp.p.x - fm.p.x) / (2 * h), 1e-7) << n.name << " t=" << t;
      EXPECT_NEAR(f.dp.y, (fp.p.y - fm.p.y) / (2 * h), 1e-7) << n.name << " t=" << t;
      EXPECT_NEAR(f.ddp.x, (fp.dp.x - fm.dp.x) / (2 * h), 1e-7) << n.name << " t=" << t;
      EXPECT_NEAR(f.ddp.y, (fp.dp.y - fm.dp.y) / (2 * h), 1e-7) << n.name << " t=" << t;
    }
  }
}

TEST(Trajectory, PaperFormsAreEquations44To46) {
  for (double t : {0.0, 3.0, 100.0}) {
    const FlatOutput eight = eight_trajectory().at(t);
    EXPECT_NEAR(eight.p.x, 10.0 * std::sin(t / 20.0), 1e-12);
    EXPECT_NEAR(eight.p.y, 10.0 * std::sin(t / 40.0), 1e-12);
    const FlatOutput sine = sine_trajectory().at(t);
    EXPECT_NEAR(sine.p.x, t, 1e-12);
    EXPECT_NEAR(sine.p.y, 10.0 * std::sin(t), 1e-12);
    const FlatOutput circle = paper_circle_trajectory().at(t);
    EXPECT_NEAR(circle.p.x, 10.0 * std::cos(t / 20.0), 1e-12);
    EXPECT_NEAR(circle.p.y, 10.0 * std::sin(t / 20.0), 1e-12);
  }
}

TEST(Trajectory, EightAndSineStartAtTheOriginAndCircleAtTenZero) {
  EXPECT_NEAR(eight_trajectory().at(0.0).p.x, 0.0, 1e-15);
  EXPECT_NEAR(sine_trajectory().at(0.0).p.y, 0.0, 1e-15);
  EXPECT_NEAR(paper_circle_trajectory().at(0.0).p.x, 10.0, 1e-12);
  EXPECT_NEAR(paper_circle_trajectory().at(0.0).p.y, 0.0, 1e-12);
}

TEST(Trajectory, CircleKeepsItsRadiusAndTurnsAtItsRate) {
  const Point c{1.0, -2.0};
  const double radius = 3.0;
  const double rate = -0.4;
  const Trajectory tr = circle_trajectory(c, radius, rate, 0.7);
  for (double t : {0.0, 1.0, 5.0, 40.0}) {
    const FlatOutput f = tr.at(t);
    EXPECT_NEAR(std::hypot(f.p.x - c.x, f.p.y - c.y), radius, 1e-12);
    EXPECT_NEAR(std::atan2(f.p.y - c.y, f.p.x - c.x),
                std::remainder(0.7 + rate * t, 2.0 * std::numbers::pi), 1e-12);
    // Speed |rate| radius, centripetal acceleration rate^2 radius.
    EXPECT_NEAR(std::hypot(f.dp.x, f.dp.y), std::abs(rate) * radius, 1e-12);
    EXPECT_NEAR(std::hypot(f.ddp.x, f.ddp.y), rate * rate * radius, 1e-12);
  }
}

TEST(Trajectory, LineMovesWithConstantVelocity) {
  const Trajectory tr = line_trajectory(Point{1.0, 2.0}, Point{-0.5, 0.25});
  const FlatOutput f = tr.at(4.0);
  EXPECT_NEAR(f.p.x, -1.0, 1e-15);
  EXPECT_NEAR(f.p.y, 3.0, 1e-15);
  EXPECT_NEAR(f.ddp.x, 0.0, 0.0);
  EXPECT_NEAR(f.ddp.y, 0.0, 0.0);
}

}  // namespace
}  // namespace piconet
