// piconet-acl: decode, encode and inspect FIPA-ACL messages (SC00070 string
// form and SC00069 bit-efficient form).
//
//   piconet-acl decode FILE       one raw message (either form) -> one JSON object on stdout
//   piconet-acl encode FILE.json  that JSON object -> the canonical message
//                                 (--bit-efficient: its bit-efficient bytes)
//   piconet-acl frames            framed messages (either form) on stdin -> one JSON object a line
//   piconet-acl sizes FILE        string-form messages, one a line -> bytes in both forms
//   piconet-acl sizes --scenario S [--bluetooth-br]  the bytes of every step and state message
//                                 of scenario S's lockstep run in both forms (mean, min, max per
//                                 follower), and simulate()'s formation error under S's link
//                                 models (or bluetooth-br) with messages sized in each form
//
// FILE may be "-" for stdin. Exit status: 0 ok, 1 invalid input (the error,
// with its byte offset or JSON path, on stderr, nothing on stdout), 2 usage.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "acl/bit_efficient.hpp"
#include "acl/codec.hpp"
#include "acl/expression.hpp"
#include "acl/frame.hpp"
#include "acl/message.hpp"
#include "acl/message_size.hpp"
#include "acl/ontology.hpp"
#include "common/link/link_spec.hpp"
#include "common/scenario.hpp"
#include "common/scenario_json.hpp"
#include "common/simulate.hpp"

