#pragma once
// Shared by the property tests of common/: how many random cases to draw,
// random poses, and a follower placed by where its castor point is.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>

#include "common/pose.hpp"

namespace piconet::test {

/// Number of random cases: PICONET_PROPERTY_CASES overrides `fallback`
/// (soak runs).
inline int cases(int fallback) {
  const char* env = std::getenv("PICONET_PROPERTY_CASES");
  return env != nullptr ? std::max(1, std::atoi(env)) : fallback;
}

/// x and y uniform in [-extent, extent], theta uniform in [-pi, pi].
inline Pose random_pose(std::mt19937_64& rng, double extent) {
  std::uniform_real_distribution<double> pos(-extent, extent);
  std::uniform_real_distribution<double> ang(-std::numbers::pi, std::numbers::pi);
  return {pos(rng), pos(rng), ang(rng)};
}

/// The pose of a robot with heading theta_f whose castor point (d ahead of
/// its axle centre) is at c.
inline Pose follower_with_castor(Point c, double theta_f, double d) {
  return {c.x - d * std::cos(theta_f), c.y - d * std::sin(theta_f), theta_f};
}

}  // namespace piconet::test
