#include "acl/bit_efficient.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "acl/expression.hpp"
#include "acl/text.hpp"

namespace piconet::acl {
namespace {

// ------------------------------------------------------------- the codes

// Message parameters (SC00069).
constexpr unsigned char kUserParameter = 0x00;
constexpr unsigned char kEnd = 0x01;  // end of message, of a collection, of an AID
constexpr unsigned char kSender = 0x02;
constexpr unsigned char kReceiver = 0x03;
constexpr unsigned char kContent = 0x04;
constexpr unsigned char kReplyWith = 0x05;
constexpr unsigned char kReplyBy = 0x06;
constexpr unsigned char kInReplyTo = 0x07;
constexpr unsigned char kReplyTo = 0x08;
constexpr unsigned char kLanguage = 0x09;
constexpr unsigned char kEncoding = 0x0A;
constexpr unsigned char kOntology = 0x0B;
constexpr unsigned char kProtocol = 0x0C;
constexpr unsigned char kConversationId = 0x0D;

// Agent identifier parts.
constexpr unsigned char kAid = 0x02;
constexpr unsigned char kAddresses = 0x02;
constexpr unsigned char kResolvers = 0x03;
constexpr unsigned char kAidUserParameter = 0x04;

// Tokens.
constexpr unsigned char kWord = 0x10;
constexpr unsigned char kWordIndex = 0x11;
constexpr unsigned char kDecimal = 0x12;
constexpr unsigned char kHexadecimal = 0x13;
constexpr unsigned char kStringTerminated = 0x14;
constexpr unsigned char kStringIndex = 0x15;
constexpr unsigned char kLen8 = 0x16;
constexpr unsigned char kLen16 = 0x17;
constexpr unsigned char kByteSeqIndex = 0x18;
constexpr unsigned char kLen32 = 0x19;
constexpr unsigned char kDateAbsolute = 0x20;
constexpr unsigned char kDatePlus = 0x21;
constexpr unsigned char kDateMinus = 0x22;
constexpr unsigned char kDateDesignated = 0x04;  // added to the three above
constexpr unsigned char kLevelUp = 0x40;         // ')' [then a token: 0x50 ..]
constexpr unsigned char kLevelDown = 0x60;       // '(' [then a token: 0x70 ..]
constexpr unsigned char kStringExpression = 0xFF;

constexpr std::size_t kDateBytes = 9;  // YYYYMMDDhhmmssmmm: 17 digit codes and a 0

// Digit codes (a nibble each): 0 ends the digits, 1..10 are '0'..'9'.
constexpr char kNoDigit = 0;
constexpr std::array<char, 16> kDigitOf{kNoDigit, '0', '1', '2',      '3', '4', '5', '6',
                                        '7',      '8', '9', kNoDigit, '+', 'e', '-', '.'};

unsigned char digit_code(char c) {
  if (c >= '0' && c <= '9') return static_cast<unsigned char>(c - '0' + 1);
  switch (c) {
    case '+':
      return 0x0C;
    case 'e':
    case 'E':
      return 0x0D;
    case '-':
      return 0x0E;
    case '.':
      return 0x0F;
    default:
      return 0;  // the callers pass number and DateTime digits only
  }
}

using text::encode_fail;
using text::quote;
using text::to_lower;

std::string hex_byte(unsigned char b) {
  constexpr char kHex[] = "0123456789ABCDEF";
  return std::string("0x") + kHex[b >> 4] + kHex[b & 0xF];
}

bool is_user_parameter_word(std::string_view name) {
  return name.size() > 2 && to_lower(name[0]) == 'x' && name[1] == '-' && is_word_token(name);
}

// ---------------------------------------------------------------- encoding

void put(unsigned char b, std::string& out) { out += static_cast<char>(b); }

void put_word(std::string_view w, std::string& out) {
  put(kWord, out);
  out.append(w);
  put(0x00, out);
}

void put_string(std::string_view s, std::string& out) {
  const std::size_t n = s.size();
  if (n <= 0xFF) {
    put(kLen8, out);
    put(static_cast<unsigned char>(n), out);
  } else if (n <= 0xFFFF) {
    put(kLen16, out);
    put(static_cast<unsigned char>(n >> 8), out);
    put(static_cast<unsigned char>(n), out);
  } else {
    if (n > 0xFFFFFFFFu) encode_fail("string", s.substr(0, 16), "longer than 2^32 - 1 bytes");
    put(kLen32, out);
    for (int shift = 24; shift >= 0; shift -= 8) put(static_cast<unsigned char>(n >> shift), out);
  }
  out.append(s);
}

/// Two digit codes a byte, the first in the high nibble; a 0 code ends them
/// (the low nibble of the last byte, or a byte 0x00 of its own).
void put_digits(std::string_view text, std::string& out) {
  std::size_t i = 0;
  for (; i + 1 < text.size(); i += 2) {
    put(static_cast<unsigned char>(digit_code(text[i]) << 4 | digit_code(text[i + 1])), out);
  }
  put(i < text.size() ? static_cast<unsigned char>(digit_code(text[i]) << 4) : 0x00, out);
}

void put_expression(const Expression& e, std::string& out);

void put_date_time(std::string_view text, std::string& out) {
  // [+-]? YYYYMMDD T hhmmssmmm [letter]?
  unsigned char code = kDateAbsolute;
  std::string_view rest = text;
  if (!rest.empty() && (rest.front() == '+' || rest.front() == '-')) {
    code = rest.front() == '+' ? kDatePlus : kDateMinus;
    rest.remove_prefix(1);
  }
  const bool designated = rest.size() == 19;
  if (designated) code = static_cast<unsigned char>(code + kDateDesignated);
  put(code, out);
  std::string digits(rest.substr(0, 8));
  digits.append(rest.substr(9, 9));
  put_digits(digits, out);
  if (designated) out += rest[18];
}

void put_list(const Expression& e, std::string& out) {
  std::size_t first = 0;
  if (!e.items.empty() && e.items.front().kind == Expression::Kind::kWord) {
    const std::string& w = e.items.front().text;
    if (!is_word_token(w)) encode_fail("word", w, "not a Word");
    put(kLevelDown | kWord, out);  // 0x70: '(' and a word
    out.append(w);
    put(0x00, out);
    first = 1;
  } else {
    put(kLevelDown, out);
  }
  for (std::size_t i = first; i < e.items.size(); ++i) put_expression(e.items[i], out);
  put(kLevelUp, out);
}

void put_expression(const Expression& e, std::string& out) {
  switch (e.kind) {
    case Expression::Kind::kWord:
      if (!is_word_token(e.text)) {
        encode_fail("word", e.text,
                    "not a Word (first byte not # 0-9 - @ \", no bytes 0x00-0x20 ( ), valid "
                    "UTF-8, not a number)");
      }
      put_word(e.text, out);
      break;
    case Expression::Kind::kString:
      put_string(e.text, out);
      break;
    case Expression::Kind::kNumber:
      if (!is_number_token(e.text)) encode_fail("number", e.text, "not an Integer or Float");
      put(kDecimal, out);
      put_digits(e.text, out);
      break;
    case Expression::Kind::kDateTime:
      // SC00069 has no DateTime inside an expression: it travels as the word
      // of its text, which a decoder reads back as a DateTime (the token
      // rules of the string form, where DateTime wins over Word).
      if (!is_date_time_token(e.text)) {
        encode_fail("DateTime", e.text, "not of the form [+|-]YYYYMMDDThhmmssmmm[letter]");
      }
      put_word(e.text, out);
      break;
    case Expression::Kind::kList:
      put_list(e, out);
      break;
  }
}

void put_user_parameters(const std::vector<UserParameter>& params, unsigned char code,
                         std::string& out) {
  text::CaseFoldedNames seen;
  for (const auto& [name, value] : params) {
    if (!is_user_parameter_word(name)) {
      encode_fail("user parameter name", name, "must be X-<word characters>");
    }
    if (!seen.insert(name)) encode_fail("user parameter", name, "given twice");
    put(code, out);
    put_word(name, out);
    put_expression(value, out);
  }
}

void put_aid(const AgentIdentifier& aid, std::string& out) {
  if (!is_word_token(aid.name)) encode_fail("agent-identifier :name", aid.name, "not a Word");
  put(kAid, out);
  put_word(aid.name, out);
  if (!aid.addresses.empty()) {
    put(kAddresses, out);
    for (const auto& url : aid.addresses) {
      if (is_word_token(url)) {
        put_word(url, out);
      } else {
        put_string(url, out);
      }
    }
    put(kEnd, out);
  }
  if (!aid.resolvers.empty()) {
    put(kResolvers, out);
    for (const auto& r : aid.resolvers) put_aid(r, out);
    put(kEnd, out);
  }
  put_user_parameters(aid.user_params, kAidUserParameter, out);
  put(kEnd, out);
}

void put_aid_set(unsigned char code, const std::vector<AgentIdentifier>& aids, std::string& out) {
  put(code, out);
  for (const auto& a : aids) put_aid(a, out);
  put(kEnd, out);
}

void put_parameter(unsigned char code, const std::optional<Expression>& e, std::string& out) {
  if (!e) return;
  put(code, out);
  put_expression(*e, out);
}

// ---------------------------------------------------------------- decoding

/// What a BinExpression read: the expression, and a token that followed
/// its closing byte (0x50 ..: ")" and a token at the level above).
struct Read {
  Expression expression;
  std::optional<Expression> after;
  std::size_t after_offset = 0;
};

class Decoder {
 public:
  Decoder(std::string_view in, const ParseLimits& limits) : in_(in), limits_(limits) {
    if (in_.size() > limits_.max_message_bytes) {
      fail(limits_.max_message_bytes, "input of " + std::to_string(in_.size()) +
                                          " bytes is over the limit of " +
                                          std::to_string(limits_.max_message_bytes) + " bytes");
    }
  }

