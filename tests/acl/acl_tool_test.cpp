// piconet-acl, run as a user would: files in, JSON or messages out, exit
// status and stderr on bad input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "acl/bit_efficient.hpp"
#include "acl/codec.hpp"

namespace piconet::acl {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using ::testing::HasSubstr;

struct ToolRun {
  int status = -1;
  std::string out, err;
};

class AclTool : public ::testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    dir_ = fs::temp_directory_path() /
           ("piconet_acl_tool_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& bytes) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }

  std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }

  /// Runs `piconet-acl ARGS [< stdin_file]`.
  ToolRun run(const std::string& args, const fs::path& stdin_file = {}) {
    const fs::path out = dir_ / "stdout", err = dir_ / "stderr";
    std::string cmd = std::string("'") + PICONET_ACL_TOOL + "' " + args;
    if (!stdin_file.empty()) cmd += " < '" + stdin_file.string() + "'";
    cmd += " > '" + out.string() + "' 2> '" + err.string() + "'";
    const int raw = std::system(cmd.c_str());
    ToolRun r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = read(out);
    r.err = read(err);
    return r;
  }

  Json decode(const std::string& message) {
    const ToolRun r = run("decode '" + write("in.acl", message).string() + "'");
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(r.err, "");
    return Json::parse(r.out);
  }

  fs::path dir_;
};

constexpr const char* kFull =
    "(QUERY-REF :sender (agent-identifier :name leader@p :addresses (sequence tcp://h:1) "
    ":resolvers (sequence (agent-identifier :name ams@p)) :X-role lead) "
    ":receiver (set (agent-identifier :name f1) (agent-identifier :name f2)) "
    ":reply-to (set (agent-identifier :name log)) :content \"(step :k 12)\" "
    ":language fipa-sl :encoding #5\"utf 8 :ontology (piconet \"formation v1\" (3 -0.50)) "
    ":protocol fipa-query :conversation-id run-7 :reply-with 0012 :in-reply-to +1.5e3 "
    ":reply-by 20261212T183000000Z :X-Hops 3 :X-path (a b))";

TEST_F(AclTool, DecodePrintsTheSpecifiedJson) {
  const Json j = decode(kFull);
  const Json expected = Json::parse(R"json({
    "performative": "query-ref",
    "sender": "leader@p",
    "receivers": ["f1", "f2"],
    "content": "(step :k 12)",
    "params": {
      "reply-to": ["log"],
      "language": "fipa-sl",
      "encoding": "utf 8",
      "ontology": ["piconet", "formation v1", ["3", "-0.50"]],
      "protocol": "fipa-query",
      "conversation-id": "run-7",
      "reply-with": "0012",
      "in-reply-to": "+1.5e3",
      "reply-by": "20261212T183000000Z"
    },
    "user_params": {"X-Hops": "3", "X-path": ["a", "b"]},
    "sender_aid": {"name": "leader@p", "addresses": ["tcp://h:1"],
                   "resolvers": [{"name": "ams@p", "addresses": [], "resolvers": [],
                                  "user_params": {}}],
                   "user_params": {"X-role": "lead"}},
    "receiver_aids": [
      {"name": "f1", "addresses": [], "resolvers": [], "user_params": {}},
      {"name": "f2", "addresses": [], "resolvers": [], "user_params": {}}],
    "reply_to_aids": [{"name": "log", "addresses": [], "resolvers": [], "user_params": {}}]
  })json");
  EXPECT_EQ(j, expected) << j.dump(2);
}

TEST_F(AclTool, DecodeOfAMinimalMessageHasNullsAndEmpties) {
  const Json j = decode("(cancel)\n");
  EXPECT_EQ(j, Json::parse(R"json({"performative": "cancel", "sender": null, "receivers": [],
      "content": null, "params": {}, "user_params": {}, "sender_aid": null,
      "receiver_aids": [], "reply_to_aids": []})json"));
}

