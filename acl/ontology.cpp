#include "acl/ontology.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <utility>

#include "acl/bounds.hpp"
#include "acl/codec.hpp"
#include "acl/number.hpp"

namespace piconet::acl::ontology {
namespace {

using Kind = Expression::Kind;

// ------------------------------------------------------------------ words

constexpr std::array<std::string_view, 6> kRefuseWords = {"unknown-robot", "duplicate-robot",
                                                          "piconet-full",  "bad-ontology",
                                                          "bad-protocol",  "bad-parameters"};
constexpr std::array<std::string_view, 5> kCancelWords = {"run-complete", "shutdown", "peer-lost",
                                                          "error", "handover"};
/// In HandoverReason's order.
constexpr std::array<std::string_view, 3> kHandoverWords = {"scheduled", "lost", "silent"};
constexpr std::array<std::string_view, 5> kNotUnderstoodWords = {
    "bad-message", "bad-ontology", "bad-protocol", "bad-content", "unexpected"};
constexpr std::array<std::string_view, 2> kStatusWords = {"tracking", "braking"};
constexpr std::array<std::string_view, 2> kClockWords = {"lockstep", "realtime"};
/// In SensingMode's order.
constexpr std::array<std::string_view, 3> kSensingWords = {"communicated", "observed", "fused"};
// In the order of StaleAction.
constexpr std::array<std::string_view, 5> kActionWords = {"hold", "brake", "extrapolate", "fresh",
                                                          "waiting"};

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

// ---------------------------------------------------------------- writing
//
// Contents are written straight to text, in the canonical form of
// encode_expression (one space between items, no space inside parentheses),
// without building an Expression tree first: the per-step messages are on
// the hot path of every run. Strings go through the codec's encoder.

}  // namespace

bool is_safe_word(std::string_view text) {
  // Conservative: a letter or '_' first, then letters, digits and "_-.:".
  auto is_alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); };
  if (text.empty() || !(is_alpha(text.front()) || text.front() == '_')) return false;
  return std::all_of(text.begin(), text.end(), [&](char c) {
    return is_alpha(c) || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.' || c == ':';
  });
}

namespace {

/// Appends one record (head :key value ...) to a string.
class Writer {
 public:
  explicit Writer(std::string& out) : out_(out) {}

  Writer& open(std::string_view head) {
    out_ += '(';
    out_ += head;
    return *this;
  }
  Writer& close() {
    out_ += ')';
    return *this;
  }
  /// " :key " then the caller writes the value.
  Writer& key(std::string_view k) {
    out_ += " :";
    out_ += k;
    out_ += ' ';
    return *this;
  }
  Writer& number(std::string_view k, double d) {
    key(k);
    append_double(d, out_);
    return *this;
  }
  Writer& optional_number(std::string_view k, const std::optional<double>& d) {
    return d ? number(k, *d) : *this;
  }
  Writer& integer(std::string_view k, std::int64_t n) {
    key(k);
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, n);
    out_.append(buf, r.ptr);
    return *this;
  }
  /// An integer list item.
  Writer& integer_value(std::int64_t n) {
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, n);
    out_.append(buf, r.ptr);
    return *this;
  }
  Writer& word(std::string_view k, std::string_view w) {
    key(k);
    out_ += w;
    return *this;
  }
  Writer& name(std::string_view k, std::string_view n) {
    key(k);
    if (is_safe_word(n)) {
      out_ += n;
    } else {
      encode_expression(Expression::string(std::string(n)), out_);
    }
    return *this;
  }
  /// A name as a list item (a word when safe, else a string).
  Writer& name_value(std::string_view n) {
    if (is_safe_word(n)) {
      out_ += n;
    } else {
      encode_expression(Expression::string(std::string(n)), out_);
    }
    return *this;
  }
  /// " :key (NAME ...)"; "()" when there are none.
  Writer& names(std::string_view k, const std::vector<std::string>& names) {
    key(k).raw('(');
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (i > 0) space();
      name_value(names[i]);
    }
    return raw(')');
  }
  Writer& string(std::string_view k, const std::string& s) {
    key(k);
    encode_expression(Expression::string(s), out_);
    return *this;
  }
  Writer& pose(std::string_view k, const Pose& p) {
    key(k);
    open("pose").number("x", p.x).number("y", p.y).number("theta", p.theta).close();
    return *this;
  }
  Writer& twist(std::string_view k, const Twist& u) {
    key(k);
    open("twist").number("v", u.v).number("omega", u.omega).close();
    return *this;
  }
  Writer& robot(const RobotReport& r) {
    open("robot").name("name", r.name).number("x", r.pose.x).number("y", r.pose.y);
    number("theta", r.pose.theta).number("v", r.twist.v).number("omega", r.twist.omega);
    return close();
  }
  /// Separator between the items of a list value.
  Writer& space() {
    out_ += ' ';
    return *this;
  }
  Writer& raw(char c) {
    out_ += c;
    return *this;
  }

 private:
  std::string& out_;
};