namespace {

using Json = nlohmann::ordered_json;
using namespace piconet::acl;

/// A JSON document that does not describe a message; names the JSON path.
class JsonError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// ------------------------------------------------------------------ base64

constexpr char kBase64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string base64_encode(std::string_view in) {
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= in.size(); i += 3) {
    const unsigned v = static_cast<unsigned char>(in[i]) << 16 |
                       static_cast<unsigned char>(in[i + 1]) << 8 |
                       static_cast<unsigned char>(in[i + 2]);
    out += kBase64[(v >> 18) & 63];
    out += kBase64[(v >> 12) & 63];
    out += kBase64[(v >> 6) & 63];
    out += kBase64[v & 63];
  }
  if (const std::size_t rest = in.size() - i; rest > 0) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (rest == 2) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out += kBase64[(v >> 18) & 63];
    out += kBase64[(v >> 12) & 63];
    out += rest == 2 ? kBase64[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string base64_decode(std::string_view in, const std::string& path) {
  if (in.size() % 4 != 0) throw JsonError(path + ": base64 length must be a multiple of 4");
  std::string out;
  out.reserve(in.size() / 4 * 3);
  auto value = [&](char c, std::size_t at) -> unsigned {
    if (c >= 'A' && c <= 'Z') return static_cast<unsigned>(c - 'A');
    if (c >= 'a' && c <= 'z') return static_cast<unsigned>(c - 'a' + 26);
    if (c >= '0' && c <= '9') return static_cast<unsigned>(c - '0' + 52);
    if (c == '+') return 62;
    if (c == '/') return 63;
    throw JsonError(path + ": invalid base64 character at position " + std::to_string(at));
  };
  for (std::size_t i = 0; i < in.size(); i += 4) {
    const bool last = i + 4 == in.size();
    const std::size_t pad = last ? (in[i + 3] == '=') + (in[i + 2] == '=' && in[i + 3] == '=') : 0;
    unsigned v = value(in[i], i) << 18 | value(in[i + 1], i + 1) << 12;
    if (pad < 2) v |= value(in[i + 2], i + 2) << 6;
    if (pad < 1) v |= value(in[i + 3], i + 3);
    out += static_cast<char>((v >> 16) & 0xff);
    if (pad < 2) out += static_cast<char>((v >> 8) & 0xff);
    if (pad < 1) out += static_cast<char>(v & 0xff);
  }
  return out;
}

// ------------------------------------------------------- message -> JSON

Json expression_to_json(const Expression& e) {
  if (e.kind != Expression::Kind::kList) return e.text;
  Json items = Json::array();
  for (const auto& item : e.items) items.push_back(expression_to_json(item));
  return items;
}

Json user_params_to_json(const std::vector<UserParameter>& params) {
  Json out = Json::object();
  for (const auto& [name, value] : params) out[name] = expression_to_json(value);
  return out;
}

Json aid_to_json(const AgentIdentifier& aid) {
  Json resolvers = Json::array();
  for (const auto& r : aid.resolvers) resolvers.push_back(aid_to_json(r));
  return Json{{"name", aid.name},
              {"addresses", aid.addresses},
              {"resolvers", std::move(resolvers)},
              {"user_params", user_params_to_json(aid.user_params)}};
}

Json names(const std::vector<AgentIdentifier>& aids) {
  Json out = Json::array();
  for (const auto& a : aids) out.push_back(a.name);
  return out;
}

Json aids_to_json(const std::vector<AgentIdentifier>& aids) {
  Json out = Json::array();
  for (const auto& a : aids) out.push_back(aid_to_json(a));
  return out;
}

Json message_to_json(const Message& m) {
  Json j;
  j["performative"] = std::string(to_string(m.performative));
  j["sender"] = m.sender ? Json(m.sender->name) : Json(nullptr);
  j["receivers"] = names(m.receivers);
  if (m.content && !is_valid_utf8(*m.content)) {
    j["content_b64"] = base64_encode(*m.content);
  } else {
    j["content"] = m.content ? Json(*m.content) : Json(nullptr);
  }
  Json params = Json::object();
  if (!m.reply_to.empty()) params["reply-to"] = names(m.reply_to);
  const std::pair<const char*, const std::optional<Expression>*> standard[] = {
      {"language", &m.language},
      {"encoding", &m.encoding},
      {"ontology", &m.ontology},
      {"protocol", &m.protocol},
      {"conversation-id", &m.conversation_id},
      {"reply-with", &m.reply_with},
      {"in-reply-to", &m.in_reply_to},
      {"reply-by", &m.reply_by},
  };
  for (const auto& [name, value] : standard) {
    if (*value) params[name] = expression_to_json(**value);
  }
  j["params"] = std::move(params);
  j["user_params"] = user_params_to_json(m.user_params);
  j["sender_aid"] = m.sender ? aid_to_json(*m.sender) : Json(nullptr);
  j["receiver_aids"] = aids_to_json(m.receivers);
  j["reply_to_aids"] = aids_to_json(m.reply_to);
  return j;
}

// ------------------------------------------------------- JSON -> message

const Json& require(const Json& j, const char* type_name, bool ok, const std::string& path) {
  if (!ok) throw JsonError(path + " = " + j.dump() + ": must be " + type_name);
  return j;
}

std::string json_string(const Json& j, const std::string& path) {
  return require(j, "a string", j.is_string(), path).get<std::string>();
}

/// A JSON value as an expression: arrays are lists; a string is a number,
/// DateTime or word when it reads as one, else a string; a JSON number is a
/// number token as JSON wrote it.
Expression json_to_expression(const Json& j, const std::string& path) {
  if (j.is_array()) {
    std::vector<Expression> items;
    items.reserve(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) {
      items.push_back(json_to_expression(j[i], path + "[" + std::to_string(i) + "]"));
    }
    return Expression::list(std::move(items));
  }
  if (j.is_number()) return Expression::number(j.dump());
  const std::string s = json_string(j, path);
  switch (classify_atom(s)) {
    case AtomKind::kNumber:
      return Expression::number(s);
    case AtomKind::kDateTime:
      return Expression::date_time(s);
    case AtomKind::kWord:
      return Expression::word(s);
    case AtomKind::kInvalid:
      break;
  }
  return Expression::string(s);
}

std::vector<UserParameter> json_to_user_params(const Json& j, const std::string& path) {
  require(j, "an object", j.is_object(), path);
  std::vector<UserParameter> out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    out.emplace_back(it.key(), json_to_expression(it.value(), path + "." + it.key()));
  }
  return out;
}

AgentIdentifier json_to_aid(const Json& j, const std::string& path) {
  require(j, "an agent-identifier object", j.is_object(), path);
  AgentIdentifier aid;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = it.key();
    const std::string at = path + "." + key;
    const Json& v = it.value();
    if (key == "name") {
      aid.name = json_string(v, at);
    } else if (key == "addresses") {
      require(v, "an array of strings", v.is_array(), at);
      for (std::size_t i = 0; i < v.size(); ++i) {
        aid.addresses.push_back(json_string(v[i], at + "[" + std::to_string(i) + "]"));
      }
    } else if (key == "resolvers") {
      require(v, "an array of agent-identifiers", v.is_array(), at);
      for (std::size_t i = 0; i < v.size(); ++i) {
        aid.resolvers.push_back(json_to_aid(v[i], at + "[" + std::to_string(i) + "]"));
      }
    } else if (key == "user_params") {
      aid.user_params = json_to_user_params(v, at);
    } else {
      throw JsonError(at + ": unknown key (expected name, addresses, resolvers, user_params)");
    }
  }
  if (!j.contains("name")) throw JsonError(path + ".name: missing");
  return aid;
}

