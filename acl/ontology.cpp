#include "acl/ontology.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <utility>

#include "acl/codec.hpp"
#include "acl/number.hpp"

namespace piconet::acl::ontology {
namespace {

using Kind = Expression::Kind;

// ------------------------------------------------------------------ words

constexpr std::array<std::string_view, 6> kRefuseWords = {"unknown-robot", "duplicate-robot",
                                                          "piconet-full",  "bad-ontology",
                                                          "bad-protocol",  "bad-parameters"};
constexpr std::array<std::string_view, 4> kCancelWords = {"run-complete", "shutdown", "peer-lost",
                                                          "error"};
constexpr std::array<std::string_view, 5> kNotUnderstoodWords = {
    "bad-message", "bad-ontology", "bad-protocol", "bad-content", "unexpected"};
constexpr std::array<std::string_view, 2> kStatusWords = {"tracking", "braking"};
constexpr std::array<std::string_view, 2> kClockWords = {"lockstep", "realtime"};

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

// ------------------------------------------------------------ expressions

Expression word(std::string_view w) { return Expression::word(std::string(w)); }

Expression number(double d) {
  std::string text;
  append_double(d, text);
  return Expression::number(std::move(text));
}

Expression integer(std::int64_t n) { return Expression::number(std::to_string(n)); }

/// (head :key value ...) built up one pair at a time.
class Frame {
 public:
  explicit Frame(std::string_view head) { items_.push_back(word(head)); }
  Frame& add(std::string_view key, Expression value) {
    items_.push_back(Expression::word(":" + std::string(key)));
    items_.push_back(std::move(value));
    return *this;
  }
  Frame& add(std::string_view key, double d) { return add(key, number(d)); }
  Frame& add_optional(std::string_view key, const std::optional<double>& d) {
    return d ? add(key, *d) : *this;
  }
  Expression done() { return Expression::list(std::move(items_)); }