void write_law(Writer& w, const SbcLaw& law) {
  w.open("sbc").name("leader", law.leader).number("l-d", law.target.l_d);
  w.number("phi-d", law.target.phi_d).number("d", law.target.d);
  w.number("k-1", law.gains.k_1).number("k-2", law.gains.k_2).close();
}

void write_law(Writer& w, const SscLaw& law) {
  w.open("ssc").name("leader-1", law.leader_1).name("leader-2", law.leader_2);
  w.number("l-1d", law.target.l_1d).number("l-2d", law.target.l_2d).number("d", law.target.d);
  w.number("min-sin", law.target.min_sin);
  w.number("k-1", law.gains.k_1).number("k-2", law.gains.k_2);
  w.optional_number("phi-1d", law.phi_1d).optional_number("phi-2d", law.phi_2d).close();
}

struct WriteContent {
  std::string& out;

  void operator()(const Join& j) const {
    Writer w(out);
    w.open("join").name("robot", j.robot).integer("version", j.version);
    if (j.pose) w.pose("pose", *j.pose);
    if (j.listen) w.string("listen", *j.listen);
    w.close();
  }
  void operator()(const Assignment& a) const {
    Writer w(out);
    w.open("assignment").name("robot", a.follower.name).number("dt", a.dt);
    w.integer("steps", a.steps).number("duration", a.duration);
    w.key("clock")
        .open("clock")
        .word("mode", kClockWords[static_cast<std::size_t>(a.clock.mode)])
        .number("rate-hz", a.clock.rate_hz)
        .number("stale-after", a.clock.stale_after)
        .close();
    w.pose("initial-pose", a.follower.initial_pose);
    w.key("law");
    std::visit([&](const auto& law) { write_law(w, law); }, a.follower.law);
    w.key("schedule").raw('(');
    for (std::size_t i = 0; i < a.follower.schedule.size(); ++i) {
      const ScheduleEntry& e = a.follower.schedule[i];
      if (i > 0) w.space();
      w.open("change").number("t", e.t).optional_number("l-d", e.l_d);
      w.optional_number("phi-d", e.phi_d).optional_number("l-1d", e.l_1d);
      w.optional_number("l-2d", e.l_2d).close();
    }
    w.raw(')');
    if (!a.follower.via.empty()) w.string("via", a.follower.via);
    w.optional_number("v-max", a.follower.limits.v_max);
    w.optional_number("omega-max", a.follower.limits.omega_max);
    if (a.follower.sensing) {
      const estimation::SensingSpec& sn = *a.follower.sensing;
      w.key("sensing").open("sensing");
      w.word("mode", kSensingWords[static_cast<std::size_t>(sn.mode)]);
      w.optional_number("rate-hz", sn.rate_hz).number("range-sigma", sn.range_sigma);
      w.number("bearing-sigma", sn.bearing_sigma)
          .optional_number("heading-sigma", sn.heading_sigma);
      w.integer("seed", static_cast<std::int64_t>(sn.seed)).number("accel-sigma", sn.accel_sigma);
      w.number("angular-accel-sigma", sn.angular_accel_sigma).close();
    }
    if (a.succession) {
      const Succession& sc = *a.succession;
      w.key("succession").open("succession").string("digest", sc.digest);
      w.number("lost-after", sc.lost_after).number("deadline", sc.deadline);
      w.names("line", sc.line);
      if (!sc.endpoints.empty()) {
        w.key("endpoints").raw('(');
        for (std::size_t i = 0; i < sc.endpoints.size(); ++i) {
          if (i > 0) w.space();
          w.open("endpoint").name("robot", sc.endpoints[i].robot);
          w.string("uri", sc.endpoints[i].uri).close();
        }
        w.raw(')');
      }
      w.close();
    }
    w.close();
  }
  void operator()(const Refusal& r) const { reason("refusal", to_string(r.reason), r.text); }
  void operator()(const Step& s) const {
    Writer w(out);
    w.open("step").integer("k", s.k).number("t", s.t).number("sent", s.sent);
    w.key("robots").raw('(');
    for (std::size_t i = 0; i < s.robots.size(); ++i) {
      if (i > 0) w.space();
      w.robot(s.robots[i]);
    }
    w.raw(')');
    if (s.link) {
      w.key("link").open("link").word("action", to_string(s.link->action));
      w.key("held").raw('(');
      for (std::size_t i = 0; i < s.link->held.size(); ++i) {
        if (i > 0) w.space();
        w.integer_value(s.link->held[i]);
      }
      w.raw(')').close();
    }
    if (!s.seen.empty()) {
      w.key("seen").raw('(');
      for (std::size_t i = 0; i < s.seen.size(); ++i) {
        if (i > 0) w.space();
        w.open("pose").number("x", s.seen[i].x).number("y", s.seen[i].y);
        w.number("theta", s.seen[i].theta).close();
      }
      w.raw(')');
    }
    w.close();
  }
  void operator()(const StepReply& r) const {
    Writer w(out);
    w.open("state").integer("k", r.k).number("t", r.t).number("sent", r.sent);
    w.word("status", to_string(r.status)).key("robot").robot(r.robot);
    if (r.commanded) w.twist("commanded", *r.commanded);
    w.close();
  }
  void operator()(const Handover& h) const {
    Writer w(out);
    w.open("handover").integer("k", h.k).name("to", h.to).string("endpoint", h.endpoint);
    w.word("why", to_string(h.why)).names("out", h.out);
    w.key("robots").raw('(');
    for (std::size_t i = 0; i < h.robots.size(); ++i) {
      if (i > 0) w.space();
      w.robot(h.robots[i]);
    }
    w.raw(')').close();
  }
  void operator()(const Cancellation& c) const { reason("end", to_string(c.reason), c.text); }
  void operator()(const NotUnderstood& n) const { reason("error", to_string(n.reason), n.text); }
  void reason(std::string_view head, std::string_view reason, const std::string& text) const {
    Writer(out).open(head).word("reason", reason).string("text", text).close();
  }
};