std::vector<AgentIdentifier> json_to_aids(const Json& j, const std::string& path) {
  require(j, "an array", j.is_array(), path);
  std::vector<AgentIdentifier> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    out.push_back(json_to_aid(j[i], path + "[" + std::to_string(i) + "]"));
  }
  return out;
}

/// AIDs from a list of names (when the *_aids key is absent).
std::vector<AgentIdentifier> json_names_to_aids(const Json& j, const std::string& path) {
  require(j, "an array of names", j.is_array(), path);
  std::vector<AgentIdentifier> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    out.push_back(
        AgentIdentifier{json_string(j[i], path + "[" + std::to_string(i) + "]"), {}, {}, {}});
  }
  return out;
}

Message json_to_message(const Json& j) {
  require(j, "an object", j.is_object(), "$");
  static const char* const kKeys[] = {"performative",  "sender",       "receivers",   "content",
                                      "content_b64",   "params",       "user_params", "sender_aid",
                                      "receiver_aids", "reply_to_aids"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    for (const char* k : kKeys) known = known || it.key() == k;
    if (!known) throw JsonError("$." + it.key() + ": unknown key");
  }
  Message m;
  if (!j.contains("performative")) throw JsonError("$.performative: missing");
  const std::string perf = json_string(j["performative"], "$.performative");
  const auto p = performative_from_string(perf);
  if (!p) throw JsonError("$.performative = \"" + perf + "\": not one of the 22 FIPA acts");
  m.performative = *p;

  if (j.contains("sender_aid") && !j["sender_aid"].is_null()) {
    m.sender = json_to_aid(j["sender_aid"], "$.sender_aid");
  } else if (j.contains("sender") && !j["sender"].is_null()) {
    m.sender = AgentIdentifier{json_string(j["sender"], "$.sender"), {}, {}, {}};
  }
  if (j.contains("receiver_aids")) {
    m.receivers = json_to_aids(j["receiver_aids"], "$.receiver_aids");
  } else if (j.contains("receivers")) {
    m.receivers = json_names_to_aids(j["receivers"], "$.receivers");
  }
  if (j.contains("content_b64")) {
    m.content = base64_decode(json_string(j["content_b64"], "$.content_b64"), "$.content_b64");
  } else if (j.contains("content") && !j["content"].is_null()) {
    m.content = json_string(j["content"], "$.content");
  }
  if (j.contains("reply_to_aids")) m.reply_to = json_to_aids(j["reply_to_aids"], "$.reply_to_aids");

  if (j.contains("params")) {
    const Json& params = j["params"];
    require(params, "an object", params.is_object(), "$.params");
    for (auto it = params.begin(); it != params.end(); ++it) {
      const std::string& key = it.key();
      const std::string at = "$.params." + key;
      const Json& v = it.value();
      if (key == "reply-to") {
        if (!j.contains("reply_to_aids")) m.reply_to = json_names_to_aids(v, at);
        continue;
      }
      Expression e = json_to_expression(v, at);
      if (key == "language") {
        m.language = std::move(e);
      } else if (key == "encoding") {
        m.encoding = std::move(e);
      } else if (key == "ontology") {
        m.ontology = std::move(e);
      } else if (key == "protocol") {
        if (e.kind != Expression::Kind::kWord)
          throw JsonError(at + " = " + v.dump() + ": must be a word");
        m.protocol = std::move(e);
      } else if (key == "conversation-id") {
        m.conversation_id = std::move(e);
      } else if (key == "reply-with") {
        m.reply_with = std::move(e);
      } else if (key == "in-reply-to") {
        m.in_reply_to = std::move(e);
      } else if (key == "reply-by") {
        if (e.kind != Expression::Kind::kDateTime) {
          throw JsonError(at + " = " + v.dump() +
                          ": must be a DateTime YYYYMMDDThhmmssmmm[letter]");
        }
        m.reply_by = std::move(e);
      } else {
        throw JsonError(at + ": not a standard parameter (user parameters go in user_params)");
      }
    }
  }
  if (j.contains("user_params"))
    m.user_params = json_to_user_params(j["user_params"], "$.user_params");
  return m;
}