 private:
  std::vector<Expression> items_;
};

Expression pose_expression(const Pose& p) {
  return Frame("pose").add("x", p.x).add("y", p.y).add("theta", p.theta).done();
}

Expression robot_expression(const RobotReport& r) {
  return Frame("robot")
      .add("name", name_expression(r.name))
      .add("x", r.pose.x)
      .add("y", r.pose.y)
      .add("theta", r.pose.theta)
      .add("v", r.twist.v)
      .add("omega", r.twist.omega)
      .done();
}

Expression law_expression(const SbcLaw& law) {
  return Frame("sbc")
      .add("leader", name_expression(law.leader))
      .add("l-d", law.target.l_d)
      .add("phi-d", law.target.phi_d)
      .add("d", law.target.d)
      .add("k-1", law.gains.k_1)
      .add("k-2", law.gains.k_2)
      .done();
}

Expression law_expression(const SscLaw& law) {
  return Frame("ssc")
      .add("leader-1", name_expression(law.leader_1))
      .add("leader-2", name_expression(law.leader_2))
      .add("l-1d", law.target.l_1d)
      .add("l-2d", law.target.l_2d)
      .add("d", law.target.d)
      .add("min-sin", law.target.min_sin)
      .add("k-1", law.gains.k_1)
      .add("k-2", law.gains.k_2)
      .add_optional("phi-1d", law.phi_1d)
      .add_optional("phi-2d", law.phi_2d)
      .done();
}

Expression schedule_expression(const std::vector<ScheduleEntry>& schedule) {
  std::vector<Expression> items;
  items.reserve(schedule.size());
  for (const ScheduleEntry& e : schedule) {
    items.push_back(Frame("change")
                        .add("t", e.t)
                        .add_optional("l-d", e.l_d)
                        .add_optional("phi-d", e.phi_d)
                        .add_optional("l-1d", e.l_1d)
                        .add_optional("l-2d", e.l_2d)
                        .done());
  }
  return Expression::list(std::move(items));
}

Expression reason_frame(std::string_view head, std::string_view reason, const std::string& text) {
  return Frame(head).add("reason", word(reason)).add("text", Expression::string(text)).done();
}

struct ToExpression {
  Expression operator()(const Join& j) const {
    return Frame("join")
        .add("robot", name_expression(j.robot))
        .add("version", integer(j.version))
        .done();
  }
  Expression operator()(const Assignment& a) const {
    Frame f("assignment");
    f.add("robot", name_expression(a.follower.name))
        .add("dt", a.dt)
        .add("steps", integer(a.steps))
        .add("duration", a.duration)
        .add("clock", Frame("clock")
                          .add("mode", word(kClockWords[static_cast<std::size_t>(a.clock.mode)]))
                          .add("rate-hz", a.clock.rate_hz)
                          .add("stale-after", a.clock.stale_after)
                          .done())
        .add("initial-pose", pose_expression(a.follower.initial_pose))
        .add("law", std::visit([](const auto& law) { return law_expression(law); }, a.follower.law))
        .add("schedule", schedule_expression(a.follower.schedule));
    if (!a.follower.via.empty()) f.add("via", Expression::string(a.follower.via));
    return f.done();
  }
  Expression operator()(const Refusal& r) const {
    return reason_frame("refusal", to_string(r.reason), r.text);
  }
  Expression operator()(const Step& s) const {
    std::vector<Expression> robots;
    robots.reserve(s.robots.size());
    for (const RobotReport& r : s.robots) robots.push_back(robot_expression(r));
    return Frame("step")
        .add("k", integer(s.k))
        .add("t", s.t)
        .add("sent", s.sent)
        .add("robots", Expression::list(std::move(robots)))
        .done();
  }
  Expression operator()(const StepReply& r) const {
    Frame f("state");
    f.add("k", integer(r.k))
        .add("t", r.t)
        .add("sent", r.sent)
        .add("status", word(to_string(r.status)))
        .add("robot", robot_expression(r.robot));
    if (r.next) f.add("next", pose_expression(*r.next));
    return f.done();
  }
  Expression operator()(const Cancellation& c) const {
    return reason_frame("end", to_string(c.reason), c.text);
  }
  Expression operator()(const NotUnderstood& n) const {
    return reason_frame("error", to_string(n.reason), n.text);
  }
};

// ---------------------------------------------------------------- reading

[[noreturn]] void fail(const std::string& path, const std::string& message) {
  throw OntologyError(OntologyError::Kind::kContent, path, message);
}

/// "word foo", "number 1.5", "string \"a b\"", "a list of 3 items".
std::string describe(const Expression& e) {
  constexpr std::size_t kShown = 40;
  auto shown = [](const std::string& s) {
    return s.size() > kShown ? s.substr(0, kShown) + "..." : s;
  };
  switch (e.kind) {
    case Kind::kWord:
      return "word " + shown(e.text);
    case Kind::kString:
      return "string \"" + shown(e.text) + "\"";
    case Kind::kNumber:
      return "number " + shown(e.text);
    case Kind::kDateTime:
      return "date-time " + shown(e.text);
    case Kind::kList:
      if (e.items.empty()) return "an empty list";
      if (e.items.front().kind == Kind::kWord) {
        return "a list (" + shown(e.items.front().text) + " ...)";
      }
      return "a list of " + std::to_string(e.items.size()) + " items";
  }
  return "?";
}

double read_number(const Expression& e, const std::string& path) {
  if (e.kind != Kind::kNumber) fail(path, "expected a number, got " + describe(e));
  try {
    return parse_double(e.text);
  } catch (const NumberError& err) {
    fail(path, err.what());
  }
}

std::int64_t read_integer(const Expression& e, const std::string& path, std::int64_t min) {
  if (e.kind != Kind::kNumber) fail(path, "expected an integer, got " + describe(e));
  std::int64_t n = 0;
  const char* first = e.text.data() + (e.text.starts_with('+') ? 1 : 0);
  const char* last = first + e.text.size();
  const auto [end, ec] = std::from_chars(first, last, n);
  if (ec == std::errc::result_out_of_range) fail(path, e.text + " is out of the range of int64");
  if (ec != std::errc() || end != last) {
    fail(path, "expected an integer, got " + describe(e));
  }
  if (n < min) fail(path, e.text + " must be >= " + std::to_string(min));
  return n;
}

std::string read_name(const Expression& e, const std::string& path) {
  if (e.kind != Kind::kWord && e.kind != Kind::kString) {
    fail(path, "expected a name (word or string), got " + describe(e));
  }
  if (e.text.empty()) fail(path, "the name is empty");
  return e.text;
}

std::string read_text(const Expression& e, const std::string& path) {
  if (e.kind != Kind::kString && e.kind != Kind::kWord) {
    fail(path, "expected a string, got " + describe(e));
  }
  return e.text;
}

template <std::size_t N>
std::size_t read_choice(const Expression& e, const std::string& path,
                        const std::array<std::string_view, N>& words) {
  if (e.kind == Kind::kWord) {
    for (std::size_t i = 0; i < N; ++i) {
      if (iequals(e.text, words[i])) return i;
    }
  }
  std::string list;
  for (std::size_t i = 0; i < N; ++i) list += (i ? ", " : "") + std::string(words[i]);
  fail(path, "expected one of " + list + ", got " + describe(e));
}

/// The fields of (head :key value ...), looked up by key. Keys and the head
/// are case-insensitive; each key at most once; keys we do not know are
/// ignored so that later versions can add fields.
class Fields {
 public:
  Fields(const Expression& e, std::string_view head, std::string path) : path_(std::move(path)) {
    if (e.kind != Kind::kList || e.items.empty() || e.items.front().kind != Kind::kWord ||
        !iequals(e.items.front().text, head)) {
      fail(path_, "expected (" + std::string(head) + " ...), got " + describe(e));
    }
    const auto& items = e.items;
    if ((items.size() - 1) % 2 != 0) {
      fail(path_, "expected :keyword value pairs after " + std::string(head) + ", got " +
                      std::to_string(items.size() - 1) + " items");
    }
    for (std::size_t i = 1; i < items.size(); i += 2) {
      const Expression& key = items[i];
      if (key.kind != Kind::kWord || key.text.size() < 2 || key.text.front() != ':') {
        fail(path_, "expected a :keyword at item " + std::to_string(i) + ", got " + describe(key));
      }
      const std::string_view name = std::string_view(key.text).substr(1);
      for (const auto& [seen, value] : pairs_) {
        if (iequals(seen, name)) fail(path_ + "." + std::string(name), "given twice");
      }
      pairs_.emplace_back(name, &items[i + 1]);
    }
  }