// ---------------------------------------------------------------- reading

/// Where a value sits in the content ("step.robots[2].x"), as a chain of
/// parents on the stack: the text is built only when an error names it.
struct Path {
  const Path* parent = nullptr;
  std::string_view key;                        ///< a field name, or empty for a list element
  std::size_t index = std::string_view::npos;  ///< list element index

  Path field(std::string_view k) const { return Path{this, k}; }
  Path element(std::size_t i) const { return Path{this, {}, i}; }
  std::string str() const {
    std::string s = parent ? parent->str() : std::string();
    if (!key.empty()) {
      if (!s.empty()) s += '.';
      s += key;
    }
    if (index != std::string_view::npos) s += "[" + std::to_string(index) + "]";
    return s;
  }
};

[[noreturn]] void fail(const Path& path, const std::string& message) {
  throw OntologyError(OntologyError::Kind::kContent, path.str(), message);
}

[[noreturn]] void fail(const std::string& where, const std::string& message) {
  throw OntologyError(OntologyError::Kind::kContent, where, message);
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

double read_number(const Expression& e, const Path& path) {
  if (e.kind != Kind::kNumber) fail(path, "expected a number, got " + describe(e));
  try {
    return parse_double(e.text);
  } catch (const NumberError& err) {
    fail(path, err.what());
  }
}

std::int64_t read_integer(const Expression& e, const Path& path, std::int64_t min) {
  if (e.kind != Kind::kNumber) fail(path, "expected an integer, got " + describe(e));
  std::int64_t n = 0;
  const char* first = e.text.data() + (e.text.starts_with('+') ? 1 : 0);
  const char* last = e.text.data() + e.text.size();
  const auto [end, ec] = std::from_chars(first, last, n);
  if (ec == std::errc::result_out_of_range) fail(path, e.text + " is out of the range of int64");
  if (ec != std::errc() || end != last) {
    fail(path, "expected an integer, got " + describe(e));
  }
  if (n < min) fail(path, e.text + " must be >= " + std::to_string(min));
  return n;
}

std::string read_name(const Expression& e, const Path& path) {
  if (e.kind != Kind::kWord && e.kind != Kind::kString) {
    fail(path, "expected a name (word or string), got " + describe(e));
  }
  if (e.text.empty()) fail(path, "the name is empty");
  return e.text;
}

std::string read_text(const Expression& e, const Path& path) {
  if (e.kind != Kind::kString && e.kind != Kind::kWord) {
    fail(path, "expected a string, got " + describe(e));
  }
  return e.text;
}

template <std::size_t N>
std::size_t read_choice(const Expression& e, const Path& path,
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
  Fields(const Expression& e, std::string_view head, const Path& path) : path_(path) {
    if (e.kind != Kind::kList || e.items.empty() || e.items.front().kind != Kind::kWord ||
        !iequals(e.items.front().text, head)) {
      fail(path_, "expected (" + std::string(head) + " ...), got " + describe(e));
    }
    items_ = &e.items;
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
      for (std::size_t j = 1; j < i; j += 2) {
        if (iequals(items[j].text, key.text)) {
          fail(path_.field(std::string_view(key.text).substr(1)), "given twice");
        }
      }
    }
  }

  const Expression* find(std::string_view key) const {
    const auto& items = *items_;
    for (std::size_t i = 1; i < items.size(); i += 2) {
      const std::string_view name = std::string_view(items[i].text).substr(1);
      if (iequals(name, key)) return &items[i + 1];
    }
    return nullptr;
  }
  const Expression& get(std::string_view key) const {
    const Expression* e = find(key);
    if (!e) fail(path_, "missing :" + std::string(key));
    return *e;
  }
  Path path(std::string_view key) const { return path_.field(key); }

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
  Path path_;
  const std::vector<Expression>* items_ = nullptr;
};

