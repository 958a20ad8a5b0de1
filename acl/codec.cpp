#include "acl/codec.hpp"
#include "acl/text.hpp"

#include <array>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

namespace piconet::acl {

namespace {

std::string offset_prefix(std::size_t offset) {
  std::array<char, 24> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), offset);
  std::string s = "offset ";
  s.append(buf.data(), r.ptr);
  s += ": ";
  return s;
}

std::string to_text(std::size_t n) {
  std::array<char, 24> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), n);
  return std::string(buf.data(), r.ptr);
}

}  // namespace

ParseError::ParseError(std::size_t offset, const std::string& what)
    : std::runtime_error(offset_prefix(offset) + what), offset_(offset) {}

namespace {

constexpr bool is_space(unsigned char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}
using text::encode_fail;
using text::iequals;
using text::is_delimiter;
using text::is_digit;
using text::quote;
using text::to_lower;

using text::CaseFoldedNames;

bool is_user_parameter_name(std::string_view colon_name) {
  return colon_name.size() > 3 && colon_name[0] == ':' && to_lower(colon_name[1]) == 'x' &&
         colon_name[2] == '-';
}

enum class Param : std::uint8_t {
  kSender,
  kReceiver,
  kContent,
  kReplyWith,
  kReplyBy,
  kInReplyTo,
  kReplyTo,
  kLanguage,
  kEncoding,
  kOntology,
  kProtocol,
  kConversationId,
  kUser,
  kUnknown,
};

struct ParamName {
  std::string_view name;
  Param param;
};
constexpr std::array<ParamName, 12> kParams{{
    {":sender", Param::kSender},
    {":receiver", Param::kReceiver},
    {":content", Param::kContent},
    {":reply-with", Param::kReplyWith},
    {":reply-by", Param::kReplyBy},
    {":in-reply-to", Param::kInReplyTo},
    {":reply-to", Param::kReplyTo},
    {":language", Param::kLanguage},
    {":encoding", Param::kEncoding},
    {":ontology", Param::kOntology},
    {":protocol", Param::kProtocol},
    {":conversation-id", Param::kConversationId},
}};

Param param_from_name(std::string_view name) {
  for (const auto& p : kParams) {
    if (iequals(name, p.name)) return p.param;
  }
  return is_user_parameter_name(name) ? Param::kUser : Param::kUnknown;
}

/// Single-pass recursive-descent parser over a string_view. Every value is
/// built once, in place; errors throw ParseError with the byte offset.
class Parser {
 public:
  Parser(std::string_view in, const ParseLimits& limits)
      : in_(in), limits_(limits), scratch_(thread_scratch()) {
    scratch_.clear();
    if (in_.size() > limits_.max_message_bytes) {
      fail(limits_.max_message_bytes, "input of " + to_text(in_.size()) +
                                          " bytes is over the limit of " +
                                          to_text(limits_.max_message_bytes) + " bytes");
    }
  }

  ~Parser() {
    scratch_.clear();
    if (scratch_.capacity() > kKeptScratch) scratch_.shrink_to_fit();
  }
  Parser(const Parser&) = delete;
  Parser& operator=(const Parser&) = delete;

  Expression top_expression() {
    Expression e = expression();
    finish("expression");
    return e;
  }

  Message top_message() {
    Message m;
    message(m);
    finish("message");
    return m;
  }

 private:
  [[noreturn]] static void fail(std::size_t offset, const std::string& what) {
    throw ParseError(offset, what);
  }

  bool at_end() const { return pos_ >= in_.size(); }
  char peek() const { return in_[pos_]; }

  /// Skips whitespace; NUL and other control bytes are errors here, since
  /// outside strings they are neither whitespace nor part of any token.
  void skip_space() {
    while (pos_ < in_.size()) {
      const auto c = static_cast<unsigned char>(in_[pos_]);
      if (is_space(c)) {
        ++pos_;
        continue;
      }
      if (c == 0) fail(pos_, "NUL byte outside a byte-length string");
      if (c < 0x20) fail(pos_, "unexpected control byte " + quote(in_.substr(pos_, 1)));
      return;
    }
  }

  void finish(const char* what) {
    skip_space();
    if (!at_end()) {
      fail(pos_, std::string("unexpected ") + quote(in_.substr(pos_, 16)) + " after the " + what +
                     " (exactly one is allowed)");
    }
  }