// ---------------------------------------------------------------- commands

std::string read_all(const std::string& path) {
  if (path == "-") {
    std::string data;
    char buf[1 << 16];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, stdin)) > 0) data.append(buf, n);
    return data;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void print_line(const Json& j) {
  const std::string s = j.dump(-1, ' ', false, Json::error_handler_t::replace) + "\n";
  std::fwrite(s.data(), 1, s.size(), stdout);
}

int decode(const std::string& path) {
  const std::string data = read_all(path);
  const Message m = decode_any(data);
  print_line(message_to_json(m));
  return 0;
}

int encode(const std::string& path, bool bit_efficient) {
  const std::string data = read_all(path);
  Json j;
  try {
    j = Json::parse(data);
  } catch (const Json::parse_error& e) {
    throw JsonError(std::string("invalid JSON: ") + e.what());
  }
  const Message m = json_to_message(j);
  const std::string out = bit_efficient ? encode_bit_efficient(m) : encode_message(m) + "\n";
  std::fwrite(out.data(), 1, out.size(), stdout);
  return 0;
}

int frames() {
  FrameDecoder decoder;
  int status = 0;
  std::uint64_t index = 0;
  std::uint64_t frame_start = 0;  // frames are contiguous from the start of the stream
  auto drain = [&] {
    while (auto body = decoder.next()) {
      try {
        print_line(message_to_json(decode_any(*body)));
      } catch (const ParseError& e) {
        std::fflush(stdout);
        std::fprintf(stderr, "piconet-acl: frame %llu at stream offset %llu: %s\n",
                     static_cast<unsigned long long>(index),
                     static_cast<unsigned long long>(frame_start), e.what());
        status = 1;
      }
      frame_start += kFrameHeaderBytes + body->size();
      ++index;
    }
  };
  std::vector<char> buf(1 << 16);
  std::size_t n;
  try {
    while ((n = std::fread(buf.data(), 1, buf.size(), stdin)) > 0) {
      decoder.feed(std::string_view(buf.data(), n));
      drain();
    }
    decoder.finish();
  } catch (const FrameError& e) {
    drain();  // frames completed before the refused one still count
    std::fflush(stdout);
    std::fprintf(stderr, "piconet-acl: %s\n", e.what());
    return 1;
  }
  std::fflush(stdout);
  return status;
}

int sizes(const std::string& path) {
  const std::string data = read_all(path);
  std::printf("%-16s %8s %14s\n", "performative", "string", "bit-efficient");
  std::size_t start = 0;
  while (start < data.size()) {
    std::size_t end = data.find('\n', start);
    if (end == std::string::npos) end = data.size();
    const std::string_view line(data.data() + start, end - start);
    start = end + 1;
    if (line.empty()) continue;
    const Message m = parse_message(line);
    std::printf("%-16s %8zu %14zu\n", std::string(to_string(m.performative)).c_str(),
                encode_message(m).size(), encode_bit_efficient(m).size());
  }
  return 0;
}