Pose read_pose(const Expression& e, const Path& path) {
  const Fields f(e, "pose", path);
  return Pose{f.number("x"), f.number("y"), f.number("theta")};
}

Twist read_twist(const Expression& e, const Path& path) {
  const Fields f(e, "twist", path);
  return Twist{f.number("v"), f.number("omega")};
}

RobotReport read_robot(const Expression& e, const Path& path) {
  const Fields f(e, "robot", path);
  RobotReport r;
  r.name = f.name("name");
  r.pose = Pose{f.number("x"), f.number("y"), f.number("theta")};
  r.twist = Twist{f.number("v"), f.number("omega")};
  return r;
}

/// The most robots a list of a content names (a line of succession, a
/// handover's robots and :out): far more than a piconet holds (7 active).
constexpr std::size_t kMaxListedRobots = 255;
/// The longest endpoint URI (join :listen, handover :endpoint).
constexpr std::size_t kMaxEndpointBytes = 256;

/// An endpoint URI where a candidate listens (`tcp://10.0.0.12:5601`,
/// `rfcomm://hci0/3`), for form only: 1 to 256 bytes of printable ASCII
/// without spaces. Whether it parses as an endpoint is the receiver's check
/// (net/endpoint.hpp), which knows the transports it has.
std::string read_endpoint(const Expression& e, const Path& path) {
  std::string uri = read_text(e, path);
  if (uri.empty()) fail(path, "the endpoint is empty");
  if (uri.size() > kMaxEndpointBytes) {
    fail(path, std::to_string(uri.size()) + " bytes: an endpoint is at most " +
                   std::to_string(kMaxEndpointBytes));
  }
  for (std::size_t i = 0; i < uri.size(); ++i) {
    const auto c = static_cast<unsigned char>(uri[i]);
    if (c <= 0x20 || c >= 0x7f) {
      static constexpr char kHex[] = "0123456789abcdef";
      fail(path, std::string("byte ") + std::to_string(i) + " is 0x" + kHex[c >> 4] +
                     kHex[c & 0xf] + ": an endpoint is printable ASCII without spaces");
    }
  }
  return uri;
}