  Message message() {
    Message m;
    if (in_.empty()) fail(0, "expected a message id 0xFA, found end of input");
    const unsigned char id = byte_at(0);
    if (id == 0xFB || id == 0xFC) {
      fail(0, "message id " + hex_byte(id) + " uses code tables, which are not supported (0xFA)");
    }
    if (id != kBitEfficientId) {
      fail(0, "expected a bit-efficient message id 0xFA, found " + hex_byte(id));
    }
    pos_ = 1;
    const std::size_t version_at = pos_;
    const unsigned char version = take("the version");
    if (version != kBitEfficientVersion) {
      fail(version_at, "version " + hex_byte(version) + " is not supported (0x10, SC00069 1.0)");
    }
    enter(0);
    m.performative = message_type();
    std::uint32_t seen = 0;
    text::CaseFoldedNames user_names;
    for (;;) {
      const std::size_t at = pos_;
      const unsigned char code = take("a message parameter or the end 0x01");
      if (code == kEnd) break;
      if (code == kUserParameter) {
        user_parameter(m.user_params, user_names, at);
        continue;
      }
      if (code > kConversationId) {
        fail(at, "unknown message parameter code " + hex_byte(code) +
                     " (0x00 user-defined, 0x02..0x0D predefined, 0x01 end)");
      }
      const std::uint32_t bit = 1u << code;
      if (seen & bit) fail(at, "message parameter " + hex_byte(code) + " given twice");
      seen |= bit;
      switch (code) {
        case kSender:
          m.sender = agent_identifier(":sender");
          break;
        case kReceiver:
          aid_collection(m.receivers, ":receiver");
          break;
        case kReplyTo:
          aid_collection(m.reply_to, ":reply-to");
          break;
        case kContent: {
          const std::size_t string_at = pos_;
          const unsigned char string_code = take("a string for :content");
          m.content = bin_string(":content", string_code, string_at);
          break;
        }
        case kReplyWith:
          m.reply_with = expression_value(":reply-with");
          break;
        case kReplyBy:
          m.reply_by = date_time_token();
          break;
        case kInReplyTo:
          m.in_reply_to = expression_value(":in-reply-to");
          break;
        case kLanguage:
          m.language = expression_value(":language");
          break;
        case kEncoding:
          m.encoding = expression_value(":encoding");
          break;
        case kOntology:
          m.ontology = expression_value(":ontology");
          break;
        case kProtocol:
          m.protocol = Expression::word(word(":protocol"));
          break;
        case kConversationId:
          m.conversation_id = expression_value(":conversation-id");
          break;
        default:  // kEnd, kUserParameter: handled above
          break;
      }
    }
    leave();
    if (pos_ != in_.size()) {
      fail(pos_, std::to_string(in_.size() - pos_) +
                     " bytes after the end of the message (exactly one is allowed)");
    }
    return m;
  }

