// The spawner (follower/spawner.hpp): children started with their arguments
// and logs, their ends reported with the code or the signal, the layout
// shared with the spawner, bad requests named and nothing started for them.
#include "follower/spawner.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "net/auth.hpp"

namespace piconet::follower {
namespace {

namespace fs = std::filesystem;

class SpawnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("spawner_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Runs the spawner on `input` (the whole of its standard input) and
  /// returns its output lines, parsed.
  std::vector<nlohmann::json> run(const std::string& input, const SpawnedProgram& program,
                                  int* code = nullptr) {
    int in[2];
    int out[2];
    EXPECT_EQ(::pipe(in), 0);
    EXPECT_EQ(::pipe(out), 0);
    // The whole input is written before the spawner runs: room for it.
    EXPECT_GE(::fcntl(in[1], F_SETPIPE_SZ, 1 << 20), static_cast<int>(input.size()));
    EXPECT_EQ(::write(in[1], input.data(), input.size()), static_cast<ssize_t>(input.size()));
    ::close(in[1]);
    const int result = run_spawner(in[0], out[1], "program", program);
    if (code != nullptr) {
      *code = result;
    }
    ::close(in[0]);
    ::close(out[1]);
    std::string text;
    char chunk[4096];
    for (ssize_t n; (n = ::read(out[0], chunk, sizeof chunk)) > 0;) {
      text.append(chunk, static_cast<std::size_t>(n));
    }
    ::close(out[0]);
    std::vector<nlohmann::json> lines;
    std::istringstream stream(text);
    for (std::string line; std::getline(stream, line);) {
      lines.push_back(nlohmann::json::parse(line));
    }
    return lines;
  }

  std::string request(const std::vector<std::string>& argv, const std::string& log) const {
    return nlohmann::json{{"argv", argv}, {"log", (dir_ / log).string()}}.dump() + "\n";
  }

  std::string read_log(const std::string& log) const {
    std::ifstream file(dir_ / log);
    std::stringstream s;
    s << file.rdbuf();
    return s.str();
  }

  fs::path dir_;
};

/// The pids started and, for each, its code, from the spawner's output.
std::map<long, int> ends(const std::vector<nlohmann::json>& lines, std::vector<long>& started) {
  std::map<long, int> codes;
  for (const nlohmann::json& line : lines) {
    if (line.contains("started")) {
      started.push_back(line["started"].get<long>());
    } else if (line.contains("exited")) {
      EXPECT_EQ(codes.count(line["exited"].get<long>()), 0u) << line;
      codes[line["exited"].get<long>()] = line["code"].get<int>();
    }
  }
  return codes;
}

TEST_F(SpawnerTest, RunsEachRequestWithItsArgumentsAndLogAndReportsItsExitCode) {
  const auto program = [](int argc, char** argv) {
    for (int i = 0; i < argc; ++i) {
      std::printf("%s|", argv[i]);
    }
    std::fflush(stdout);
    std::fprintf(stderr, "to stderr");
    return argc;
  };
  int code = -1;
  const auto lines = run(request({"--name", "f1"}, "f1.log") + request({}, "f2.log") +
                             request({"a", "b", "c"}, "f3.log"),
                         program, &code);
  EXPECT_EQ(code, 0);
  std::vector<long> started;
  const std::map<long, int> codes = ends(lines, started);
  ASSERT_EQ(started.size(), 3u);
  ASSERT_EQ(codes.size(), 3u);
  EXPECT_EQ(codes.at(started[0]), 3);
  EXPECT_EQ(codes.at(started[1]), 1);
  EXPECT_EQ(codes.at(started[2]), 4);
  EXPECT_EQ(read_log("f1.log"), "program|--name|f1|to stderr");
  EXPECT_EQ(read_log("f2.log"), "program|to stderr");
  EXPECT_EQ(read_log("f3.log"), "program|a|b|c|to stderr");
  // Each "started" comes before its "exited".
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].contains("exited")) {
      bool seen = false;
      for (std::size_t j = 0; j < i; ++j) {
        seen = seen || lines[j].value("started", -1L) == lines[i]["exited"].get<long>();
      }
      EXPECT_TRUE(seen) << lines[i];
    }
  }
}

TEST_F(SpawnerTest, ReportsAChildEndedByASignalAsMinusTheSignal) {
  const auto program = [](int, char**) {
    ::kill(::getpid(), SIGKILL);
    return 0;
  };
  std::vector<long> started;
  const std::map<long, int> codes = ends(run(request({}, "k.log"), program), started);
  ASSERT_EQ(started.size(), 1u);
  EXPECT_EQ(codes.at(started[0]), -SIGKILL);
}