  const Expression* find(std::string_view key) const {
    for (const auto& [name, value] : pairs_) {
      if (iequals(name, key)) return value;
    }
    return nullptr;
  }
  const Expression& get(std::string_view key) const {
    const Expression* e = find(key);
    if (!e) fail(path_, "missing :" + std::string(key));
    return *e;
  }
  std::string path(std::string_view key) const { return path_ + "." + std::string(key); }

  double number(std::string_view key) const { return read_number(get(key), path(key)); }
  std::optional<double> optional_number(std::string_view key) const {
    const Expression* e = find(key);
    if (!e) return std::nullopt;
    return read_number(*e, path(key));
  }
  std::int64_t integer(std::string_view key, std::int64_t min) const {
    return read_integer(get(key), path(key), min);
  }
  std::string name(std::string_view key) const { return read_name(get(key), path(key)); }
  std::string text(std::string_view key) const {
    const Expression* e = find(key);
    return e ? read_text(*e, path(key)) : std::string();
  }
  template <std::size_t N>
  std::size_t choice(std::string_view key, const std::array<std::string_view, N>& words) const {
    return read_choice(get(key), path(key), words);
  }
  /// The elements of a list value: `(a b c)`.
  const std::vector<Expression>& list(std::string_view key) const {
    const Expression& e = get(key);
    if (e.kind != Kind::kList) fail(path(key), "expected a list, got " + describe(e));
    return e.items;
  }

