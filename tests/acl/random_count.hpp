#pragma once
// Shared by the acl tests with random cases: how many to draw, from
// --count=N on the command line or PICONET_RANDOM_COUNT in the environment
// (small in CTest, large by hand), and the main() that reads it.

#include <gtest/gtest.h>

#include <cstdlib>
#include <string_view>

namespace piconet::test {

/// The count given (0: none).
inline int& given_random_count() {
  static int count = 0;
  return count;
}

/// The count given, else the test's own `fallback`.
inline int random_count(int fallback) {
  return given_random_count() > 0 ? given_random_count() : fallback;
}

/// main() of such a test binary.
inline int run_tests_with_random_count(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (const char* env = std::getenv("PICONET_RANDOM_COUNT")) given_random_count() = std::atoi(env);
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg.starts_with("--count=")) given_random_count() = std::atoi(argv[i] + 8);
  }
  return RUN_ALL_TESTS();
}

}  // namespace piconet::test