/// Mean, min and max of message sizes.
struct SizeStats {
  double sum = 0.0;
  std::size_t n = 0, min = SIZE_MAX, max = 0;
  void add(std::size_t bytes) {
    sum += static_cast<double>(bytes);
    ++n;
    min = std::min(min, bytes);
    max = std::max(max, bytes);
  }
  Json json() const {
    return Json{
        {"mean", n ? sum / static_cast<double>(n) : 0.0}, {"min", n ? min : 0}, {"max", max}};
  }
};

/// The step and state messages of a lockstep run of `scenario_path`, as the
/// leader and each follower write them (ontology::encode, the frame body),
/// from the poses and inputs of simulate(): a step to follower i carries the
/// robots it follows at t_k, its reply its own. :sent, a wall clock, is
/// taken as 1797100200.1234567 + t_k (ten digits before the point, as in
/// 2026).
/// The formation error of each follower of simulate() under `scenario`'s
/// link models with messages sized in each representation.
Json formation_error_by_encoding(const piconet::Scenario& scenario) {
  Json out = Json::object();
  for (const auto& [name, sizer] : {std::pair<const char*, piconet::link::MessageSizer>{
                                        "string", piconet::link::nominal_message_size},
                                    std::pair<const char*, piconet::link::MessageSizer>{
                                        "bit-efficient", bit_efficient_message_size}}) {
    const piconet::SimulationResult run = piconet::simulate(scenario, sizer);
    Json robots = Json::object();
    for (const auto& r : run.summary.robots) {
      if (!r.formation_error) continue;
      robots[r.name] = {{"mean", r.formation_error->mean},
                        {"max", r.formation_error->max},
                        {"final", r.formation_error->final}};
    }
    out[name] = robots;
  }
  return out;
}

