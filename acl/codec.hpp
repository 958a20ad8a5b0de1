#pragma once
// The FIPA SC00070 string codec: parse and encode one message.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

#include "acl/expression.hpp"
#include "acl/message.hpp"

namespace piconet::acl {

/// Limits that keep hostile input harmless.
struct ParseLimits {
  std::size_t max_message_bytes = 64 * 1024;
  std::size_t max_depth = 32;
};

/// A parse failure: what is wrong and at which byte offset of the input.
class ParseError : public std::runtime_error {
 public:
  ParseError(std::size_t offset, const std::string& what);
  std::size_t offset() const noexcept { return offset_; }

 private:
  std::size_t offset_;
};

/// A value that has no string representation (a word that is not a Word, a
/// number that is not a Number, ...); thrown by the encoders, names the value.
class EncodeError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Parses exactly one message; nothing but whitespace may follow it.
/// Throws ParseError.
Message parse_message(std::string_view text, const ParseLimits& limits = {});

/// Parses exactly one expression (used for :content in the SL spirit); nothing
/// but whitespace may follow it. Throws ParseError.
Expression parse_expression(std::string_view text, const ParseLimits& limits = {});

/// Canonical encoding: parse_message(encode_message(m)) == m. One line, single
/// spaces, lower-case keywords, parameters in SC00061 order then the user
/// parameters in order; strings quoted unless needs_byte_length_encoding() or
/// they arrived byte-length encoded. Throws EncodeError.
std::string encode_message(const Message& m);
void encode_message(const Message& m, std::string& out);  ///< appends to out

std::string encode_expression(const Expression& e);
void encode_expression(const Expression& e, std::string& out);  ///< appends to out

}  // namespace piconet::acl
