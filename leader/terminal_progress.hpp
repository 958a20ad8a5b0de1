#pragma once
// The progress line of a leader run on a terminal (stderr):
//
//   t 12.34/600 s  step 1234/60000  1580 steps/s  followers 3/3
//
// redrawn in place (carriage return) at most four times a second, shown only
// once the run has lasted `delay` seconds, so short runs stay quiet. The
// leader uses it when stderr is a terminal (scripts/piconet, which reads the
// machine-readable `--progress` lines instead, draws the same line itself).

#include <chrono>
#include <cstdio>
#include <optional>
#include <string>

namespace piconet::leader {

struct ProgressSample {
  double t = 0.0;         ///< simulation time [s]
  double duration = 0.0;  ///< [s]
  long k = 0;
  long steps = 0;
  std::size_t connected = 0;
  std::size_t expected = 0;
};

class TerminalProgress {
 public:
  using Clock = std::chrono::steady_clock;
  explicit TerminalProgress(std::FILE* out = stderr, double delay = 2.0);

  /// Takes the run's state at wall time `now`; draws when due.
  void update(const ProgressSample& s, Clock::time_point now = Clock::now());
  /// Draws the last state and ends the line (if anything was drawn).
  void done();

  /// The line for a state and a rate (without "\r" or colour), e.g. for tests.
  static std::string format(const ProgressSample& s, double steps_per_second);

 private:
  std::FILE* out_;
  Clock::duration delay_;
  std::optional<Clock::time_point> start_, last_draw_;
  std::optional<std::pair<Clock::time_point, long>> rate_ref_;
  double rate_ = 0.0;
  ProgressSample last_;
  bool drawn_ = false;
};

/// True when `file` is a terminal.
bool is_terminal(std::FILE* file);

}  // namespace piconet::leader