 private:
  [[noreturn]] static void fail(std::size_t offset, const std::string& what) {
    throw ParseError(offset, what);
  }

  unsigned char byte_at(std::size_t i) const { return static_cast<unsigned char>(in_[i]); }

  /// The next byte; end of input is an error that says what was expected.
  unsigned char take(std::string_view what) {
    if (pos_ >= in_.size()) fail(pos_, "expected " + std::string(what) + ", found end of input");
    return byte_at(pos_++);
  }

  void enter(std::size_t at) {
    if (++depth_ > limits_.max_depth) {
      fail(at, "nesting deeper than the limit of " + std::to_string(limits_.max_depth));
    }
  }
  void leave() { --depth_; }

  Performative message_type() {
    const std::size_t at = pos_;
    const unsigned char code = take("a message type");
    if (code >= 0x01 && code <= 0x16) return static_cast<Performative>(code - 1);
    if (code != 0x00) {
      fail(at, "unknown message type " + hex_byte(code) +
                   " (0x01..0x16 predefined, 0x00 and a word user-defined)");
    }
    const std::size_t word_at = pos_;
    const std::string name = bin_word_text("the user-defined message type");
    const auto p = performative_from_string(name);
    if (!p) fail(word_at, "unknown performative " + quote(name));
    return *p;
  }