  /// What is at pos_, for "expected X, found Y".
  std::string found() const {
    if (at_end()) return "end of input";
    return quote(in_.substr(pos_, 16));
  }

  void enter(std::size_t open_offset) {
    if (++depth_ > limits_.max_depth) {
      fail(open_offset, "nesting deeper than the limit of " + to_text(limits_.max_depth));
    }
  }
  void leave() { --depth_; }

  /// The maximal run of non-delimiter bytes at pos_ (may be empty).
  /// run_has_high_ tells whether it holds a byte >= 0x80.
  std::string_view run() {
    const std::size_t start = pos_;
    const std::size_t n = in_.size();
    const char* d = in_.data();
    std::size_t i = pos_;
    unsigned high = 0;
    while (i < n) {
      const auto c = static_cast<unsigned char>(d[i]);
      if (is_delimiter(c)) break;
      high |= c;
      ++i;
    }
    pos_ = i;
    run_has_high_ = (high & 0x80) != 0;
    return in_.substr(start, i - start);
  }

  /// classify_atom() for the run just read: it holds no delimiter by
  /// construction, and UTF-8 needs checking only when a high byte was seen.
  AtomKind classify_run(std::string_view tok) const {
    if (tok.empty()) return AtomKind::kInvalid;
    const char c0 = tok.front();
    if (is_digit(c0) || c0 == '+' || c0 == '-' || c0 == '.') {
      if (is_number_token(tok)) return AtomKind::kNumber;
      if (is_date_time_token(tok)) return AtomKind::kDateTime;
      if (c0 != '+' && c0 != '.') return AtomKind::kInvalid;
    }
    if (c0 == '#' || c0 == '@' || c0 == '"') return AtomKind::kInvalid;
    if (run_has_high_ && !is_valid_utf8(tok)) return AtomKind::kInvalid;
    return AtomKind::kWord;
  }

  /// Fails with the reason why `tok` (at `start`) is not a word.
  [[noreturn]] void fail_not_word(std::string_view tok, std::size_t start, std::string_view where) {
    std::string context = where.empty() ? std::string() : " after " + std::string(where);
    const char c0 = tok.front();
    if (is_digit(c0) || c0 == '-' || c0 == '+' || c0 == '.') {
      if (is_number_token(tok) || is_date_time_token(tok)) {
        fail(start, "expected a word" + context + ", found " + quote(tok));
      }
      if (c0 == '-' || is_digit(c0)) {
        fail(start, quote(tok) + " is not a number or DateTime, and a word may not start with " +
                        (c0 == '-' ? "'-'" : "a digit"));
      }
    }
    if (c0 == '@') fail(start, quote(tok) + ": a word may not start with '@'");
    const std::size_t bad = find_invalid_utf8(tok);
    if (bad != std::string_view::npos) fail(start + bad, "invalid UTF-8 in word " + quote(tok));
    fail(start, "expected a word" + context + ", found " + quote(tok));
  }

  Expression expression() {
    skip_space();
    if (at_end()) fail(pos_, "expected an expression, found end of input");
    const char c = peek();
    switch (c) {
      case '(':
        return list();
      case ')':
        fail(pos_, "expected an expression, found ')'");
      case '"': {
        Expression e = Expression::string(quoted_string());
        return e;
      }
      case '#': {
        Expression e = Expression::string(byte_length_string());
        e.byte_length_encoded = true;
        return e;
      }
      default:
        return atom();
    }
  }

  Expression atom() {
    const std::size_t start = pos_;
    const std::string_view tok = run();
    switch (classify_run(tok)) {
      case AtomKind::kWord:
        return Expression::word(std::string(tok));
      case AtomKind::kNumber:
        return Expression::number(std::string(tok));
      case AtomKind::kDateTime:
        return Expression::date_time(std::string(tok));
      case AtomKind::kInvalid:
        break;
    }
    fail_not_word(tok, start, "");
  }

