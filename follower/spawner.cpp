#include "follower/spawner.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/signalfd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace piconet::follower {
namespace {

constexpr std::size_t kMaxRequestBytes = 64 * 1024;
constexpr std::size_t kMaxArguments = 256;

struct Request {
  std::vector<std::string> argv;
  std::string log;
};

/// Reads one request line; returns what is wrong with it, or "" and fills `r`.
std::string parse_request(std::string_view line, Request& r) {
  const nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) {
    return "not a JSON object";
  }
  for (const auto& [key, value] : j.items()) {
    if (key != "argv" && key != "log") {
      return "unknown field '" + key + "' (fields: argv, log)";
    }
  }
  const auto argv = j.find("argv");
  if (argv == j.end() || !argv->is_array()) {
    return "argv: expected an array of strings";
  }
  if (argv->size() > kMaxArguments) {
    return "argv: " + std::to_string(argv->size()) + " arguments, at most " +
           std::to_string(kMaxArguments);
  }
  r.argv.clear();
  for (std::size_t i = 0; i < argv->size(); ++i) {
    const nlohmann::json& a = (*argv)[i];
    if (!a.is_string()) {
      return "argv[" + std::to_string(i) + "]: expected a string";
    }
    r.argv.push_back(a.get<std::string>());
    if (r.argv.back().find('\0') != std::string::npos) {
      return "argv[" + std::to_string(i) + "]: contains a NUL byte";
    }
  }
  const auto log = j.find("log");
  if (log == j.end() || !log->is_string() || log->get<std::string>().empty()) {
    return "log: expected the path of the child's log file";
  }
  r.log = log->get<std::string>();
  if (r.log.find('\0') != std::string::npos) {
    return "log: contains a NUL byte";
  }
  return "";
}

class Spawner {
 public:
  Spawner(int in, int out, const std::string& argv0, const SpawnedProgram& program)
      : in_(in), out_(out), argv0_(argv0), program_(program) {}

  int run() {
    sigset_t child;
    sigemptyset(&child);
    sigaddset(&child, SIGCHLD);
    if (sigprocmask(SIG_BLOCK, &child, &old_mask_) != 0) {
      std::perror("spawner: sigprocmask");
      return 1;
    }
    struct sigaction ignore {};
    ignore.sa_handler = SIG_IGN;
    sigemptyset(&ignore.sa_mask);
    sigaction(SIGPIPE, &ignore, &old_pipe_);
    signals_ = signalfd(-1, &child, SFD_CLOEXEC | SFD_NONBLOCK);
    const int code = signals_ < 0 ? (std::perror("spawner: signalfd"), 1) : loop();
    if (signals_ >= 0) {
      ::close(signals_);
    }
    sigaction(SIGPIPE, &old_pipe_, nullptr);
    sigprocmask(SIG_SETMASK, &old_mask_, nullptr);
    return code;
  }

