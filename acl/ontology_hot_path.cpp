// The per-step hot path of the piconet-formation ontology (ontology.hpp,
// "the hot path"): a direct writer of whole messages and a reader of the
// canonical step and state informs. Both give what the general path gives;
// the reader accepts only the exact text the writer writes and says nullopt
// to anything else, so every error, every other spelling and every other
// content still goes through parse_message and decode_message.
#include <array>
#include <charconv>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "acl/codec.hpp"
#include "acl/ontology.hpp"
#include "acl/text.hpp"

namespace piconet::acl::ontology {
namespace {

constexpr std::string_view kTail =
    " :language fipa-sl :ontology piconet-formation :protocol fipa-subscribe";

/// An envelope the direct writer writes as the general path does: names
/// only, each a safe word (written bare by both).
bool is_plain(const AgentIdentifier& aid) {
  return aid.addresses.empty() && aid.resolvers.empty() && aid.user_params.empty() &&
         is_safe_word(aid.name);
}

bool is_direct(const Envelope& e) {
  if (!is_plain(e.sender) || e.receivers.empty()) return false;
  for (const auto& r : e.receivers) {
    if (!is_plain(r)) return false;
  }
  return is_safe_word(e.conversation_id) && (e.reply_with.empty() || is_safe_word(e.reply_with)) &&
         (e.in_reply_to.empty() || is_safe_word(e.in_reply_to));
}

void append_aid(const AgentIdentifier& aid, std::string& out) {
  out += "(agent-identifier :name ";
  out += aid.name;
  out += ')';
}

/// The content's encoded text, reused from one message to the next.
std::string& content_scratch() {
  static thread_local std::string scratch;
  scratch.clear();
  return scratch;
}

// ------------------------------------------------------------- reading

constexpr bool is_word_start(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}

/// The characters of a safe word after its first (is_safe_word): letters,
/// digits and "_-.:", as a table (a load a byte instead of seven compares).
constexpr auto kWordChars = [] {
  std::array<bool, 256> table{};
  for (int c = 0; c < 256; ++c) {
    const char ch = static_cast<char>(c);
    table[static_cast<std::size_t>(c)] =
        is_word_start(ch) || text::is_digit(ch) || ch == '-' || ch == '.' || ch == ':';
  }
  return table;
}();

constexpr bool is_word_char(char c) { return kWordChars[static_cast<unsigned char>(c)]; }

/// A cursor over canonical text. Every read either matches exactly what
/// the writer writes or marks the whole read failed; tokens end only where
/// the general tokenizer ends them too (a space or ')', both delimiters, and
/// the characters before are none), so a token read here is the token the
/// general parser reads.
class Cursor {
 public:
  explicit Cursor(std::string_view in) : in_(in) {}

  bool ok() const { return ok_; }
  bool at_end() const { return ok_ && pos_ == in_.size(); }

  /// Consumes `s` if it comes next. (Inlined: every `s` is a literal, so the
  /// comparison is of a known length, a few loads rather than a call.)
  [[gnu::always_inline]] bool take(std::string_view s) {
    if (!ok_ || in_.size() - pos_ < s.size() ||
        std::memcmp(in_.data() + pos_, s.data(), s.size()) != 0) {
      return false;
    }
    pos_ += s.size();
    return true;
  }
  [[gnu::always_inline]] void expect(std::string_view s) {
    if (!take(s)) ok_ = false;
  }

  /// A safe word (is_safe_word), as a view of the input.
  std::string_view word() {
    const std::string_view tok = token(is_word_char);  // not empty when ok_
    if (ok_ && !is_word_start(tok.front())) ok_ = false;
    return tok;
  }

  /// A number as the writer writes it (write_shortest: -?D+(.D+)?(e[+-]D+)?)
  /// followed by a space or ')', read in one pass: the grammar checked as
  /// the bytes go by, then std::from_chars over exactly those bytes (the
  /// value parse_double gives for them: it checks a wider grammar the same
  /// way and calls from_chars). Any other spelling of a number (a '+' sign,
  /// "1.", ".5") fails the read, and the general parser reads it.
  double number() {
    if (!ok_) return 0.0;
    const char* const first = in_.data() + pos_;
    const char* const last = in_.data() + in_.size();
    const char* p = first;
    if (p != last && *p == '-') ++p;
    if (!digits(p, last)) return fail(), 0.0;
    if (p != last && *p == '.' && (++p, !digits(p, last))) return fail(), 0.0;
    if (p != last && (*p == 'e' || *p == 'E')) {
      ++p;
      if (p != last && (*p == '+' || *p == '-')) ++p;
      if (!digits(p, last)) return fail(), 0.0;
    }
    if (!delimited(p, last)) return fail(), 0.0;
    double value = 0.0;
    const auto [end, ec] = std::from_chars(first, p, value);
    if (ec != std::errc() || end != p) return fail(), 0.0;  // out of range
    pos_ = static_cast<std::size_t>(p - in_.data());
    return value;
  }

