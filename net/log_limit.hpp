#pragma once
// A repeated log line, rate-limited with a count: the first line of a burst
// is written at once, then at most one per interval, saying how many like it
// were left out since the last one written. A peer that provokes the same
// warning thousands of times a second then costs a line a second, not a
// gigabyte of log.
//
//   LogLimit limit;  // one per kind of line
//   if (const auto said = limit.allow()) spdlog::warn("...{}", suffix(*said));

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace piconet::net {

class LogLimit {
 public:
  using Clock = std::chrono::steady_clock;
  explicit LogLimit(Clock::duration interval = std::chrono::seconds(1)) : interval_(interval) {}

  /// nullopt: leave this line out. Otherwise write it; the value is how many
  /// lines were left out since the last one written.
  std::optional<std::uint64_t> allow(Clock::time_point now = Clock::now()) {
    if (written_ && now - last_ < interval_) {
      ++suppressed_;
      return std::nullopt;
    }
    written_ = true;
    last_ = now;
    const std::uint64_t left_out = suppressed_;
    suppressed_ = 0;
    return left_out;
  }

  /// " (N more like it left out)" for a count > 0, else "".
  static std::string suffix(std::uint64_t left_out) {
    return left_out == 0 ? std::string()
                         : " (" + std::to_string(left_out) + " more like it left out)";
  }

 private:
  Clock::duration interval_;
  Clock::time_point last_{};
  bool written_ = false;
  std::uint64_t suppressed_ = 0;
};

}  // namespace piconet::net
