#pragma once
// Expressions of the FIPA-ACL string representation (SC00070 section 2):
// words, strings, numbers, DateTime tokens and nested lists, and the lexical
// rules that tell them apart.
//
//   Expression = Word | String | Number | DateTime | "(" Expression* ")"
//   Word       = [~ 0x00-0x20 ( ) # 0-9 - @] [~ 0x00-0x20 ( )]*
//   String     = StringLiteral | ByteLengthEncodedString
//   StringLiteral = '"' ([~ '"'] | '\"')* '"'        (the only escape is \")
//   ByteLengthEncodedString = "#" Digit+ '"' <that many bytes>
//   Number     = Integer | Float
//   Integer    = Sign? Digit+                         (no hexadecimal)
//   Float      = Sign? FloatMantissa FloatExponent? | Sign? Digit+ FloatExponent
//   FloatMantissa = Digit+ "." Digit* | Digit* "." Digit+
//   FloatExponent = ("e" | "E") Sign? Digit+
//   DateTime   = Sign? YYYYMMDD "T" hhmmssmmm TypeDesignator?   (designator: a letter)

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace piconet::acl {

/// One expression. Text is kept exactly as written (numbers and DateTime as
/// their token text, so encode(parse(x)) reproduces them), strings decoded.
struct Expression {
  enum class Kind {
    kWord,      ///< a Word token, case kept
    kString,    ///< a StringLiteral or ByteLengthEncodedString, decoded bytes
    kNumber,    ///< an Integer or Float token, its text
    kDateTime,  ///< a DateTime token, its text
    kList,      ///< ( Expression* )
  };
  Kind kind = Kind::kWord;
  std::string text;                  ///< word, decoded string, number or DateTime text
  bool byte_length_encoded = false;  ///< kString: it arrived as #N"... (a hint for encoding)
  std::vector<Expression> items;     ///< kList

  static Expression word(std::string w);
  static Expression string(std::string s);
  static Expression number(std::string n);
  static Expression date_time(std::string d);
  static Expression list(std::vector<Expression> items);

  /// Equality of values: kind, text and items. How a string was written
  /// (quoted or byte-length) is representation, not value, and is ignored.
  friend bool operator==(const Expression& a, const Expression& b);
};

/// What a maximal run of non-delimiter bytes (delimiters: bytes 0x00-0x20,
/// '(' and ')') is by the lexical rules. Number and DateTime win over Word
/// where both would match ("+5", ".5").
enum class AtomKind { kWord, kNumber, kDateTime, kInvalid };
AtomKind classify_atom(std::string_view token);

bool is_number_token(std::string_view token);
bool is_date_time_token(std::string_view token);
/// A Word that reads back as a Word: legal first byte, no delimiter, valid
/// UTF-8, does not start with '"', and is not a Number or DateTime.
bool is_word_token(std::string_view token);

/// Offset of the first byte that breaks UTF-8 (overlong forms, surrogates and
/// code points above U+10FFFF are invalid), or npos when the text is valid.
std::size_t find_invalid_utf8(std::string_view text);
inline bool is_valid_utf8(std::string_view text) {
  return find_invalid_utf8(text) == std::string_view::npos;
}

/// True when a string must travel as a byte-length string: it holds '"',
/// '\\', a control byte (0x00-0x1f, 0x7f) or a non-ASCII byte.
bool needs_byte_length_encoding(std::string_view s);

}  // namespace piconet::acl
