#pragma once
// The bounds of every number a robot reports or is sent (acl/PROTOCOL.md
// sections 7 and 9): the envelope a formation lives in. A value outside is
// a broken or hostile peer, not a robot: it is refused where it arrives and
// never passed on. The scenario's own follower fields obey them too
// (validate() of common/scenario.hpp), so a scenario that passes its reader
// never produces a refused value at step 0.

#include <cmath>
#include <cstdint>

namespace piconet {

/// |x|, |y| of a pose [m].
inline constexpr double kMaxCoordinate = 1e6;
/// |theta| of a pose [rad]: a heading after a step is wrapped to (-pi, pi];
/// an initial heading is used as given, up to this.
inline constexpr double kMaxHeading = 100.0;
/// |v| of an input, applied or commanded [m/s].
inline constexpr double kMaxSpeed = 1e4;
/// |omega| of an input, applied or commanded [rad/s].
inline constexpr double kMaxTurnRate = 1e5;
/// Steps of a run (the run has rows k = 0 .. steps).
inline constexpr std::int64_t kMaxSteps = 100'000'000;
/// Realtime tick rate [Hz] and stale-after [s] at most.
inline constexpr double kMaxRateHz = 1e4;
inline constexpr double kMaxStaleAfter = 3600.0;

/// Finite and |value| <= bound.
inline bool within(double value, double bound) {
  return std::isfinite(value) && std::fabs(value) <= bound;
}

}  // namespace piconet
