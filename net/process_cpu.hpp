#pragma once
// The CPU time this process has used, for the programs' end-of-run lines
// (scripts/bench adds the leader's and the followers' to a run's CPU).

#include <sys/resource.h>

namespace piconet::net {

/// User + system CPU seconds of this process so far (getrusage); 0 if the
/// call fails.
inline double process_cpu_seconds() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0.0;
  const auto seconds = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

}  // namespace piconet::net