  Expression list() {
    const std::size_t open = pos_;
    enter(open);
    ++pos_;
    // Items collect on a scratch stack shared by all levels, then move into
    // a vector allocated once at its final size.
    const std::size_t base = scratch_.size();
    for (;;) {
      skip_space();
      if (at_end()) {
        fail(pos_, "end of input inside the list opened at offset " + to_text(open));
      }
      if (peek() == ')') {
        ++pos_;
        break;
      }
      scratch_.push_back(expression());
    }
    leave();
    Expression e;
    e.kind = Expression::Kind::kList;
    const auto first = scratch_.begin() + static_cast<std::ptrdiff_t>(base);
    e.items.assign(std::make_move_iterator(first), std::make_move_iterator(scratch_.end()));
    scratch_.erase(first, scratch_.end());
    return e;
  }

  /// StringLiteral at pos_ (which is '"'); the only escape is \". The
  /// closing quote is found with memchr: a quote right after a backslash is
  /// the escape, any other backslash is itself.
  std::string quoted_string() {
    const std::size_t open = pos_;
    const char* d = in_.data();
    const std::size_t n = in_.size();
    std::string out;
    std::size_t chunk = open + 1;
    for (;;) {
      const void* q = std::memchr(d + chunk, '"', n - chunk);
      const std::size_t end = q ? static_cast<std::size_t>(static_cast<const char*>(q) - d) : n;
      if (const void* nul = std::memchr(d + chunk, '\0', end - chunk)) {
        fail(static_cast<std::size_t>(static_cast<const char*>(nul) - d),
             "NUL byte in a quoted string (only a byte-length string may hold one)");
      }
      if (!q) fail(open, "unterminated string: no closing '\"'");
      if (d[end - 1] == '\\') {  // \" : an escaped quote, the string goes on
        out.append(d + chunk, end - 1 - chunk);
        out += '"';
        chunk = end + 1;
        continue;
      }
      out.append(d + chunk, end - chunk);
      pos_ = end + 1;
      return out;
    }
  }

  /// ByteLengthEncodedString at pos_ (which is '#'). The claimed length is
  /// checked against the bytes present before anything is allocated.
  std::string byte_length_string() {
    const std::size_t hash = pos_;
    ++pos_;
    const std::size_t digits_start = pos_;
    std::size_t length = 0;
    bool too_large = false;
    while (!at_end() && is_digit(peek())) {
      if (length > (SIZE_MAX - 9) / 10) too_large = true;
      if (!too_large) length = length * 10 + static_cast<std::size_t>(peek() - '0');
      ++pos_;
    }
    const std::string_view digits = in_.substr(digits_start, pos_ - digits_start);
    if (digits.empty()) {
      fail(hash, "'#' must start a byte-length string #N\"... (a word may not start with '#')");
    }
    if (at_end() || peek() != '"') {
      fail(pos_, "expected '\"' after the length of the byte-length string at offset " +
                     to_text(hash) + ", found " + found());
    }
    ++pos_;
    const std::size_t remaining = in_.size() - pos_;
    if (too_large || length > remaining) {
      fail(hash, "byte-length string claims " + std::string(digits.substr(0, 24)) +
                     (digits.size() > 24 ? "..." : "") + " bytes but only " + to_text(remaining) +
                     " follow");
    }
    std::string out(in_.substr(pos_, length));
    pos_ += length;
    return out;
  }

  /// A String (either form) after `where`.
  std::string string_value(std::string_view where) {
    skip_space();
    if (!at_end()) {
      if (peek() == '"') return quoted_string();
      if (peek() == '#') return byte_length_string();
    }
    fail(pos_, "expected a string after " + std::string(where) + ", found " + found());
  }

  /// A Word after `where`.
  std::string word_value(std::string_view where) {
    skip_space();
    const std::size_t start = pos_;
    if (at_end() || peek() == '(' || peek() == ')' || peek() == '"') {
      fail(pos_, "expected a word after " + std::string(where) + ", found " + found());
    }
    const std::string_view tok = run();
    if (classify_run(tok) != AtomKind::kWord) fail_not_word(tok, start, where);
    return std::string(tok);
  }

  /// "(" keyword, case-insensitive, for `where`.
  void open_keyword(std::string_view keyword, std::string_view where) {
    skip_space();
    if (at_end() || peek() != '(') {
      fail(pos_, "expected '(' after " + std::string(where) + ", found " + found());
    }
    enter(pos_);
    ++pos_;
    skip_space();
    const std::size_t start = pos_;
    const std::string_view tok = run();
    if (!iequals(tok, keyword)) {
      pos_ = start;
      fail(start, "expected '" + std::string(keyword) + "' after '(' of " + std::string(where) +
                      ", found " + (tok.empty() ? found() : quote(tok)));
    }
  }

