#pragma once
// Clocks for messages and measurements. Every message carries the sender's
// wall-clock send time (DESIGN.md section 3); durations are measured on the
// steady clock, which never jumps.

#include <chrono>
#include <cstdint>

namespace piconet::net {

/// Wall-clock time: microseconds since the Unix epoch (UTC). Comparable
/// between hosts only as far as their clocks are synchronised.
std::int64_t wall_clock_us();

/// Steady (monotonic) time in microseconds since an arbitrary origin fixed at
/// boot; for intervals within one process or host.
std::int64_t steady_clock_us();

/// wall_clock_us() in seconds: what a message's :sent carries.
double wall_clock_seconds();

/// `s` seconds as a steady-clock duration (timer expiries, deadlines).
std::chrono::steady_clock::duration steady_duration(double s);

/// `later - earlier` of two wall_clock_us() stamps in seconds (a one-way
/// latency when sender and receiver share a clock).
double elapsed_seconds(std::int64_t earlier_us, std::int64_t later_us);

}  // namespace piconet::net
