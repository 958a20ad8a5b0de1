#pragma once
// Uniform numbers from std::mt19937_64 whose bits are the same on every
// standard library: the engine's output is fixed by the standard, the
// distributions are not, so we derive the uniform ourselves.

#include <cstdint>
#include <random>

namespace piconet::link {

/// splitmix64 (Steele, Lea, Flood 2014): one seed -> a well-mixed other, so
/// that links sharing the scenario's default seed get independent streams.
inline std::uint64_t mix_seed(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// The seed of follower `follower`'s link from the link's own seed.
inline std::uint64_t link_seed(std::uint64_t seed, std::size_t follower) {
  return mix_seed(seed ^ mix_seed(static_cast<std::uint64_t>(follower) + 1));
}

/// A double uniform in [0, 1): the top 53 bits of one draw times 2^-53.
inline double uniform01(std::mt19937_64& engine) {
  return static_cast<double>(engine() >> 11) * 0x1.0p-53;
}

}  // namespace piconet::link