/// A list of names (:line, :out): at most kMaxListedRobots, at least `min`,
/// each a name, none twice.
std::vector<std::string> read_names(const Fields& f, std::string_view key, std::size_t min) {
  const auto& items = f.list(key);
  const Path path = f.path(key);
  if (items.size() < min || items.size() > kMaxListedRobots) {
    fail(path, "must name " + std::to_string(min) + " to " + std::to_string(kMaxListedRobots) +
                   " robots, names " + std::to_string(items.size()));
  }
  std::vector<std::string> names;
  names.reserve(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) {
    std::string name = read_name(items[i], path.element(i));
    const auto seen = std::find(names.begin(), names.end(), name);
    if (seen != names.end()) {
      fail(path.element(i), name + " is named twice (also " + std::string(key) + "[" +
                                std::to_string(seen - names.begin()) + "])");
    }
    names.push_back(std::move(name));
  }
  return names;
}

/// A duration of the succession: finite and > 0.
double read_positive(const Fields& f, std::string_view key) {
  const double d = f.number(key);
  if (!(std::isfinite(d) && d > 0.0)) fail(f.path(key), format_double(d) + " must be > 0");
  return d;
}

std::variant<SbcLaw, SscLaw> read_law(const Expression& e, const Path& path) {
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

Join read_join(const Fields& f) {
  Join j{f.name("robot"), f.integer("version", 1), std::nullopt, std::nullopt};
  if (const Expression* e = f.find("pose")) j.pose = read_pose(*e, f.path("pose"));
  if (const Expression* e = f.find("listen")) j.listen = read_endpoint(*e, f.path("listen"));
  return j;
}

/// agree's :succession, for form: the digest 64 lowercase hex digits, both
/// durations > 0, the line 1 to 255 names, none twice. Whether the digest is
/// the receiver's scenario's and the line names its robots is the receiver's
/// check.
Succession read_succession(const Expression& e, const Path& path) {
  const Fields f(e, "succession", path);
  Succession s;
  s.digest = read_text(f.get("digest"), f.path("digest"));
  const bool hex =
      s.digest.size() == 64 && std::all_of(s.digest.begin(), s.digest.end(), [](char c) {
        return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
      });
  if (!hex) {
    fail(f.path("digest"),
         "expected 64 lowercase hex digits (SHA-256), got " + describe(f.get("digest")));
  }
  s.lost_after = read_positive(f, "lost-after");
  s.deadline = read_positive(f, "deadline");
  s.line = read_names(f, "line", 1);
  if (f.find("endpoints")) {
    const auto& items = f.list("endpoints");
    const Path list = f.path("endpoints");
    if (items.size() > s.line.size()) {
      fail(list, std::to_string(items.size()) + " endpoints for a line of " +
                     std::to_string(s.line.size()));
    }
    for (std::size_t i = 0; i < items.size(); ++i) {
      const Fields ef(items[i], "endpoint", list.element(i));
      CandidateEndpoint c{ef.name("robot"), read_endpoint(ef.get("uri"), ef.path("uri"))};
      if (std::find(s.line.begin(), s.line.end(), c.robot) == s.line.end()) {
        fail(ef.path("robot"), c.robot + " is not in the line");
      }
      if (s.endpoint_of(c.robot)) fail(ef.path("robot"), c.robot + " is given twice");
      s.endpoints.push_back(std::move(c));
    }
  }
  return s;
}

/// The agree's fields for form only, and the rules of the wire-only ones
/// (dt > 0, steps >= 0). The follower's own rules (gains, targets, schedule,
/// limits) are validate()'s (common/scenario.hpp), which the follower calls.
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
    const Path schedule_path = f.path("schedule");
    const Fields c(schedule[i], "change", schedule_path.element(i));
    ScheduleEntry entry;
    entry.t = c.number("t");
    entry.l_d = c.optional_number("l-d");
    entry.phi_d = c.optional_number("phi-d");
    entry.l_1d = c.optional_number("l-1d");
    entry.l_2d = c.optional_number("l-2d");
    a.follower.schedule.push_back(entry);
  }
  a.follower.via = f.text("via");
  a.follower.limits.v_max = f.optional_number("v-max");
  a.follower.limits.omega_max = f.optional_number("omega-max");
  if (const Expression* sensing = f.find("sensing")) {
    const Fields sf(*sensing, "sensing", f.path("sensing"));
    estimation::SensingSpec sn;
    sn.mode = static_cast<estimation::SensingMode>(sf.choice("mode", kSensingWords));
    sn.rate_hz = sf.optional_number("rate-hz");
    sn.range_sigma = sf.number("range-sigma");
    sn.bearing_sigma = sf.number("bearing-sigma");
    sn.heading_sigma = sf.optional_number("heading-sigma");
    sn.seed = static_cast<std::uint64_t>(sf.integer("seed", 0));
    sn.accel_sigma = sf.number("accel-sigma");
    sn.angular_accel_sigma = sf.number("angular-accel-sigma");
    a.follower.sensing = sn;
  }
  if (const Expression* succession = f.find("succession")) {
    a.succession = read_succession(*succession, f.path("succession"));
  }
  return a;
}

