#pragma once
// Expressions of the FIPA-ACL string representation (SC00070 section 2):
// words, strings, numbers, DateTime tokens and nested lists.

#include <string>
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
  std::string text;                 ///< word, decoded string, number or DateTime text
  bool byte_length_encoded = false; ///< kString: it arrived as #N"...
  std::vector<Expression> items;    ///< kList

  static Expression word(std::string w);
  static Expression string(std::string s);
  static Expression number(std::string n);
  static Expression date_time(std::string d);
  static Expression list(std::vector<Expression> items);

  friend bool operator==(const Expression&, const Expression&) = default;
};

}  // namespace piconet::acl
