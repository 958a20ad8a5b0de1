#pragma once
// The `faults` link model: one leader-follower link with seeded loss, a
// fixed delay plus jitter, a bandwidth cap and disconnect intervals, in
// simulated time.
//
// A message of `bytes` offered at time s in direction dir (each direction is
// its own queue: the link is full duplex):
//   start   = max(s, the end of the previous transmission in dir)
//   tx      = bytes / bandwidth (0 without a cap)
//   arrival = start + tx + delay + J,  J = jitter * U, U uniform in [0, 1)
// It is lost when U' < loss_dir, or when [start, arrival] meets a disconnect
// interval [from, to). A message whose start falls inside an interval is not
// transmitted (it takes no bandwidth); any other takes tx of the queue, lost
// or not. Every offer draws U' then U from the link's std::mt19937_64, lost
// or not, so the stream of draws depends on the number of offers only.
// Jitter can reorder messages; the receiver keeps the newest by step.

#include <cstddef>
#include <optional>
#include <random>

#include "common/link/link_spec.hpp"

namespace piconet::link {

enum class Way { kDown, kUp };  ///< leader -> follower, follower -> leader

class FaultsLink {
 public:
  /// `seed` is the generator's (link_seed() of the spec's).
  FaultsLink(const FaultsLinkSpec& spec, std::uint64_t seed);

  struct Outcome {
    std::optional<double> arrival;  ///< none: lost
    double busy = 0.0;              ///< transmission time it took on the link [s]
  };
  Outcome send(Way way, double sent, std::size_t bytes);

 private:
  bool disconnected(double from, double to) const;

  FaultsLinkSpec spec_;
  std::mt19937_64 engine_;
  double free_[2] = {0.0, 0.0};
};

}  // namespace piconet::link
