#include "leader/terminal_progress.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace piconet::leader {
namespace {

using Clock = TerminalProgress::Clock;
using std::chrono::milliseconds;

std::string contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  for (int c; (c = std::fgetc(f)) != EOF;) s.push_back(static_cast<char>(c));
  return s;
}

ProgressSample at(long k) {
  return {.t = 0.01 * static_cast<double>(k),
          .duration = 600.0,
          .k = k,
          .steps = 60000,
          .connected = 3,
          .expected = 3};
}

TEST(TerminalProgress, QuietForShortRunsThenAtMostFourLinesASecond) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  TerminalProgress p(f, 2.0);
  const auto t0 = Clock::time_point{} + std::chrono::hours(1);
  // 2 s at 1000 steps/s, sampled every 10 ms: nothing yet.
  for (int i = 0; i < 200; ++i) p.update(at(10L * i), t0 + milliseconds(10 * i));
  EXPECT_EQ(contents(f), "");
  // The next second: drawn, at most once per 250 ms.
  for (int i = 200; i <= 300; ++i) p.update(at(10L * i), t0 + milliseconds(10 * i));
  const std::string drawn = contents(f);
  long lines = 0;
  for (char c : drawn) lines += c == '\r';
  EXPECT_GE(lines, 4);
  EXPECT_LE(lines, 5);
  EXPECT_EQ(drawn.find('\n'), std::string::npos);  // redrawn in place
  p.done();
  const std::string all = contents(f);
  ASSERT_FALSE(all.empty());
  EXPECT_EQ(all.back(), '\n');
  // The last line: 3000 steps of 60000 at t = 30 s; 1000 steps/s.
  const auto last = all.substr(all.rfind('\r') + 1);
  EXPECT_NE(last.find("t 30.00/600 s"), std::string::npos) << last;
  EXPECT_NE(last.find("step 3000/60000"), std::string::npos) << last;
  EXPECT_NE(last.find("1000 steps/s"), std::string::npos) << last;
  EXPECT_NE(last.find("followers 3/3"), std::string::npos) << last;
  std::fclose(f);
}

TEST(TerminalProgress, DoneWithoutAnythingDrawnWritesNothing) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  TerminalProgress p(f, 2.0);
  const auto t0 = Clock::time_point{} + std::chrono::hours(1);
  p.update(at(0), t0);
  p.update(at(100), t0 + milliseconds(500));
  p.done();
  EXPECT_EQ(contents(f), "");
  std::fclose(f);
}

TEST(TerminalProgress, FormatNamesEveryField) {
  const std::string line = TerminalProgress::format(at(1234), 1580.4);
  EXPECT_EQ(line, "t 12.34/600 s  step 1234/60000    1580 steps/s  followers 3/3");
}

}  // namespace
}  // namespace piconet::leader