  /// The bytes of a BinWord 0x10 ... 0x00 at pos_, not yet classified.
  std::string bin_word_text(std::string_view where) {
    const std::size_t at = pos_;
    const unsigned char code = take("a word (0x10) for " + std::string(where));
    if (code == kWordIndex)
      fail(at, "a code table index (0x11) for " + std::string(where) +
                   ": code tables are not supported");
    if (code != kWord) {
      fail(at, "expected a word (0x10) for " + std::string(where) + ", found " + hex_byte(code));
    }
    return terminated_word(at, where);
  }

  /// The bytes up to a 0x00 that ends the word opened at `open`.
  std::string terminated_word(std::size_t open, std::string_view where) {
    const std::size_t start = pos_;
    const std::size_t end = in_.find('\0', start);
    if (end == std::string_view::npos) {
      fail(open, "word for " + std::string(where) + " without its end byte 0x00");
    }
    pos_ = end + 1;
    return std::string(in_.substr(start, end - start));
  }

  /// A BinWord that must be a Word (an agent name, :protocol).
  std::string word(std::string_view where) {
    const std::size_t at = pos_;
    std::string w = bin_word_text(where);
    if (classify_atom(w) != AtomKind::kWord) {
      fail(at + 1, "expected a word for " + std::string(where) + ", found " + quote(w) +
                       (w.empty() ? " (empty)" : ""));
    }
    return w;
  }

  /// A word token read as the string form reads a token: a word, or a
  /// number or DateTime where its text is one.
  Expression token(std::string text, std::size_t open) {
    switch (classify_atom(text)) {
      case AtomKind::kWord:
        return Expression::word(std::move(text));
      case AtomKind::kNumber:
        return Expression::number(std::move(text));
      case AtomKind::kDateTime:
        return Expression::date_time(std::move(text));
      case AtomKind::kInvalid:
        break;
    }
    fail(open + 1, "not a word: " + quote(text) +
                       (text.empty() ? " (empty)"
                                     : " (a word holds no byte 0x00-0x20, '(' or ')', is valid "
                                       "UTF-8 and does not start with # 0-9 - @ \")"));
  }