/// inform (handover ...): k >= 0, names, the endpoint as join :listen's, :out
/// 0 to 255 names, :robots 1 to 255 robots, each within the bounds of a
/// state's robot (acl/bounds.hpp), no name twice in either. Which robots must
/// be there is the receiver's check: it knows the formation.
Handover read_handover(const Fields& f) {
  Handover h;
  h.k = f.integer("k", 0);
  h.to = f.name("to");
  h.endpoint = read_endpoint(f.get("endpoint"), f.path("endpoint"));
  h.why = static_cast<HandoverReason>(f.choice("why", kHandoverWords));
  h.out = read_names(f, "out", 0);
  const auto& robots = f.list("robots");
  const Path robots_path = f.path("robots");
  if (robots.empty() || robots.size() > kMaxListedRobots) {
    fail(robots_path, "must hold 1 to " + std::to_string(kMaxListedRobots) + " robots, holds " +
                          std::to_string(robots.size()));
  }
  h.robots.reserve(robots.size());
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const Path at = robots_path.element(i);
    RobotReport r = read_robot(robots[i], at);
    // check_robot says "PATH.x = VALUE: must be ..."; as an error of the
    // content, "PATH.x: VALUE must be ...".
    if (const std::string bad = check_robot(r, at.str()); !bad.empty()) {
      const std::size_t eq = bad.find(" = ");
      const std::size_t colon = eq == std::string::npos ? eq : bad.find(": ", eq);
      if (colon == std::string::npos) fail(at, bad);  // not that form: as it is
      fail(bad.substr(0, eq), bad.substr(eq + 3, colon - eq - 3) + bad.substr(colon + 1));
    }
    for (std::size_t j = 0; j < h.robots.size(); ++j) {
      if (h.robots[j].name == r.name) {
        fail(at.field("name"), r.name + " is given twice (also robots[" + std::to_string(j) + "])");
      }
    }
    h.robots.push_back(std::move(r));
  }
  return h;
}

