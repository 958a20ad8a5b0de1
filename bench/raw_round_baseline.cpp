// raw_round_baseline: the floor under a lockstep piconet round over loopback
// TCP. One process sends a REQUEST-byte frame to each of N child processes
// and waits until every one of them has sent back REPLY bytes; that is one
// round. The children do nothing but echo: read REQUEST bytes, write REPLY
// bytes. No framing, no codec, no control law, no trace: what is left is the
// cost of the sockets, the kernel's loopback and the scheduler.
//
//   raw_round_baseline --followers N --rounds R [--request-bytes 300]
//                      [--reply-bytes 200] [--rate HZ]
//
// Prints one JSON object on stdout:
//   {"followers": N, "rounds": R, "request_bytes": .., "reply_bytes": ..,
//    "rate_hz": HZ or 0, "seconds": .., "rounds_per_s": ..,
//    "round": {"p50": .., "p99": .., "max": ..},
//    "reply": {"p50": .., "p99": .., "max": ..}, "late_rounds": ..}
// where seconds is the wall time of the R rounds (connections are set up
// before the clock starts, like the leader's run clock starts once everyone
// has joined); "round" is the fan-out round's time [s] (the first write to
// the last reply), "reply" each reply's round trip [s] (the write to that
// child to its whole reply), nearest-rank percentiles as common/error_stats'.
// Exit code 0, or 1 with a message on stderr.
//
// --rate HZ paces the rounds as the leader's realtime clock does: round r
// starts at start + r / HZ on the steady clock (an absolute sleep), not as
// soon as the previous one is done; late_rounds counts rounds that ended
// after the next one was due (the realtime run's deadline misses). Without
// it the rounds run back to back (the lockstep comparison).
//
// The sockets are TCP with TCP_NODELAY (as net::tune_socket sets them); the
// sender waits for the replies in epoll, as Asio's reactor does on Linux (its
// writes never wait: each round starts with empty socket buffers).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "raw_round_baseline: %s: %s\n", what.c_str(), std::strerror(errno));
  std::exit(1);
}

void set_no_delay(int fd) {
  const int one = 1;
  if (setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one) != 0) die("TCP_NODELAY");
}

/// Reads exactly n bytes (blocking); false on end of stream.
bool read_exactly(int fd, char* buffer, std::size_t n) {
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = read(fd, buffer + got, n - got);
    if (r == 0) return false;
    if (r < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    got += static_cast<std::size_t>(r);
  }
  return true;
}

bool write_all(int fd, const char* buffer, std::size_t n) {
  std::size_t put = 0;
  while (put < n) {
    const ssize_t w = write(fd, buffer + put, n - put);
    if (w < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) continue;  // loopback: drains at once
      return false;
    }
    put += static_cast<std::size_t>(w);
  }
  return true;
}

/// A child: connect, then echo until the sender closes.
[[noreturn]] void run_echo(const sockaddr_in& address, std::size_t request, std::size_t reply) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) die("child socket");
  if (connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    die("child connect");
  }
  set_no_delay(fd);
  std::vector<char> in(request);
  const std::vector<char> out(reply, 'r');
  while (read_exactly(fd, in.data(), request)) {
    if (!write_all(fd, out.data(), reply)) break;
  }
  close(fd);
  std::_Exit(0);
}

struct Options {
  long followers = 7;
  long rounds = 2000;
  long request_bytes = 300;
  long reply_bytes = 200;
  long rate_hz = 0;  ///< 0: back to back
};

/// Nearest-rank percentile (common/error_stats.cpp's definition).
double percentile(std::vector<double> samples, double p) {
  if (samples.empty()) return 0.0;
  std::sort(samples.begin(), samples.end());
  const auto n = samples.size();
  auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(n)));
  rank = std::clamp<std::size_t>(rank, 1, n);
  return samples[rank - 1];
}