  std::size_t length(unsigned char code, std::size_t open, std::string_view where) {
    const std::size_t bytes = code == kLen8 ? 1 : code == kLen16 ? 2 : 4;
    if (in_.size() - pos_ < bytes) {
      fail(open, "length of the byte sequence of " + std::string(where) + " cut off (" +
                     std::to_string(bytes) + " bytes)");
    }
    std::size_t n = 0;
    for (std::size_t i = 0; i < bytes; ++i) n = n << 8 | byte_at(pos_ + i);
    pos_ += bytes;
    if (n > in_.size() - pos_) {
      fail(open, "byte sequence of " + std::string(where) + " claims " + std::to_string(n) +
                     " bytes but only " + std::to_string(in_.size() - pos_) + " follow");
    }
    return n;
  }

  /// A BinString whose code (at `open`) was read: its decoded bytes.
  std::string bin_string(std::string_view where, unsigned char code, std::size_t open) {
    switch (code) {
      case kLen8:
      case kLen16:
      case kLen32: {
        const std::size_t n = length(code, open, where);
        std::string s(in_.substr(pos_, n));
        pos_ += n;
        return s;
      }
      case kStringTerminated:
        return terminated_string(open, where);
      case kStringIndex:
      case kByteSeqIndex:
        fail(open, "a code table index (" + hex_byte(code) + ") for " + std::string(where) +
                       ": code tables are not supported");
      default:
        fail(open, "expected a string (0x14, 0x16, 0x17 or 0x19) for " + std::string(where) +
                       ", found " + hex_byte(code));
    }
  }

  /// 0x14 String 0x00, String in the string form: "..." (the only escape
  /// is \") or #N"<N bytes>.
  std::string terminated_string(std::size_t open, std::string_view where) {
    const std::size_t start = pos_;
    const unsigned char first = take("'\"' or '#' of the string of " + std::string(where));
    std::string out;
    if (first == '"') {
      for (;;) {
        const std::size_t q = in_.find('"', pos_);
        if (q == std::string_view::npos) {
          fail(start, "unterminated string of " + std::string(where) + ": no closing '\"'");
        }
        if (const std::size_t nul = in_.substr(pos_, q - pos_).find('\0');
            nul != std::string_view::npos) {
          fail(pos_ + nul, "NUL byte in a quoted string of " + std::string(where));
        }
        if (q > pos_ && in_[q - 1] == '\\') {
          out.append(in_.substr(pos_, q - 1 - pos_));
          out += '"';
          pos_ = q + 1;
          continue;
        }
        out.append(in_.substr(pos_, q - pos_));
        pos_ = q + 1;
        break;
      }
    } else if (first == '#') {
      std::size_t n = 0;
      const std::size_t digits = pos_;
      while (pos_ < in_.size() && in_[pos_] >= '0' && in_[pos_] <= '9') {
        if (n > in_.size())
          fail(start, "byte-length string of " + std::string(where) +
                          " claims more bytes than the input holds");
        n = n * 10 + static_cast<std::size_t>(in_[pos_] - '0');
        ++pos_;
      }
      if (pos_ == digits || take("'\"' after the length") != '"') {
        fail(start, "expected #N\" to start the byte-length string of " + std::string(where));
      }
      if (n > in_.size() - pos_) {
        fail(start, "byte-length string of " + std::string(where) + " claims " + std::to_string(n) +
                        " bytes but only " + std::to_string(in_.size() - pos_) + " follow");
      }
      out.assign(in_.substr(pos_, n));
      pos_ += n;
    } else {
      fail(start, "expected '\"' or '#' to start the string (0x14) of " + std::string(where) +
                      ", found " + hex_byte(first));
    }
    const std::size_t end_at = pos_;
    if (take("the end byte 0x00 of the string") != 0x00) {
      fail(end_at, "expected the end byte 0x00 of the string (0x14) at offset " +
                       std::to_string(open) + ", found " + hex_byte(byte_at(end_at)));
    }
    return out;
  }