TEST_F(AclTool, ContentThatIsNotUtf8TravelsAsBase64) {
  // base64("\xff\xfeMan") = "//5NYW4=" (RFC 4648 alphabet, computed by hand).
  const Json j = decode("(inform :content #5\"\xff\xfeMan)");
  EXPECT_FALSE(j.contains("content"));
  EXPECT_EQ(j["content_b64"], "//5NYW4=");
  const Json utf8 = decode("(inform :content #5\"caf\xc3\xa9)");
  EXPECT_EQ(utf8["content"], "caf\xc3\xa9");
  EXPECT_FALSE(utf8.contains("content_b64"));
}

TEST_F(AclTool, InvalidInputExitsOneWithTheOffsetOnStderrAndNothingOnStdout) {
  const ToolRun r = run("decode '" + write("bad.acl", "(inform :receiver x)").string() + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.out, "");
  EXPECT_THAT(r.err, HasSubstr("offset 18: expected '(' after :receiver"));
  const ToolRun missing = run("decode '" + (dir_ / "nope.acl").string() + "'");
  EXPECT_EQ(missing.status, 1);
  EXPECT_EQ(missing.out, "");
  EXPECT_THAT(missing.err, HasSubstr("cannot open"));
}

TEST_F(AclTool, UsageErrorsExitTwo) {
  EXPECT_EQ(run("").status, 2);
  EXPECT_EQ(run("transmogrify x").status, 2);
  EXPECT_EQ(run("decode").status, 2);
}

TEST_F(AclTool, EncodeIsTheReverseOfDecode) {
  for (const std::string& message :
       {std::string(kFull), std::string("(inform :content #5\"\xff\xfeMan)"),
        std::string("(agree :sender (agent-identifier :name l) :content \"a\\\"b\")")}) {
    const Json j = decode(message);
    const ToolRun r = run("encode '" + write("m.json", j.dump()).string() + "'");
    ASSERT_EQ(r.status, 0) << r.err;
    // Same message, in canonical form; decoding it gives the same JSON.
    EXPECT_EQ(parse_message(r.out), parse_message(message)) << r.out;
    EXPECT_EQ(decode(r.out), j);
  }
}

TEST_F(AclTool, EncodeFromNamesOnly) {
  const ToolRun r = run("encode '" +
                        write("m.json", R"json({"performative": "Inform", "sender": "leader",
                        "receivers": ["f1"], "content": "(step :k 1)",
                        "params": {"reply-to": ["f2"], "ontology": "piconet-formation",
                                   "reply-with": 12}})json")
                            .string() +
                        "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out,
            "(inform :sender (agent-identifier :name leader) :receiver (set (agent-identifier "
            ":name f1)) :reply-to (set (agent-identifier :name f2)) :content \"(step :k 1)\" "
            ":ontology piconet-formation :reply-with 12)\n");
}

TEST_F(AclTool, EncodeErrorsNameTheJsonPath) {
  const struct {
    const char* json;
    const char* error;
  } cases[] = {
      {R"json({"performative": "tell"})json",
       "$.performative = \"tell\": not one of the 22 FIPA acts"},
      {R"json({"sender": "x"})json", "$.performative: missing"},
      {R"json({"performative": "inform", "params": {"colour": "red"}})json",
       "$.params.colour: not a standard parameter"},
      {R"json({"performative": "inform", "params": {"reply-by": "soon"}})json",
       "$.params.reply-by = \"soon\": must be a DateTime"},
      {R"json({"performative": "inform", "receiver_aids": [{"addresses": []}]})json",
       "$.receiver_aids[0].name: missing"},
      {R"json({"performative": "inform", "content": 3})json", "$.content = 3: must be a string"},
      {R"json({"performative": "inform", "sender": "7up"})json", "agent-identifier :name = '7up'"},
      {R"json({"performative": "inform", "user_params": {"color": "red"}})json",
       "user parameter name = 'color': must be X-"},
      {R"json({"performative": )json", "invalid JSON"},
      {R"json({"performative": "inform", "extra": 1})json", "$.extra: unknown key"},
  };
  for (const auto& c : cases) {
    const ToolRun r = run("encode '" + write("bad.json", c.json).string() + "'");
    EXPECT_EQ(r.status, 1) << c.json;
    EXPECT_EQ(r.out, "") << c.json;
    EXPECT_THAT(r.err, HasSubstr(c.error)) << c.json;
  }
}