std::string percentiles(const std::vector<double>& samples) {
  char text[160];
  std::snprintf(text, sizeof text, "{\"p50\": %.9f, \"p99\": %.9f, \"max\": %.9f}",
                percentile(samples, 50), percentile(samples, 99), percentile(samples, 100));
  return text;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> long {
      if (i + 1 >= argc) throw std::invalid_argument(arg + ": needs a value");
      const std::string v = argv[++i];
      std::size_t used = 0;
      long n = 0;
      try {
        n = std::stol(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != v.size() || n < 1) {
        throw std::invalid_argument(arg + " " + v + ": must be an integer >= 1");
      }
      return n;
    };
    if (arg == "--followers") {
      o.followers = value();
    } else if (arg == "--rounds") {
      o.rounds = value();
    } else if (arg == "--request-bytes") {
      o.request_bytes = value();
    } else if (arg == "--reply-bytes") {
      o.reply_bytes = value();
    } else if (arg == "--rate") {
      o.rate_hz = value();
    } else {
      throw std::invalid_argument(arg +
                                  ": unknown option (--followers, --rounds, "
                                  "--request-bytes, --reply-bytes, --rate)");
    }
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  try {
    o = parse(argc, argv);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "raw_round_baseline: %s\n", e.what());
    return 2;
  }
  const auto n = static_cast<std::size_t>(o.followers);
  const auto request = static_cast<std::size_t>(o.request_bytes);
  const auto reply = static_cast<std::size_t>(o.reply_bytes);

  const int listener = socket(AF_INET, SOCK_STREAM, 0);
  if (listener < 0) die("socket");
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  if (bind(listener, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) die("bind");
  if (listen(listener, SOMAXCONN) != 0) die("listen");
  socklen_t length = sizeof address;
  if (getsockname(listener, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
    die("getsockname");
  }

  std::vector<pid_t> children;
  for (std::size_t i = 0; i < n; ++i) {
    const pid_t pid = fork();
    if (pid < 0) die("fork");
    if (pid == 0) {
      close(listener);
      run_echo(address, request, reply);
    }
    children.push_back(pid);
  }

  const int epoll = epoll_create1(0);
  if (epoll < 0) die("epoll_create1");
  std::vector<int> peers;
  for (std::size_t i = 0; i < n; ++i) {
    const int fd = accept(listener, nullptr, nullptr);
    if (fd < 0) die("accept");
    set_no_delay(fd);
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.u64 = i;
    if (epoll_ctl(epoll, EPOLL_CTL_ADD, fd, &ev) != 0) die("epoll_ctl");
    peers.push_back(fd);
  }
  close(listener);

  const std::vector<char> out(request, 's');
  std::vector<char> in(reply * 4);
  std::vector<std::size_t> received(n, 0);
  std::vector<epoll_event> events(n);
  using Clock = std::chrono::steady_clock;
  std::vector<double> rounds, replies;
  rounds.reserve(static_cast<std::size_t>(o.rounds));
  replies.reserve(static_cast<std::size_t>(o.rounds) * n);
  std::vector<Clock::time_point> written(n);
  long late_rounds = 0;
  const auto period = o.rate_hz > 0 ? std::chrono::nanoseconds(1000000000L / o.rate_hz)
                                    : std::chrono::nanoseconds(0);
  // steady_clock is CLOCK_MONOTONIC on Linux: the absolute sleeps below use it.
  timespec start_ts{};
  clock_gettime(CLOCK_MONOTONIC, &start_ts);
  const auto started = Clock::now();
  const auto start_ns = static_cast<long long>(start_ts.tv_sec) * 1000000000LL + start_ts.tv_nsec;
  for (long round = 0; round < o.rounds; ++round) {
    if (o.rate_hz > 0) {
      const long long due = start_ns + static_cast<long long>(round) * period.count();
      const timespec at{static_cast<time_t>(due / 1000000000LL),
                        static_cast<long>(due % 1000000000LL)};
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr) == EINTR) {
      }
    }
    const auto round_start = Clock::now();
    for (std::size_t i = 0; i < n; ++i) {
      written[i] = Clock::now();
      if (!write_all(peers[i], out.data(), request)) die("write");
    }
    std::fill(received.begin(), received.end(), 0);
    std::size_t complete = 0;
    while (complete < n) {
      const int ready = epoll_wait(epoll, events.data(), static_cast<int>(n), -1);
      if (ready < 0) {
        if (errno == EINTR) continue;
        die("epoll_wait");
      }
      for (int e = 0; e < ready; ++e) {
        const auto i = static_cast<std::size_t>(events[static_cast<std::size_t>(e)].data.u64);
        const ssize_t r = read(peers[i], in.data(), reply - received[i]);
        if (r <= 0) {
          if (r < 0 && (errno == EINTR || errno == EAGAIN)) continue;
          std::fprintf(stderr, "raw_round_baseline: child %zu closed in round %ld\n", i, round);
          return 1;
        }
        received[i] += static_cast<std::size_t>(r);
        if (received[i] == reply) {
          ++complete;
          replies.push_back(std::chrono::duration<double>(Clock::now() - written[i]).count());
        }
      }
    }
    const auto round_end = Clock::now();
    rounds.push_back(std::chrono::duration<double>(round_end - round_start).count());
    if (o.rate_hz > 0 && round_end > started + period * (round + 1)) ++late_rounds;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  for (int fd : peers) close(fd);
  close(epoll);
  int failed = 0;
  for (pid_t pid : children) {
    int status = 0;
    if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) ++failed;
  }
  if (failed != 0) {
    std::fprintf(stderr, "raw_round_baseline: %d children did not exit cleanly\n", failed);
    return 1;
  }
  std::printf(
      "{\"followers\": %ld, \"rounds\": %ld, \"request_bytes\": %ld, \"reply_bytes\": %ld, "
      "\"rate_hz\": %ld, \"seconds\": %.6f, \"rounds_per_s\": %.3f, \"round\": %s, "
      "\"reply\": %s, \"late_rounds\": %ld}\n",
      o.followers, o.rounds, o.request_bytes, o.reply_bytes, o.rate_hz, seconds,
      static_cast<double>(o.rounds) / seconds, percentiles(rounds).c_str(),
      percentiles(replies).c_str(), late_rounds);
  return 0;
}