  /// Consumes ')' or returns false; end of input is an error.
  bool close_or_more(std::size_t open, std::string_view what) {
    skip_space();
    if (at_end()) {
      fail(pos_,
           "end of input inside the " + std::string(what) + " opened at offset " + to_text(open));
    }
    if (peek() == ')') {
      ++pos_;
      leave();
      return true;
    }
    return false;
  }

  std::string_view parameter_name(std::string_view what) {
    if (peek() != ':') {
      fail(pos_, "expected a parameter name (':...') or ')' in the " + std::string(what) +
                     ", found " + found());
    }
    return run();
  }

  void user_parameter(std::vector<UserParameter>& params, CaseFoldedNames& seen,
                      std::string_view name, std::size_t start) {
    const std::string_view bare = name.substr(1);
    if (!seen.insert(bare)) fail(start, "parameter " + quote(name) + " given twice");
    const std::size_t bad = find_invalid_utf8(name);
    if (bad != std::string_view::npos) {
      fail(start + bad, "invalid UTF-8 in parameter name " + quote(name));
    }
    std::string key(bare);
    Expression value = expression();
    params.emplace_back(std::move(key), std::move(value));
  }

  AgentIdentifier agent_identifier(std::string_view where) {
    const std::size_t open = (skip_space(), pos_);
    open_keyword("agent-identifier", where);
    AgentIdentifier aid;
    bool has_name = false, has_addresses = false, has_resolvers = false;
    CaseFoldedNames user_names;
    while (!close_or_more(open, "agent-identifier")) {
      const std::size_t start = pos_;
      const std::string_view name = parameter_name("agent-identifier");
      if (iequals(name, ":name")) {
        if (has_name) fail(start, "parameter :name given twice in agent-identifier");
        has_name = true;
        aid.name = word_value(":name");
      } else if (iequals(name, ":addresses")) {
        if (has_addresses) fail(start, "parameter :addresses given twice in agent-identifier");
        has_addresses = true;
        url_sequence(aid.addresses);
      } else if (iequals(name, ":resolvers")) {
        if (has_resolvers) fail(start, "parameter :resolvers given twice in agent-identifier");
        has_resolvers = true;
        const std::size_t seq = (skip_space(), pos_);
        open_keyword("sequence", ":resolvers");
        while (!close_or_more(seq, "sequence of :resolvers")) {
          aid.resolvers.push_back(agent_identifier(":resolvers"));
        }
      } else if (is_user_parameter_name(name)) {
        user_parameter(aid.user_params, user_names, name, start);
      } else {
        fail(start, "unknown agent-identifier parameter " + quote(name) +
                        " (expected :name, :addresses, :resolvers or :X-...)");
      }
    }
    if (!has_name) fail(open, "agent-identifier without :name");
    return aid;
  }

  /// (sequence URL*): a URL is written as a word or as a string.
  void url_sequence(std::vector<std::string>& out) {
    const std::size_t seq = (skip_space(), pos_);
    open_keyword("sequence", ":addresses");
    while (!close_or_more(seq, "sequence of :addresses")) {
      const char c = peek();
      if (c == '"' || c == '#') {
        out.push_back(string_value(":addresses"));
        continue;
      }
      if (c == '(') fail(pos_, "expected a URL in :addresses, found '('");
      const std::size_t start = pos_;
      const std::string_view tok = run();
      if (classify_run(tok) != AtomKind::kWord) fail_not_word(tok, start, ":addresses");
      out.emplace_back(tok);
    }
  }

  void agent_identifier_set(std::vector<AgentIdentifier>& out, std::string_view where) {
    const std::size_t open = (skip_space(), pos_);
    open_keyword("set", where);
    while (!close_or_more(open, "set of " + std::string(where))) {
      out.push_back(agent_identifier(where));
    }
  }