std::string frame(const std::string& body) {
  const auto n = static_cast<std::uint32_t>(body.size());
  std::string out;
  out += static_cast<char>(n >> 24);
  out += static_cast<char>(n >> 16);
  out += static_cast<char>(n >> 8);
  out += static_cast<char>(n);
  return out + body;
}

TEST_F(AclTool, BitEfficientEncodeAndDecodeGiveTheSameJson) {
  // encode --bit-efficient writes the SC00069 bytes; decode reads either
  // form (acl/PROTOCOL.md section 12), and the JSON is the same.
  const Json j = decode(kFull);
  const ToolRun r = run("encode --bit-efficient '" + write("m.json", j.dump()).string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, encode_bit_efficient(parse_message(kFull)));
  EXPECT_EQ(decode(r.out), j);
  // A malformed body: exit 1, its offset on stderr.
  const ToolRun bad =
      run("decode '" + write("bad.bin", std::string("\xfa\x10\x08\x0e", 4)).string() + "'");
  EXPECT_EQ(bad.status, 1);
  EXPECT_EQ(bad.out, "");
  EXPECT_THAT(bad.err, HasSubstr("offset 3: unknown message parameter code 0x0E"));
}

TEST_F(AclTool, SizesPrintsTheBytesOfEachMessageInBothForms) {
  const std::string a = "(inform :content \"x\")", b = kFull;
  const ToolRun r = run("sizes '" + write("m.acl", a + "\n" + b + "\n").string() + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto line = [](const std::string& performative, std::size_t string_bytes,
                       std::size_t bit_bytes) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%-16s %8zu %14zu\n", performative.c_str(), string_bytes,
                  bit_bytes);
    return std::string(buf);
  };
  EXPECT_EQ(r.out, "performative       string  bit-efficient\n" +
                       line("inform", a.size(), encode_bit_efficient(parse_message(a)).size()) +
                       line("query-ref", encode_message(parse_message(b)).size(),
                            encode_bit_efficient(parse_message(b)).size()));
  EXPECT_EQ(run("sizes").status, 2);  // FILE or --scenario
}

TEST_F(AclTool, FramesPrintsOneJsonObjectALine) {
  // Frame 0 is 4 + 21 bytes long, so frame 1 starts at stream offset 25.
  const fs::path in =
      write("capture.bin", frame("(inform :content \"a\")") + frame("(bogus)") + frame("(cancel)"));
  const ToolRun r = run("frames", in);
  EXPECT_EQ(r.status, 1);  // one bad frame, the others still printed
  EXPECT_THAT(r.err, HasSubstr("frame 1 at stream offset 25: offset 1: unknown performative"));
  const auto first_newline = r.out.find('\n');
  ASSERT_NE(first_newline, std::string::npos);
  EXPECT_EQ(Json::parse(r.out.substr(0, first_newline))["content"], "a");
  EXPECT_EQ(Json::parse(r.out.substr(first_newline + 1))["performative"], "cancel");
}

TEST_F(AclTool, FramesOfAGoodCaptureExitZero) {
  const ToolRun r = run("frames", write("ok.bin", frame("(agree)") + frame("(cancel)")));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 2);
}

TEST_F(AclTool, FramesStreamEndingInsideAFrameExitsOne) {
  const std::string whole = frame("(agree)");
  const ToolRun r = run("frames", write("cut.bin", whole + whole.substr(0, 6)));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1);  // the whole frame still printed
  EXPECT_NE(r.err, "");
}

}  // namespace
}  // namespace piconet::acl