TEST_F(SpawnerTest, ChildrenRunAtTheSpawnersAddressesInSessionsOfTheirOwnWithoutInput) {
  const auto program = [](int, char**) {
    char byte;
    std::printf("%ju %ju %d %d",
                static_cast<std::uintmax_t>(reinterpret_cast<std::uintptr_t>(&run_spawner)),
                static_cast<std::uintmax_t>(reinterpret_cast<std::uintptr_t>(&std::printf)),
                ::getsid(0) == ::getpid() ? 1 : 0, static_cast<int>(::read(0, &byte, 1)));
    return 0;
  };
  run(request({}, "a.log") + request({}, "b.log"), program);
  std::ostringstream expected;
  expected << reinterpret_cast<std::uintptr_t>(&run_spawner) << ' '
           << reinterpret_cast<std::uintptr_t>(&std::printf) << " 1 0";
  EXPECT_EQ(read_log("a.log"), expected.str());
  EXPECT_EQ(read_log("b.log"), expected.str());
}

TEST_F(SpawnerTest, ChildrenDrawDifferentNonces) {
  // The children share the spawner's memory as it was at the fork; the
  // nonces (RAND_bytes, which reseeds in a new process) must not repeat.
  (void)net::random_nonce();  // the generator seeded in the spawner first
  const auto program = [](int, char**) {
    for (const unsigned char b : net::random_nonce()) {
      std::printf("%02x", b);
    }
    return 0;
  };
  run(request({}, "a.log") + request({}, "b.log"), program);
  EXPECT_EQ(read_log("a.log").size(), 2 * net::random_nonce().size());
  EXPECT_NE(read_log("a.log"), read_log("b.log"));
}

TEST_F(SpawnerTest, NamesWhatIsWrongWithABadRequestAndStartsNothingForIt) {
  int runs = 0;
  const auto program = [&runs](int, char**) { return ++runs; };
  const auto lines =
      run("not json\n[1]\n{\"argv\": \"--name f1\", \"log\": \"x\"}\n"
          "{\"argv\": [\"--name\", 1], \"log\": \"x\"}\n{\"argv\": [], \"log\": \"\"}\n"
          "{\"argv\": [], \"log\": \"x\", \"env\": {}}\n" +
              request({}, "no/such/dir/f.log") + request({"ok"}, "ok.log") +
              "{\"argv\": [], \"log\": \"cut",
          program);
  std::vector<std::string> errors;
  for (const nlohmann::json& line : lines) {
    if (line.contains("error")) {
      errors.push_back(line["error"].get<std::string>());
    }
  }
  ASSERT_EQ(errors.size(), 8u) << nlohmann::json(lines).dump();
  EXPECT_EQ(errors[0], "request 1: not a JSON object");
  EXPECT_EQ(errors[1], "request 2: not a JSON object");
  EXPECT_EQ(errors[2], "request 3: argv: expected an array of strings");
  EXPECT_EQ(errors[3], "request 4: argv[1]: expected a string");
  EXPECT_EQ(errors[4], "request 5: log: expected the path of the child's log file");
  EXPECT_EQ(errors[5], "request 6: unknown field 'env' (fields: argv, log)");
  EXPECT_EQ(errors[6], "request 7: log " + (dir_ / "no/such/dir/f.log").string() +
                           ": No such file or directory");
  EXPECT_EQ(errors[7], "request 9: the input ended inside it (no newline)");
  std::vector<long> started;
  const std::map<long, int> codes = ends(lines, started);
  ASSERT_EQ(started.size(), 1u);  // request 8 only
  EXPECT_EQ(codes.at(started[0]), 1);
  EXPECT_EQ(runs, 0);  // the program ran in the child, not here
}

TEST_F(SpawnerTest, ALineLongerThanTheLimitEndsTheRequests) {
  const auto lines = run(std::string(100 * 1024, 'x'), [](int, char**) { return 0; });
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0]["error"],
            "request 1: longer than 65536 bytes without a newline; reading "
            "no more requests");
}

TEST_F(SpawnerTest, KeepsReapingWhenItsReaderHasGone) {
  int in[2];
  int out[2];
  ASSERT_EQ(::pipe(in), 0);
  ASSERT_EQ(::pipe(out), 0);
  ::close(out[0]);  // nobody reads the reports: every write fails with EPIPE
  const std::string input = request({}, "a.log") + request({}, "b.log");
  ASSERT_EQ(::write(in[1], input.data(), input.size()), static_cast<ssize_t>(input.size()));
  ::close(in[1]);
  const auto program = [](int, char**) {
    std::printf("ran");
    return 0;
  };
  EXPECT_EQ(run_spawner(in[0], out[1], "program", program), 0);
  ::close(in[0]);
  ::close(out[1]);
  EXPECT_EQ(read_log("a.log"), "ran");
  EXPECT_EQ(read_log("b.log"), "ran");
}

}  // namespace
}  // namespace piconet::follower