 private:
  int loop() {
    bool input_open = true;
    std::string buffer;
    while (input_open || children_ > 0) {
      pollfd fds[2] = {{signals_, POLLIN, 0}, {input_open ? in_ : -1, POLLIN, 0}};
      if (::poll(fds, 2, -1) < 0) {
        if (errno == EINTR) {
          continue;
        }
        std::perror("spawner: poll");
        return 1;
      }
      if (fds[0].revents != 0) {
        signalfd_siginfo info;
        while (::read(signals_, &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
        }
        reap();
      }
      if (!input_open || fds[1].revents == 0) {
        continue;
      }
      char chunk[4096];
      const ssize_t n = ::read(in_, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) {
        continue;
      }
      if (n <= 0) {
        if (n < 0) {
          std::perror("spawner: read");
        }
        if (!buffer.empty()) {
          reply({{"error", "request " + std::to_string(requests_ + 1) +
                               ": the input ended inside it (no newline)"}});
        }
        input_open = false;
        continue;
      }
      buffer.append(chunk, static_cast<std::size_t>(n));
      std::size_t start = 0;
      for (std::size_t end; (end = buffer.find('\n', start)) != std::string::npos;
           start = end + 1) {
        handle(std::string_view(buffer).substr(start, end - start));
      }
      buffer.erase(0, start);
      if (buffer.size() > kMaxRequestBytes) {
        reply({{"error", "request " + std::to_string(requests_ + 1) + ": longer than " +
                             std::to_string(kMaxRequestBytes) +
                             " bytes without a newline; reading no more requests"}});
        buffer.clear();
        input_open = false;
      }
    }
    return 0;
  }

  void handle(std::string_view line) {
    const std::string which = "request " + std::to_string(++requests_) + ": ";
    Request r;
    if (line.size() > kMaxRequestBytes) {
      reply({{"error", which + "longer than " + std::to_string(kMaxRequestBytes) + " bytes"}});
      return;
    }
    if (const std::string bad = parse_request(line, r); !bad.empty()) {
      reply({{"error", which + bad}});
      return;
    }
    const int log = ::open(r.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (log < 0) {
      reply({{"error", which + "log " + r.log + ": " + std::strerror(errno)}});
      return;
    }
    // The child tells through `ready` that it has its own session, so that a
    // launcher may signal its process group as soon as it reads "started".
    int ready[2];
    if (::pipe2(ready, O_CLOEXEC) != 0) {
      reply({{"error", which + "pipe: " + std::strerror(errno)}});
      ::close(log);
      return;
    }
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::close(ready[0]);
      child(log, ready[1], r.argv);
    }
    const int fork_errno = errno;
    ::close(log);
    ::close(ready[1]);
    if (pid < 0) {
      ::close(ready[0]);
      reply({{"error", which + "fork: " + std::strerror(fork_errno)}});
      return;
    }
    char byte;
    while (::read(ready[0], &byte, 1) < 0 && errno == EINTR) {
    }
    ::close(ready[0]);
    ++children_;
    reply({{"started", pid}});
  }

  [[noreturn]] void child(int log, int ready, const std::vector<std::string>& args) {
    ::setsid();
    const char byte = 1;
    (void)!::write(ready, &byte, 1);
    ::close(ready);
    const int null = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    if (null < 0 || ::dup2(null, STDIN_FILENO) < 0 || ::dup2(log, STDOUT_FILENO) < 0 ||
        ::dup2(log, STDERR_FILENO) < 0) {
      std::_Exit(127);
    }
    for (const int fd : {null, log, in_, out_, signals_}) {
      if (fd > STDERR_FILENO) {
        ::close(fd);
      }
    }
    sigaction(SIGPIPE, &old_pipe_, nullptr);
    sigprocmask(SIG_SETMASK, &old_mask_, nullptr);
    std::vector<std::string> storage;
    storage.reserve(args.size() + 1);
    storage.push_back(argv0_);
    storage.insert(storage.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : storage) {
      argv.push_back(a.data());
    }
    argv.push_back(nullptr);
    std::exit(program_(static_cast<int>(storage.size()), argv.data()));
  }

  void reap() {
    int status = 0;
    for (pid_t pid; (pid = ::waitpid(-1, &status, WNOHANG)) > 0;) {
      --children_;
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
      reply({{"exited", pid}, {"code", code}});
    }
  }

  /// One line on `out`; once the reader has gone (EPIPE), the rest is dropped.
  void reply(const nlohmann::json& j) {
    if (out_broken_) {
      return;
    }
    const std::string line =
        j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
    for (std::size_t done = 0; done < line.size();) {
      const ssize_t n = ::write(out_, line.data() + done, line.size() - done);
      if (n < 0 && errno == EINTR) {
        continue;
      }
      if (n <= 0) {
        out_broken_ = true;
        return;
      }
      done += static_cast<std::size_t>(n);
    }
  }

  int in_;
  int out_;
  const std::string& argv0_;
  const SpawnedProgram& program_;
  int signals_ = -1;
  sigset_t old_mask_{};
  struct sigaction old_pipe_ {};
  std::size_t children_ = 0;
  int requests_ = 0;
  bool out_broken_ = false;
};

}  // namespace

int run_spawner(int in, int out, const std::string& argv0, const SpawnedProgram& program) {
  return Spawner(in, out, argv0, program).run();
}

}  // namespace piconet::follower