  void message(Message& m) {
    skip_space();
    if (at_end() || peek() != '(') {
      fail(pos_, "expected '(' to start a message, found " + found());
    }
    const std::size_t open = pos_;
    enter(open);
    ++pos_;
    skip_space();
    const std::size_t perf_start = pos_;
    const std::string_view perf = run();
    if (perf.empty()) fail(pos_, "expected a performative after '(', found " + found());
    const auto p = performative_from_string(perf);
    if (!p) fail(perf_start, "unknown performative " + quote(perf));
    m.performative = *p;

    std::uint32_t seen = 0;
    CaseFoldedNames user_names;
    while (!close_or_more(open, "message")) {
      const std::size_t start = pos_;
      const std::string_view name = parameter_name("message");
      const Param param = param_from_name(name);
      if (param == Param::kUnknown) {
        fail(start, "unknown message parameter " + quote(name) +
                        " (user-defined parameters start with :X-)");
      }
      if (param == Param::kUser) {
        user_parameter(m.user_params, user_names, name, start);
        continue;
      }
      const std::uint32_t bit = 1u << static_cast<unsigned>(param);
      if (seen & bit) fail(start, "parameter " + quote(name) + " given twice");
      seen |= bit;
      switch (param) {
        case Param::kSender:
          m.sender = agent_identifier(":sender");
          break;
        case Param::kReceiver:
          agent_identifier_set(m.receivers, ":receiver");
          break;
        case Param::kReplyTo:
          agent_identifier_set(m.reply_to, ":reply-to");
          break;
        case Param::kContent:
          m.content = string_value(":content");
          break;
        case Param::kReplyBy: {
          skip_space();
          const std::size_t tok_start = pos_;
          const std::string_view tok = run();
          if (!is_date_time_token(tok)) {
            pos_ = tok_start;
            fail(tok_start,
                 "expected a DateTime (YYYYMMDDThhmmssmmm) after :reply-by, found " + found());
          }
          m.reply_by = Expression::date_time(std::string(tok));
          break;
        }
        case Param::kProtocol:
          m.protocol = Expression::word(word_value(":protocol"));
          break;
        case Param::kReplyWith:
          m.reply_with = expression();
          break;
        case Param::kInReplyTo:
          m.in_reply_to = expression();
          break;
        case Param::kLanguage:
          m.language = expression();
          break;
        case Param::kEncoding:
          m.encoding = expression();
          break;
        case Param::kOntology:
          m.ontology = expression();
          break;
        case Param::kConversationId:
          m.conversation_id = expression();
          break;
        case Param::kUser:
        case Param::kUnknown:
          break;
      }
    }
  }

  std::string_view in_;
  const ParseLimits& limits_;
  std::size_t pos_ = 0;
  std::size_t depth_ = 0;
  bool run_has_high_ = false;
  std::vector<Expression>& scratch_;

  /// The list-item stack keeps its capacity from one parse to the next on
  /// the same thread (up to kKeptScratch items), so a parse allocates only
  /// what it returns.
  static constexpr std::size_t kKeptScratch = 1024;
  static std::vector<Expression>& thread_scratch() {
    static thread_local std::vector<Expression> scratch;
    return scratch;
  }
};

// ---------------------------------------------------------------- encoding

void encode_string(std::string_view s, bool byte_length, std::string& out) {
  if (byte_length || needs_byte_length_encoding(s)) {
    out += '#';
    std::array<char, 24> buf{};
    const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), s.size());
    out.append(buf.data(), r.ptr);
    out += '"';
    out.append(s);
  } else {
    out += '"';
    out.append(s);
    out += '"';
  }
}

void encode_expression_to(const Expression& e, std::string& out) {
  switch (e.kind) {
    case Expression::Kind::kWord:
      if (!is_word_token(e.text)) {
        encode_fail("word", e.text,
                    "not a Word (first byte not # 0-9 - @ \", no bytes 0x00-0x20 ( ), valid "
                    "UTF-8, not a number)");
      }
      out += e.text;
      break;
    case Expression::Kind::kString:
      encode_string(e.text, e.byte_length_encoded, out);
      break;
    case Expression::Kind::kNumber:
      if (!is_number_token(e.text)) encode_fail("number", e.text, "not an Integer or Float");
      out += e.text;
      break;
    case Expression::Kind::kDateTime:
      if (!is_date_time_token(e.text)) {
        encode_fail("DateTime", e.text, "not of the form [+|-]YYYYMMDDThhmmssmmm[letter]");
      }
      out += e.text;
      break;
    case Expression::Kind::kList: {
      out += '(';
      bool first = true;
      for (const auto& item : e.items) {
        if (!first) out += ' ';
        first = false;
        encode_expression_to(item, out);
      }
      out += ')';
      break;
    }
  }
}