  /// A non-negative integer as the writer writes it (digits only), read as
  /// read_integer reads it.
  std::int64_t count() {
    if (!ok_) return 0;
    const char* const first = in_.data() + pos_;
    const char* const last = in_.data() + in_.size();
    const char* p = first;
    if (!digits(p, last) || !delimited(p, last)) return fail(), 0;
    std::int64_t n = 0;
    const auto [end, ec] = std::from_chars(first, p, n);
    if (ec != std::errc() || end != p) return fail(), 0;  // past int64
    pos_ = static_cast<std::size_t>(p - in_.data());
    return n;
  }

  /// The body of a "..." string with no backslash (the only escape), up to
  /// its closing quote.
  std::string_view quoted() {
    if (!take("\"")) return fail(), std::string_view();
    const void* q = std::memchr(in_.data() + pos_, '"', in_.size() - pos_);
    if (!q) return fail(), std::string_view();
    const auto close = static_cast<std::size_t>(static_cast<const char*>(q) - in_.data());
    const std::string_view body = in_.substr(pos_, close - pos_);
    if (body.find('\\') != std::string_view::npos) return fail(), std::string_view();
    pos_ = close + 1;
    return body;
  }

  void fail() { ok_ = false; }

 private:
  /// The run of `allowed` characters at the cursor, which must be followed by
  /// a space or ')'.
  template <typename Pred>
  std::string_view token(Pred allowed) {
    if (!ok_) return {};
    const std::size_t start = pos_;
    while (pos_ < in_.size() && allowed(in_[pos_])) ++pos_;
    if (pos_ == start || pos_ == in_.size() || (in_[pos_] != ' ' && in_[pos_] != ')')) {
      ok_ = false;
      return {};
    }
    return in_.substr(start, pos_ - start);
  }

  /// Moves p past a run of decimal digits; false when there is none.
  static bool digits(const char*& p, const char* last) {
    const char* const start = p;
    while (p != last && text::is_digit(*p)) ++p;
    return p != start;
  }
  /// A token ends where the general tokenizer ends it too: at a space or
  /// ')' (the end of the text is inside a message, never a number's end).
  static bool delimited(const char* p, const char* last) {
    return p != last && (*p == ' ' || *p == ')');
  }