  /// Digit codes up to the 0 code; the text they spell.
  std::string digits(std::size_t open, std::string_view where) {
    std::string text;
    for (;;) {
      const std::size_t at = pos_;
      if (pos_ >= in_.size()) fail(open, "digits of " + std::string(where) + " without their end");
      const unsigned char b = byte_at(pos_++);
      const unsigned hi = b >> 4u, lo = b & 0xFu;
      if (hi == 0) {
        if (lo != 0) fail(at, "digit code after the end code 0 in " + hex_byte(b));
        return text;
      }
      if (hi == 0xB) fail(at, "digit code 0xB is not defined (in " + hex_byte(b) + ")");
      text += kDigitOf[hi];
      if (lo == 0) return text;
      if (lo == 0xB) fail(at, "digit code 0xB is not defined (in " + hex_byte(b) + ")");
      text += kDigitOf[lo];
    }
  }

  Expression number(std::size_t open) {
    std::string text = digits(open, "a number");
    if (!is_number_token(text)) {
      fail(open, "the digits " + quote(text) + " are not a number (SC00070 Integer or Float)");
    }
    return Expression::number(std::move(text));
  }

  Expression date_time_token() {
    const std::size_t open = pos_;
    const unsigned char code = take("a DateTime (0x20..0x22, 0x24..0x26) for :reply-by");
    const unsigned char base = code & ~kDateDesignated;
    if (base < kDateAbsolute || base > kDateMinus) {
      fail(open,
           "expected a DateTime (0x20..0x22, 0x24..0x26) for :reply-by, found " + hex_byte(code));
    }
    if (in_.size() - pos_ < kDateBytes) fail(open, "DateTime of :reply-by cut off (9 bytes)");
    std::string date;
    if (base == kDatePlus) date += '+';
    if (base == kDateMinus) date += '-';
    const std::size_t first = pos_;
    for (std::size_t i = 0; i < kDateBytes; ++i) {
      const unsigned char b = byte_at(pos_++);
      const unsigned codes[2] = {static_cast<unsigned>(b >> 4), static_cast<unsigned>(b & 0xF)};
      for (unsigned k = 0; k < 2; ++k) {
        const std::size_t n = 2 * i + k;  // digit n of YYYYMMDDhhmmssmmm
        if (n == 17) {
          if (codes[k] != 0) fail(first + i, "DateTime: the 18th digit code must be 0");
          continue;
        }
        if (codes[k] < 1 || codes[k] > 10) {
          fail(first + i, "DateTime: digit code " + std::to_string(codes[k]) + " is not a digit");
        }
        if (n == 8) date += 'T';
        date += kDigitOf[codes[k]];
      }
    }
    if (code & kDateDesignated) date += static_cast<char>(take("the DateTime's type designator"));
    if (!is_date_time_token(date)) fail(open, "not a DateTime: " + quote(date));
    return Expression::date_time(std::move(date));
  }

  /// A BinExpression that is a whole parameter value: no token may follow
  /// its closing byte.
  Expression expression_value(std::string_view where) {
    Read r = expression(where);
    if (r.after) {
      fail(r.after_offset, "a token after the closing byte of the expression of " +
                               std::string(where) + " (it has no enclosing list)");
    }
    return std::move(r.expression);
  }

  /// One BinExpression at pos_.
  Read expression(std::string_view where) {
    const std::size_t open = pos_;
    const unsigned char code = take("an expression for " + std::string(where));
    if (code == kLevelDown || (code & 0xF0) == kLevelDown + 0x10) return list(code, open, where);
    Read r;
    r.expression = atom(code, open, where);
    return r;
  }

  /// A token other than a list, whose code (at `open`) was read.
  Expression atom(unsigned char code, std::size_t open, std::string_view where) {
    switch (code) {
      case kWord:
        return token(terminated_word(open, where), open);
      case kWordIndex:
        fail(open, "a code table index (0x11) in " + std::string(where) +
                       ": code tables are not supported");
      case kDecimal:
        return number(open);
      case kHexadecimal:
        fail(open, "hexadecimal number (0x13) in " + std::string(where) +
                       ": NaN, infinity and hexadecimal are not numbers here");
      case kStringExpression: {
        const std::size_t at = pos_;
        return Expression::string(bin_string(where, take("a string after 0xFF"), at));
      }
      default:
        if (code >= kStringTerminated && code <= kLen32) {
          return Expression::string(bin_string(where, code, open));
        }
        fail(open,
             "expected an expression for " + std::string(where) + ", found " + hex_byte(code));
    }
  }

