// main() of the acl test binary: GoogleTest's, after reading the count and the
// seed of the random cases (random_count.hpp).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string_view>

#include "random_count.hpp"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  using piconet::test::given_random_count;
  using piconet::test::given_random_seed;
  if (const char* env = std::getenv("PICONET_RANDOM_COUNT")) given_random_count() = std::atoi(env);
  if (const char* env = std::getenv("PICONET_RANDOM_SEED")) {
    given_random_seed() = std::strtoull(env, nullptr, 10);
  }
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg.starts_with("--count=")) given_random_count() = std::atoi(argv[i] + 8);
    if (arg.starts_with("--seed=")) given_random_seed() = std::strtoull(argv[i] + 7, nullptr, 10);
  }
  return RUN_ALL_TESTS();
}