  std::string_view in_;
  std::size_t pos_ = 0;
  bool ok_ = true;
};

Pose read_pose_fields(Cursor& c) {
  Pose p;
  c.expect(":x ");
  p.x = c.number();
  c.expect(" :y ");
  p.y = c.number();
  c.expect(" :theta ");
  p.theta = c.number();
  return p;
}

/// " :v V :omega W" (in a robot and in a twist).
Twist read_twist_fields(Cursor& c) {
  Twist u;
  c.expect(" :v ");
  u.v = c.number();
  c.expect(" :omega ");
  u.omega = c.number();
  return u;
}

RobotReport read_robot(Cursor& c) {
  RobotReport r;
  c.expect("(robot :name ");
  r.name = std::string(c.word());
  c.expect(" ");
  r.pose = read_pose_fields(c);
  r.twist = read_twist_fields(c);
  c.expect(")");
  return r;
}

/// "(HEAD :k K :t T :sent S" of a step and a state.
template <typename Content>
void read_timing(Cursor& c, std::string_view open, Content& out) {
  c.expect(open);
  out.k = c.count();
  c.expect(" :t ");
  out.t = c.number();
  c.expect(" :sent ");
  out.sent = c.number();
}

/// (step :k K :t T :sent S :robots (ROBOT ...) [:link (link :action WORD :held (K ...))])
std::optional<Step> read_step(Cursor& c) {
  Step s;
  read_timing(c, "(step :k ", s);
  c.expect(" :robots (");
  if (!c.take(")")) {
    do {
      s.robots.push_back(read_robot(c));
    } while (c.ok() && c.take(" "));
    c.expect(")");
  }
  if (c.take(" :link (link :action ")) {
    StepLink link;
    const std::string_view action = c.word();
    bool known = false;
    for (const StaleAction a : {StaleAction::kHold, StaleAction::kBrake, StaleAction::kExtrapolate,
                                StaleAction::kFresh, StaleAction::kWaiting}) {
      if (action == to_string(a)) {
        link.action = a;
        known = true;
      }
    }
    if (!known) return std::nullopt;
    c.expect(" :held (");
    if (!c.take(")")) {
      do {
        link.held.push_back(c.count());
      } while (c.ok() && c.take(" "));
      c.expect(")");
    }
    c.expect(")");
    s.link = std::move(link);
  }
  c.expect(")");
  if (!c.at_end()) return std::nullopt;
  return s;
}

/// (state :k K :t T :sent S :status WORD :robot ROBOT [:commanded (twist ...)])
std::optional<StepReply> read_state(Cursor& c) {
  StepReply r;
  read_timing(c, "(state :k ", r);
  c.expect(" :status ");
  if (c.take("tracking")) {
    r.status = FollowerStatus::kTracking;
  } else if (c.take("braking")) {
    r.status = FollowerStatus::kBraking;
  } else {
    c.fail();
  }
  c.expect(" :robot ");
  r.robot = read_robot(c);
  if (c.take(" :commanded (twist")) {
    r.commanded = read_twist_fields(c);
    c.expect(")");
  }
  c.expect(")");
  if (!c.at_end()) return std::nullopt;
  return r;
}

}  // namespace

void encode(const Envelope& envelope, const Content& content, std::string& out) {
  if (!is_direct(envelope)) {
    acl::encode_message(make_message(envelope, content), out);
    return;
  }
  std::string& text = content_scratch();
  encode_content(content, text);  // throws before anything is appended
  encode(envelope, performative_of(content), text, out);
}

void encode(const Envelope& envelope, Performative performative, std::string_view content_text,
            std::string& out) {
  if (!is_direct(envelope)) {
    // What make_message builds, with the content as given.
    Message m = make_message(envelope, Cancellation{});
    m.performative = performative;
    m.content = std::string(content_text);
    acl::encode_message(m, out);
    return;
  }
  out.reserve(out.size() + content_text.size() + 160 + 32 * envelope.receivers.size());
  out += '(';
  out += acl::to_string(performative);
  out += " :sender ";
  append_aid(envelope.sender, out);
  out += " :receiver (set";
  for (const auto& r : envelope.receivers) {
    out += ' ';
    append_aid(r, out);
  }
  out += ") :content ";
  // As the codec writes a string: "quoted", or #N"bytes (byte-length
  // encoded, no closing quote) when it holds a quote, a backslash or a byte
  // outside printable ASCII.
  if (needs_byte_length_encoding(content_text)) {
    char digits[24];
    const auto r = std::to_chars(digits, digits + sizeof digits, content_text.size());
    out += '#';
    out.append(digits, r.ptr);
    out += '"';
    out += content_text;
  } else {
    out += '"';
    out += content_text;
    out += '"';
  }
  out += kTail;
  out += " :conversation-id ";
  out += envelope.conversation_id;
  if (!envelope.reply_with.empty()) {
    out += " :reply-with ";
    out += envelope.reply_with;
  }
  if (!envelope.in_reply_to.empty()) {
    out += " :in-reply-to ";
    out += envelope.in_reply_to;
  }
  out += ')';
}

std::string encode(const Envelope& envelope, const Content& content) {
  std::string out;
  encode(envelope, content, out);
  return out;
}

std::optional<Received> decode_canonical(std::string_view body) {
  if (body.size() > ParseLimits{}.max_message_bytes) return std::nullopt;
  Cursor c(body);
  Received r;
  c.expect("(inform :sender (agent-identifier :name ");
  r.envelope.sender.name = std::string(c.word());
  c.expect(") :receiver (set");
  while (c.ok() && c.take(" (agent-identifier :name ")) {
    AgentIdentifier receiver;
    receiver.name = std::string(c.word());
    c.expect(")");
    r.envelope.receivers.push_back(std::move(receiver));
  }
  if (r.envelope.receivers.empty()) return std::nullopt;
  c.expect(") :content ");
  const std::string_view text = c.quoted();
  c.expect(kTail);
  c.expect(" :conversation-id ");
  r.envelope.conversation_id = std::string(c.word());
  if (c.take(" :reply-with ")) r.envelope.reply_with = std::string(c.word());
  if (c.take(" :in-reply-to ")) r.envelope.in_reply_to = std::string(c.word());
  c.expect(")");
  if (!c.at_end()) return std::nullopt;

  Cursor content(text);
  if (text.starts_with("(step ")) {
    auto step = read_step(content);
    if (!step) return std::nullopt;
    r.content = std::move(*step);
  } else if (text.starts_with("(state ")) {
    auto state = read_state(content);
    if (!state) return std::nullopt;
    r.content = std::move(*state);
  } else {
    return std::nullopt;
  }
  return r;
}

}  // namespace piconet::acl::ontology