  /// The token carried by a level byte 0x5X or 0x7X (X = the token's code).
  Expression level_token(unsigned char code, std::size_t open, std::string_view where) {
    const unsigned char kind = code & 0x0F;
    switch (kind) {
      case 0x0:
        return token(terminated_word(open, where), open);
      case 0x2:
        return number(open);
      case 0x3:
        return atom(kHexadecimal, open, where);
      case 0x4:
        return Expression::string(terminated_string(open, where));
      case 0x6:
      case 0x7:
      case 0x8: {
        const unsigned char len = kind == 0x6 ? kLen8 : kind == 0x7 ? kLen16 : kLen32;
        return Expression::string(bin_string(where, len, open));
      }
      case 0x1:
      case 0x5:
      case 0x9:
        fail(open, "a code table index (" + hex_byte(code) + ") in " + std::string(where) +
                       ": code tables are not supported");
      default:
        fail(open, "undefined expression code " + hex_byte(code) + " in " + std::string(where));
    }
  }

  /// A list whose opening code (0x60, or 0x7X: '(' and a token) is at `open`.
  Read list(unsigned char code, std::size_t open, std::string_view where) {
    enter(open);
    std::vector<Expression> items;
    if (code != kLevelDown) items.push_back(level_token(code, open, where));
    Read r;
    for (;;) {
      const std::size_t at = pos_;
      if (pos_ >= in_.size()) {
        fail(pos_, "end of input inside the list opened at offset " + std::to_string(open));
      }
      const unsigned char b = byte_at(pos_);
      if (b == kLevelUp || (b & 0xF0) == kLevelUp + 0x10) {
        ++pos_;
        if (b != kLevelUp) {
          r.after = level_token(b, at, where);
          r.after_offset = at;
        }
        break;
      }
      Read item = expression(where);
      items.push_back(std::move(item.expression));
      if (item.after) items.push_back(std::move(*item.after));
    }
    leave();
    r.expression = Expression::list(std::move(items));
    return r;
  }

  void user_parameter(std::vector<UserParameter>& params, text::CaseFoldedNames& seen,
                      std::size_t at) {
    const std::size_t name_at = pos_;
    std::string name = bin_word_text("a user-defined parameter's name");
    if (!is_user_parameter_word(name)) {
      fail(name_at, "user-defined parameter name " + quote(name) + " must be X-<word characters>");
    }
    if (!seen.insert(name)) fail(at, "parameter " + quote(":" + name) + " given twice");
    Expression value = expression_value(":" + name);
    params.emplace_back(std::move(name), std::move(value));
  }

  AgentIdentifier agent_identifier(std::string_view where) {
    const std::size_t open = pos_;
    const unsigned char code = take("an agent-identifier (0x02) for " + std::string(where));
    if (code != kAid) {
      fail(open, "expected an agent-identifier (0x02) for " + std::string(where) + ", found " +
                     hex_byte(code));
    }
    enter(open);
    AgentIdentifier aid;
    aid.name = word(std::string(where) + " :name");
    bool has_addresses = false, has_resolvers = false;
    text::CaseFoldedNames user_names;
    for (;;) {
      const std::size_t at = pos_;
      const unsigned char part = take("an agent-identifier part or its end 0x01");
      if (part == kEnd) break;
      if (part == kAddresses) {
        if (has_addresses) fail(at, "parameter :addresses given twice in agent-identifier");
        has_addresses = true;
        enter(at);
        for (;;) {
          const std::size_t url_at = pos_;
          const unsigned char c = take("an address or the end 0x01 of :addresses");
          if (c == kEnd) break;
          if (c == kWord) {
            std::string url = terminated_word(url_at, ":addresses");
            if (classify_atom(url) != AtomKind::kWord) {
              fail(url_at + 1, "expected a URL word in :addresses, found " + quote(url));
            }
            aid.addresses.push_back(std::move(url));
          } else {
            aid.addresses.push_back(bin_string(":addresses", c, url_at));
          }
        }
        leave();
      } else if (part == kResolvers) {
        if (has_resolvers) fail(at, "parameter :resolvers given twice in agent-identifier");
        has_resolvers = true;
        enter(at);
        while (!at_end_byte()) aid.resolvers.push_back(agent_identifier(":resolvers"));
        leave();
      } else if (part == kAidUserParameter) {
        user_parameter(aid.user_params, user_names, at);
      } else {
        fail(at, "unknown agent-identifier part " + hex_byte(part) +
                     " (0x02 addresses, 0x03 resolvers, 0x04 user-defined, 0x01 end)");
      }
    }
    leave();
    return aid;
  }