 private:
  std::string path_;
  std::vector<std::pair<std::string_view, const Expression*>> pairs_;
};

Pose read_pose(const Expression& e, const std::string& path) {
  const Fields f(e, "pose", path);
  return Pose{f.number("x"), f.number("y"), f.number("theta")};
}

RobotReport read_robot(const Expression& e, const std::string& path) {
  const Fields f(e, "robot", path);
  RobotReport r;
  r.name = f.name("name");
  r.pose = Pose{f.number("x"), f.number("y"), f.number("theta")};
  r.twist = Twist{f.number("v"), f.number("omega")};
  return r;
}

std::variant<SbcLaw, SscLaw> read_law(const Expression& e, const std::string& path) {
  if (e.kind == Kind::kList && !e.items.empty() && e.items.front().kind == Kind::kWord &&
      iequals(e.items.front().text, "ssc")) {
    const Fields f(e, "ssc", path);
    SscLaw law;
    law.leader_1 = f.name("leader-1");
    law.leader_2 = f.name("leader-2");
    law.target.l_1d = f.number("l-1d");
    law.target.l_2d = f.number("l-2d");
    law.target.d = f.number("d");
    law.target.min_sin = f.number("min-sin");
    law.gains.k_1 = f.number("k-1");
    law.gains.k_2 = f.number("k-2");
    law.phi_1d = f.optional_number("phi-1d");
    law.phi_2d = f.optional_number("phi-2d");
    return law;
  }
  if (!(e.kind == Kind::kList && !e.items.empty() && e.items.front().kind == Kind::kWord &&
        iequals(e.items.front().text, "sbc"))) {
    fail(path, "expected (sbc ...) or (ssc ...), got " + describe(e));
  }
  const Fields f(e, "sbc", path);
  SbcLaw law;
  law.leader = f.name("leader");
  law.target.l_d = f.number("l-d");
  law.target.phi_d = f.number("phi-d");
  law.target.d = f.number("d");
  law.gains.k_1 = f.number("k-1");
  law.gains.k_2 = f.number("k-2");
  return law;
}

Join read_join(const Fields& f) { return Join{f.name("robot"), f.integer("version", 1)}; }

Assignment read_assignment(const Fields& f) {
  Assignment a;
  a.follower.name = f.name("robot");
  a.dt = f.number("dt");
  if (!(a.dt > 0.0)) fail(f.path("dt"), format_double(a.dt) + " must be > 0");
  a.steps = f.integer("steps", 0);
  a.duration = f.number("duration");
  {
    const Fields c(f.get("clock"), "clock", f.path("clock"));
    a.clock.mode = static_cast<ClockSpec::Mode>(c.choice("mode", kClockWords));
    a.clock.rate_hz = c.number("rate-hz");
    a.clock.stale_after = c.number("stale-after");
  }
  a.follower.initial_pose = read_pose(f.get("initial-pose"), f.path("initial-pose"));
  a.follower.law = read_law(f.get("law"), f.path("law"));
  const auto& schedule = f.list("schedule");
  for (std::size_t i = 0; i < schedule.size(); ++i) {
    const Fields c(schedule[i], "change", f.path("schedule") + "[" + std::to_string(i) + "]");
    ScheduleEntry entry;
    entry.t = c.number("t");
    entry.l_d = c.optional_number("l-d");
    entry.phi_d = c.optional_number("phi-d");
    entry.l_1d = c.optional_number("l-1d");
    entry.l_2d = c.optional_number("l-2d");
    a.follower.schedule.push_back(entry);
  }
  a.follower.via = f.text("via");
  return a;
}

Step read_step(const Fields& f) {
  Step s;
  s.k = f.integer("k", 0);
  s.t = f.number("t");
  s.sent = f.number("sent");
  const auto& robots = f.list("robots");
  s.robots.reserve(robots.size());
  for (std::size_t i = 0; i < robots.size(); ++i) {
    s.robots.push_back(read_robot(robots[i], f.path("robots") + "[" + std::to_string(i) + "]"));
  }
  return s;
}

StepReply read_state(const Fields& f) {
  StepReply r;
  r.k = f.integer("k", 0);
  r.t = f.number("t");
  r.sent = f.number("sent");
  r.status = static_cast<FollowerStatus>(f.choice("status", kStatusWords));
  r.robot = read_robot(f.get("robot"), f.path("robot"));
  if (const Expression* next = f.find("next")) r.next = read_pose(*next, f.path("next"));
  return r;
}

// ---------------------------------------------------------------- envelope

[[noreturn]] void envelope_fail(OntologyError::Kind kind, const std::string& path,
                                const std::string& message) {
  throw OntologyError(kind, path, message);
}

/// The text of a word or string parameter; nullopt when absent.
std::optional<std::string> parameter_text(const std::optional<Expression>& e,
                                          const std::string& path) {
  if (!e) return std::nullopt;
  if (e->kind != Kind::kWord && e->kind != Kind::kString) {
    envelope_fail(OntologyError::Kind::kEnvelope, path,
                  "expected a word or string, got " + describe(*e));
  }
  return e->text;
}

void expect_parameter(const std::optional<Expression>& e, std::string_view name,
                      std::string_view expected, OntologyError::Kind kind) {
  const std::string path = ":" + std::string(name);
  if (!e) envelope_fail(kind, path, "missing; expected " + std::string(expected));
  if ((e->kind != Kind::kWord && e->kind != Kind::kString) || !iequals(e->text, expected)) {
    envelope_fail(kind, path, "expected " + std::string(expected) + ", got " + describe(*e));
  }
}

}  // namespace

// ------------------------------------------------------------------ public

OntologyError::OntologyError(Kind kind, std::string path, const std::string& message)
    : std::runtime_error(path + ": " + message), kind_(kind), path_(std::move(path)) {}

std::string_view to_string(RefuseReason r) { return kRefuseWords[static_cast<std::size_t>(r)]; }
std::string_view to_string(CancelReason r) { return kCancelWords[static_cast<std::size_t>(r)]; }
std::string_view to_string(NotUnderstoodReason r) {
  return kNotUnderstoodWords[static_cast<std::size_t>(r)];
}
std::string_view to_string(FollowerStatus s) { return kStatusWords[static_cast<std::size_t>(s)]; }

Performative performative_of(const Content& c) {
  struct {
    Performative operator()(const Join&) const { return Performative::kSubscribe; }
    Performative operator()(const Assignment&) const { return Performative::kAgree; }
    Performative operator()(const Refusal&) const { return Performative::kRefuse; }
    Performative operator()(const Step&) const { return Performative::kInform; }
    Performative operator()(const StepReply&) const { return Performative::kInform; }
    Performative operator()(const Cancellation&) const { return Performative::kCancel; }
    Performative operator()(const NotUnderstood&) const { return Performative::kNotUnderstood; }
  } visitor;
  return std::visit(visitor, c);
}

Expression to_expression(const Content& c) { return std::visit(ToExpression{}, c); }

std::string encode_content(const Content& c) { return encode_expression(to_expression(c)); }

Content content_from_expression(const Expression& e) {
  if (e.kind != Kind::kList || e.items.empty() || e.items.front().kind != Kind::kWord) {
    fail("content",
         "expected (join ...), (assignment ...), (refusal ...), (step ...), "
         "(state ...), (end ...) or (error ...), got " +
             describe(e));
  }
  const std::string& head = e.items.front().text;
  if (iequals(head, "join")) return read_join(Fields(e, "join", "join"));
  if (iequals(head, "assignment")) return read_assignment(Fields(e, "assignment", "assignment"));
  if (iequals(head, "step")) return read_step(Fields(e, "step", "step"));
  if (iequals(head, "state")) return read_state(Fields(e, "state", "state"));
  if (iequals(head, "refusal")) {
    const Fields f(e, "refusal", "refusal");
    return Refusal{static_cast<RefuseReason>(f.choice("reason", kRefuseWords)), f.text("text")};
  }
  if (iequals(head, "end")) {
    const Fields f(e, "end", "end");
    return Cancellation{static_cast<CancelReason>(f.choice("reason", kCancelWords)),
                        f.text("text")};
  }
  if (iequals(head, "error")) {
    const Fields f(e, "error", "error");
    return NotUnderstood{static_cast<NotUnderstoodReason>(f.choice("reason", kNotUnderstoodWords)),
                         f.text("text")};
  }
  fail("content", "unknown content (" + head +
                      " ...): expected join, assignment, refusal, step, state, end or error");
}

Content decode_content(std::string_view text) {
  Expression e;
  try {
    e = parse_expression(text);
  } catch (const ParseError& err) {
    fail("content", std::string("not an expression: ") + err.what());
  }
  return content_from_expression(e);
}

Message make_message(const Envelope& envelope, const Content& content) {
  Message m;
  m.performative = performative_of(content);
  m.sender = envelope.sender;
  m.receivers = envelope.receivers;
  m.content = encode_content(content);
  m.language = word(kLanguage);
  m.ontology = word(kOntology);
  m.protocol = word(kProtocol);
  m.conversation_id = name_expression(envelope.conversation_id);
  if (!envelope.reply_with.empty()) m.reply_with = name_expression(envelope.reply_with);
  if (!envelope.in_reply_to.empty()) m.in_reply_to = name_expression(envelope.in_reply_to);
  return m;
}

Received decode_message(const Message& m) {
  using K = OntologyError::Kind;
  expect_parameter(m.ontology, "ontology", kOntology, K::kOntology);
  expect_parameter(m.protocol, "protocol", kProtocol, K::kProtocol);
  expect_parameter(m.language, "language", kLanguage, K::kProtocol);
  switch (m.performative) {
    case Performative::kSubscribe:
    case Performative::kAgree:
    case Performative::kRefuse:
    case Performative::kInform:
    case Performative::kCancel:
    case Performative::kNotUnderstood:
      break;
    default:
      envelope_fail(K::kPerformative, "performative",
                    std::string(acl::to_string(m.performative)) +
                        " is not used in the piconet-formation conversation (subscribe, agree, "
                        "refuse, inform, cancel, not-understood)");
  }
  Received r;
  if (!m.sender || m.sender->name.empty()) envelope_fail(K::kEnvelope, ":sender", "missing");
  r.envelope.sender = *m.sender;
  if (m.receivers.empty()) envelope_fail(K::kEnvelope, ":receiver", "missing");
  r.envelope.receivers = m.receivers;
  auto id = parameter_text(m.conversation_id, ":conversation-id");
  if (!id || id->empty()) envelope_fail(K::kEnvelope, ":conversation-id", "missing");
  r.envelope.conversation_id = std::move(*id);
  r.envelope.reply_with = parameter_text(m.reply_with, ":reply-with").value_or("");
  r.envelope.in_reply_to = parameter_text(m.in_reply_to, ":in-reply-to").value_or("");
  if (!m.content) envelope_fail(K::kContent, "content", "missing");
  r.content = decode_content(*m.content);
  const Performative carried = performative_of(r.content);
  if (carried != m.performative) {
    envelope_fail(K::kPerformative, "performative",
                  std::string(acl::to_string(m.performative)) + " can not carry this content (" +
                      std::string(acl::to_string(carried)) + " carries it)");
  }
  return r;
}

std::string step_reply_with(std::int64_t k) { return "step-" + std::to_string(k); }

std::string join_reply_with(std::string_view robot) { return "join-" + std::string(robot); }

Expression name_expression(std::string_view text) {
  // Conservative: a letter or '_' first, then letters, digits and "_-.:".
  // Anything else (empty, spaces, parentheses, quotes, non-ASCII) goes as a
  // string, which every reader accepts in its place.
  auto is_alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); };
  bool ok = !text.empty() && (is_alpha(text.front()) || text.front() == '_');
  for (char c : text) {
    if (!ok) break;
    ok = is_alpha(c) || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.' || c == ':';
  }
  return ok ? Expression::word(std::string(text)) : Expression::string(std::string(text));
}

}  // namespace piconet::acl::ontology
