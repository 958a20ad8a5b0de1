#include "leader/terminal_progress.hpp"

#include <unistd.h>

#include <cinttypes>

#include "net/timestamp.hpp"

namespace piconet::leader {

TerminalProgress::TerminalProgress(std::FILE* out, double delay)
    : out_(out), delay_(net::steady_duration(delay)) {}

std::string TerminalProgress::format(const ProgressSample& s, double steps_per_second) {
  char line[160];
  std::snprintf(line, sizeof line, "t %.2f/%.6g s  step %ld/%ld  %6.0f steps/s  followers %zu/%zu",
                s.t, s.duration, s.k, s.steps, steps_per_second, s.connected, s.expected);
  return line;
}

void TerminalProgress::update(const ProgressSample& s, Clock::time_point now) {
  last_ = s;
  if (!start_) start_ = now;
  if (!rate_ref_ || s.k < rate_ref_->second) {
    rate_ref_ = {now, s.k};
  } else if (now - rate_ref_->first >= std::chrono::seconds(1)) {
    rate_ = static_cast<double>(s.k - rate_ref_->second) /
            std::chrono::duration<double>(now - rate_ref_->first).count();
    rate_ref_ = {now, s.k};
  }
  if (now - *start_ < delay_) return;
  if (last_draw_ && now - *last_draw_ < std::chrono::milliseconds(250)) return;
  last_draw_ = now;
  std::fprintf(out_, "\r%s\x1b[K", format(s, rate_).c_str());
  std::fflush(out_);
  drawn_ = true;
}

void TerminalProgress::done() {
  if (!drawn_) return;
  std::fprintf(out_, "\r%s\x1b[K\n", format(last_, rate_).c_str());
  std::fflush(out_);
  drawn_ = false;
}

bool is_terminal(std::FILE* file) { return ::isatty(::fileno(file)) == 1; }

}  // namespace piconet::leader