void encode_user_params(const std::vector<UserParameter>& params, std::string& out) {
  if (params.empty()) return;
  CaseFoldedNames seen;
  for (std::size_t i = 0; i < params.size(); ++i) {
    const std::string& name = params[i].first;
    const std::string colon_name = ":" + name;
    if (!is_user_parameter_name(colon_name) || !is_word_token(name)) {
      encode_fail("user parameter name", name, "must be X-<word characters>");
    }
    if (!seen.insert(name)) encode_fail("user parameter", name, "given twice");
    out += ' ';
    out += colon_name;
    out += ' ';
    encode_expression_to(params[i].second, out);
  }
}

void encode_aid(const AgentIdentifier& aid, std::string& out) {
  if (!is_word_token(aid.name)) encode_fail("agent-identifier :name", aid.name, "not a Word");
  out += "(agent-identifier :name ";
  out += aid.name;
  if (!aid.addresses.empty()) {
    out += " :addresses (sequence";
    for (const auto& url : aid.addresses) {
      out += ' ';
      if (is_word_token(url)) {
        out += url;
      } else {
        encode_string(url, false, out);
      }
    }
    out += ')';
  }
  if (!aid.resolvers.empty()) {
    out += " :resolvers (sequence";
    for (const auto& r : aid.resolvers) {
      out += ' ';
      encode_aid(r, out);
    }
    out += ')';
  }
  encode_user_params(aid.user_params, out);
  out += ')';
}

void encode_aid_set(std::string_view name, const std::vector<AgentIdentifier>& aids,
                    std::string& out) {
  out += ' ';
  out += name;
  out += " (set";
  for (const auto& a : aids) {
    out += ' ';
    encode_aid(a, out);
  }
  out += ')';
}

void encode_param(std::string_view name, const std::optional<Expression>& e, std::string& out) {
  if (!e) return;
  out += ' ';
  out += name;
  out += ' ';
  encode_expression_to(*e, out);
}

}  // namespace

Expression parse_expression(std::string_view text, const ParseLimits& limits) {
  return Parser(text, limits).top_expression();
}

Message parse_message(std::string_view text, const ParseLimits& limits) {
  return Parser(text, limits).top_message();
}

void encode_expression(const Expression& e, std::string& out) { encode_expression_to(e, out); }

std::string encode_expression(const Expression& e) {
  std::string out;
  out.reserve(64);
  encode_expression_to(e, out);
  return out;
}

void encode_message(const Message& m, std::string& out) {
  // One allocation for typical messages: content plus ~64 bytes an agent-identifier.
  out.reserve(out.size() + 192 + (m.content ? m.content->size() : 0) +
              64 * (m.receivers.size() + m.reply_to.size()));
  out += '(';
  out += to_string(m.performative);
  if (m.sender) {
    out += " :sender ";
    encode_aid(*m.sender, out);
  }
  if (!m.receivers.empty()) encode_aid_set(":receiver", m.receivers, out);
  if (!m.reply_to.empty()) encode_aid_set(":reply-to", m.reply_to, out);
  if (m.content) {
    out += " :content ";
    encode_string(*m.content, false, out);
  }
  encode_param(":language", m.language, out);
  encode_param(":encoding", m.encoding, out);
  encode_param(":ontology", m.ontology, out);
  if (m.protocol) {
    if (m.protocol->kind != Expression::Kind::kWord) {
      encode_fail(":protocol", m.protocol->text, "must be a Word");
    }
    encode_param(":protocol", m.protocol, out);
  }
  encode_param(":conversation-id", m.conversation_id, out);
  encode_param(":reply-with", m.reply_with, out);
  encode_param(":in-reply-to", m.in_reply_to, out);
  if (m.reply_by) {
    if (m.reply_by->kind != Expression::Kind::kDateTime) {
      encode_fail(":reply-by", m.reply_by->text, "must be a DateTime");
    }
    encode_param(":reply-by", m.reply_by, out);
  }
  encode_user_params(m.user_params, out);
  out += ')';
}

std::string encode_message(const Message& m) {
  std::string out;
  encode_message(m, out);
  return out;
}

}  // namespace piconet::acl