int scenario_sizes(const std::string& scenario_path, bool bluetooth_br) {
  namespace ont = ontology;
  piconet::Scenario scenario = piconet::load_scenario(scenario_path);
  if (bluetooth_br) scenario.link = piconet::BluetoothLinkSpec{};
  const piconet::SimulationResult run = piconet::simulate(scenario);
  auto row_of = [&](const std::string& name, std::size_t k) -> const piconet::TraceRow& {
    for (const auto& r : run.robots) {
      if (r.name == name) return r.rows[k];
    }
    throw std::runtime_error("no robot " + name + " in the run");
  };
  Json followers = Json::array();
  SizeStats all_step[2], all_state[2];
  for (std::size_t i = 0; i < scenario.followers.size(); ++i) {
    const auto& spec = scenario.followers[i];
    const std::vector<std::string> followed = piconet::leaders_of(spec);
    AgentIdentifier leader{scenario.leader.name, {}, {}, {}}, self{spec.name, {}, {}, {}};
    SizeStats step_sizes[2], state_sizes[2];
    const std::size_t rows = run.robots[i + 1].rows.size();
    for (std::size_t k = 0; k < rows; ++k) {
      const piconet::TraceRow& own = run.robots[i + 1].rows[k];
      const double sent = 1797100200.1234567 + own.t;
      ont::Step step;
      step.k = static_cast<std::int64_t>(k);
      step.t = own.t;
      step.sent = sent;
      for (const auto& name : followed) {
        const piconet::TraceRow& r = row_of(name, k);
        step.robots.push_back({name, r.pose, r.twist});
      }
      const ont::Envelope to_follower{
          leader, {self}, "formation-" + spec.name, ont::step_reply_with(step.k), ""};
      ont::StepReply state;
      state.k = step.k;
      state.t = own.t;
      state.sent = sent + 0.0006716;
      state.robot = {spec.name, own.pose, own.twist};
      state.commanded = own.commanded;
      const ont::Envelope to_leader{
          self, {leader}, "formation-" + spec.name, "", ont::step_reply_with(step.k)};
      for (const auto& [content, envelope, stats] :
           {std::tuple<ont::Content, const ont::Envelope&, SizeStats*>{step, to_follower,
                                                                       step_sizes},
            std::tuple<ont::Content, const ont::Envelope&, SizeStats*>{state, to_leader,
                                                                       state_sizes}}) {
        stats[0].add(ont::encode(envelope, content).size());
        stats[1].add(encode_bit_efficient(ont::make_message(envelope, content)).size());
      }
    }
    for (int f = 0; f < 2; ++f) {
      all_step[f].sum += step_sizes[f].sum;
      all_step[f].n += step_sizes[f].n;
      all_step[f].min = std::min(all_step[f].min, step_sizes[f].min);
      all_step[f].max = std::max(all_step[f].max, step_sizes[f].max);
      all_state[f].sum += state_sizes[f].sum;
      all_state[f].n += state_sizes[f].n;
      all_state[f].min = std::min(all_state[f].min, state_sizes[f].min);
      all_state[f].max = std::max(all_state[f].max, state_sizes[f].max);
    }
    followers.push_back(Json{
        {"name", spec.name},
        {"robots_per_step", followed.size()},
        {"step", {{"string", step_sizes[0].json()}, {"bit-efficient", step_sizes[1].json()}}},
        {"state", {{"string", state_sizes[0].json()}, {"bit-efficient", state_sizes[1].json()}}}});
  }
  print_line(
      Json{{"scenario", scenario.name},
           {"steps", scenario.steps()},
           {"step", {{"string", all_step[0].json()}, {"bit-efficient", all_step[1].json()}}},
           {"state", {{"string", all_state[0].json()}, {"bit-efficient", all_state[1].json()}}},
           {"followers", followers},
           {"link", piconet::link_model_name(scenario.link)},
           {"formation_error", formation_error_by_encoding(scenario)}});
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "piconet-acl: decode, encode and inspect FIPA-ACL messages (SC00070 string form, SC00069 "
      "bit-efficient form)"};
  app.require_subcommand(1);
  std::string decode_path, encode_path;
  auto* decode_cmd = app.add_subcommand("decode", "one raw message from FILE -> one JSON object");
  decode_cmd->add_option("FILE", decode_path, "message file, - for stdin")->required();
  auto* encode_cmd = app.add_subcommand("encode", "JSON object from FILE -> canonical message");
  encode_cmd->add_option("FILE", encode_path, "JSON file, - for stdin")->required();
  bool bit_efficient = false;
  encode_cmd->add_flag("--bit-efficient", bit_efficient,
                       "write the SC00069 bit-efficient bytes instead (no newline)");
  auto* frames_cmd =
      app.add_subcommand("frames", "framed messages on stdin -> one JSON object a line");
  std::string sizes_path, scenario_path;
  auto* sizes_cmd = app.add_subcommand(
      "sizes",
      "bytes of each message in both forms: FILE (one string-form message a line), or "
      "--scenario: every step and state of its lockstep run");
  sizes_cmd->add_option("FILE", sizes_path, "message file, - for stdin");
  sizes_cmd->add_option("--scenario", scenario_path, "scenario JSON file");
  bool bluetooth_br = false;
  sizes_cmd->add_flag("--bluetooth-br", bluetooth_br,
                      "--scenario: run it with the bluetooth-br link model (defaults of "
                      "scenarios/README.md) on every link, for the formation errors");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    if (*decode_cmd) return decode(decode_path);
    if (*encode_cmd) return encode(encode_path, bit_efficient);
    if (*frames_cmd) return frames();
    if (*sizes_cmd) {
      if (scenario_path.empty() == sizes_path.empty()) {
        std::fprintf(stderr, "piconet-acl sizes: give FILE or --scenario, not both\n");
        return 2;
      }
      return scenario_path.empty() ? sizes(sizes_path)
                                   : scenario_sizes(scenario_path, bluetooth_br);
    }
  } catch (const ParseError& e) {
    std::fprintf(stderr, "piconet-acl: %s: %s\n", decode_path.c_str(), e.what());
    return 1;
  } catch (const EncodeError& e) {
    std::fprintf(stderr, "piconet-acl: %s: %s\n", encode_path.c_str(), e.what());
    return 1;
  } catch (const JsonError& e) {
    std::fprintf(stderr, "piconet-acl: %s: %s\n", encode_path.c_str(), e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "piconet-acl: %s\n", e.what());
    return 1;
  }
  return 2;
}