  /// Consumes a 0x01 or returns false; end of input is an error.
  bool at_end_byte() {
    if (pos_ >= in_.size()) fail(pos_, "expected an agent-identifier or 0x01, found end of input");
    if (byte_at(pos_) != kEnd) return false;
    ++pos_;
    return true;
  }

  void aid_collection(std::vector<AgentIdentifier>& out, std::string_view where) {
    enter(pos_ - 1);
    while (!at_end_byte()) out.push_back(agent_identifier(where));
    leave();
  }

  std::string_view in_;
  const ParseLimits& limits_;
  std::size_t pos_ = 0;
  std::size_t depth_ = 0;
};

}  // namespace

bool is_bit_efficient(std::string_view body) {
  if (body.empty()) return false;
  const auto b = static_cast<unsigned char>(body.front());
  return b == 0xFA || b == 0xFB || b == 0xFC;
}

void encode_bit_efficient(const Message& m, std::string& out) {
  std::string body;
  body.reserve(64 + (m.content ? m.content->size() : 0) +
               24 * (m.receivers.size() + m.reply_to.size()));
  put(kBitEfficientId, body);
  put(kBitEfficientVersion, body);
  put(static_cast<unsigned char>(static_cast<unsigned>(m.performative) + 1), body);
  if (m.sender) {
    put(kSender, body);
    put_aid(*m.sender, body);
  }
  if (!m.receivers.empty()) put_aid_set(kReceiver, m.receivers, body);
  if (!m.reply_to.empty()) put_aid_set(kReplyTo, m.reply_to, body);
  if (m.content) {
    put(kContent, body);
    put_string(*m.content, body);
  }
  put_parameter(kLanguage, m.language, body);
  put_parameter(kEncoding, m.encoding, body);
  put_parameter(kOntology, m.ontology, body);
  if (m.protocol) {
    if (m.protocol->kind != Expression::Kind::kWord || !is_word_token(m.protocol->text)) {
      encode_fail(":protocol", m.protocol->text, "must be a Word");
    }
    put(kProtocol, body);
    put_word(m.protocol->text, body);
  }
  put_parameter(kConversationId, m.conversation_id, body);
  put_parameter(kReplyWith, m.reply_with, body);
  put_parameter(kInReplyTo, m.in_reply_to, body);
  if (m.reply_by) {
    if (m.reply_by->kind != Expression::Kind::kDateTime || !is_date_time_token(m.reply_by->text)) {
      encode_fail(":reply-by", m.reply_by->text, "must be a DateTime");
    }
    put(kReplyBy, body);
    put_date_time(m.reply_by->text, body);
  }
  put_user_parameters(m.user_params, kUserParameter, body);
  put(kEnd, body);
  out.append(body);  // nothing is appended when a value can not be written
}

std::string encode_bit_efficient(const Message& m) {
  std::string out;
  encode_bit_efficient(m, out);
  return out;
}

Message decode_bit_efficient(std::string_view bytes, const ParseLimits& limits) {
  return Decoder(bytes, limits).message();
}

Message decode_any(std::string_view body, const ParseLimits& limits) {
  return is_bit_efficient(body) ? decode_bit_efficient(body, limits) : parse_message(body, limits);
}

}  // namespace piconet::acl