Step read_step(const Fields& f) {
  Step s;
  s.k = f.integer("k", 0);
  s.t = f.number("t");
  s.sent = f.number("sent");
  const auto& robots = f.list("robots");
  s.robots.reserve(robots.size());
  const Path robots_path = f.path("robots");
  for (std::size_t i = 0; i < robots.size(); ++i) {
    s.robots.push_back(read_robot(robots[i], robots_path.element(i)));
  }
  if (const Expression* link = f.find("link")) {
    const Fields l(*link, "link", f.path("link"));
    StepLink out;
    out.action = static_cast<StaleAction>(l.choice("action", kActionWords));
    const auto& held = l.list("held");
    const Path held_path = l.path("held");
    for (std::size_t i = 0; i < held.size(); ++i) {
      out.held.push_back(read_integer(held[i], held_path.element(i), 0));
    }
    s.link = std::move(out);
  }
  if (f.find("seen")) {
    const auto& poses = f.list("seen");
    const Path seen_path = f.path("seen");
    for (std::size_t i = 0; i < poses.size(); ++i) {
      s.seen.push_back(read_pose(poses[i], seen_path.element(i)));
    }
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
  if (const Expression* commanded = f.find("commanded")) {
    r.commanded = read_twist(*commanded, f.path("commanded"));
  }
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
std::string_view to_string(StaleAction a) { return kActionWords[static_cast<std::size_t>(a)]; }
std::string_view to_string(HandoverReason r) { return kHandoverWords[static_cast<std::size_t>(r)]; }

Performative performative_of(const Content& c) {
  struct {
    Performative operator()(const Join&) const { return Performative::kSubscribe; }
    Performative operator()(const Assignment&) const { return Performative::kAgree; }
    Performative operator()(const Refusal&) const { return Performative::kRefuse; }
    Performative operator()(const Step&) const { return Performative::kInform; }
    Performative operator()(const StepReply&) const { return Performative::kInform; }
    Performative operator()(const Cancellation&) const { return Performative::kCancel; }
    Performative operator()(const NotUnderstood&) const { return Performative::kNotUnderstood; }
    Performative operator()(const Handover&) const { return Performative::kInform; }
  } visitor;
  return std::visit(visitor, c);
}

void encode_content(const Content& c, std::string& out) {
  const std::size_t size = out.size();
  try {
    std::visit(WriteContent{out}, c);
  } catch (...) {
    out.resize(size);  // nothing half-written
    throw;
  }
}

std::string encode_content(const Content& c) {
  std::string out;
  out.reserve(256);
  encode_content(c, out);
  return out;
}

Expression to_expression(const Content& c) { return parse_expression(encode_content(c)); }

Content content_from_expression(const Expression& e) {
  if (e.kind != Kind::kList || e.items.empty() || e.items.front().kind != Kind::kWord) {
    fail("content",
         "expected (join ...), (assignment ...), (refusal ...), (step ...), "
         "(state ...), (handover ...), (end ...) or (error ...), got " +
             describe(e));
  }
  const std::string& head = e.items.front().text;
  if (iequals(head, "join")) return read_join(Fields(e, "join", Path{nullptr, "join"}));
  if (iequals(head, "assignment"))
    return read_assignment(Fields(e, "assignment", Path{nullptr, "assignment"}));
  if (iequals(head, "step")) return read_step(Fields(e, "step", Path{nullptr, "step"}));
  if (iequals(head, "state")) return read_state(Fields(e, "state", Path{nullptr, "state"}));
  if (iequals(head, "handover")) {
    return read_handover(Fields(e, "handover", Path{nullptr, "handover"}));
  }
  if (iequals(head, "refusal")) {
    const Fields f(e, "refusal", Path{nullptr, "refusal"});
    return Refusal{static_cast<RefuseReason>(f.choice("reason", kRefuseWords)), f.text("text")};
  }
  if (iequals(head, "end")) {
    const Fields f(e, "end", Path{nullptr, "end"});
    return Cancellation{static_cast<CancelReason>(f.choice("reason", kCancelWords)),
                        f.text("text")};
  }
  if (iequals(head, "error")) {
    const Fields f(e, "error", Path{nullptr, "error"});
    return NotUnderstood{static_cast<NotUnderstoodReason>(f.choice("reason", kNotUnderstoodWords)),
                         f.text("text")};
  }
  fail("content", "unknown content (" + head +
                      " ...): expected join, assignment, refusal, step, state, handover, end or "
                      "error");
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
  m.language = Expression::word(std::string(kLanguage));
  m.ontology = Expression::word(std::string(kOntology));
  m.protocol = Expression::word(std::string(kProtocol));
  m.conversation_id = name_expression(envelope.conversation_id);
  if (!envelope.reply_with.empty()) m.reply_with = name_expression(envelope.reply_with);
  if (!envelope.in_reply_to.empty()) m.in_reply_to = name_expression(envelope.in_reply_to);
  return m;
}

Message make_message(const Envelope& envelope, Performative performative,
                     std::string_view content_text) {
  Message m = make_message(envelope, Cancellation{});
  m.performative = performative;
  m.content = std::string(content_text);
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
  if (const auto* join = std::get_if<Join>(&r.content); join && join->version != kProtocolVersion) {
    envelope_fail(K::kProtocol, "join.version",
                  std::to_string(join->version) + " is not supported: this end speaks version " +
                      std::to_string(kProtocolVersion));
  }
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
  // Anything that is not a safe word (empty, spaces, parentheses, quotes,
  // non-ASCII, a digit first) goes as a string, which every reader accepts in
  // its place.
  return is_safe_word(text) ? Expression::word(std::string(text))
                            : Expression::string(std::string(text));
}

}  // namespace piconet::acl::ontology
