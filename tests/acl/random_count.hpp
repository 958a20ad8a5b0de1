#pragma once
// Shared by the acl tests with random cases: how many to draw and from which
// seed, from --count=N / --seed=N on the command line or PICONET_RANDOM_COUNT /
// PICONET_RANDOM_SEED in the environment (small in CTest, large by hand).
// random_count_support.cpp is the main() of the acl test binary that reads them.

#include <cstdint>

namespace piconet::test {

/// The count given (0: none).
inline int& given_random_count() {
  static int count = 0;
  return count;
}

/// The seed given (0: none).
inline std::uint64_t& given_random_seed() {
  static std::uint64_t seed = 0;
  return seed;
}

/// The count given, else the test's own `fallback`.
inline int random_count(int fallback) {
  return given_random_count() > 0 ? given_random_count() : fallback;
}

/// The seed given, else the test's own `fallback`.
inline std::uint64_t random_seed(std::uint64_t fallback) {
  return given_random_seed() > 0 ? given_random_seed() : fallback;
}

}  // namespace piconet::test
