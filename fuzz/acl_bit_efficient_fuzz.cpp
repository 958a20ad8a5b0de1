// libFuzzer target for the bit-efficient decoder (FIPA SC00069). Any input
// must either decode or throw ParseError (never crash, hang, leak or allocate
// what a length merely claims). Whatever decodes must survive both round
// trips: decode(encode(m)) == m with encode a fixed point, and the string
// form carries the same message (parse(encode_message(m)) == m). Inputs that
// parse in the string form are also sent through the bit-efficient codec, so
// the corpus of acl_parse_fuzz is a good seed for the cross check.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "acl/bit_efficient.hpp"
#include "acl/codec.hpp"

namespace {

using namespace piconet::acl;

// The other form may be longer than the input (a string quoted in one and
// byte-length in the other); read it back without the size limit.
ParseLimits unlimited() {
  ParseLimits limits;
  limits.max_message_bytes = SIZE_MAX;
  return limits;
}

/// The exponent letter travels as one code, read back as 'e' (PROTOCOL.md
/// section 12): the string form's 'E' is compared as 'e'.
void fold_exponent(Expression& e) {
  if (e.kind == Expression::Kind::kNumber) {
    for (char& c : e.text) {
      if (c == 'E') c = 'e';
    }
  }
  for (auto& item : e.items) fold_exponent(item);
}
void fold_exponent(AgentIdentifier& aid) {
  for (auto& [name, value] : aid.user_params) fold_exponent(value);
  for (auto& r : aid.resolvers) fold_exponent(r);
}
void fold_exponent(Message& m) {
  if (m.sender) fold_exponent(*m.sender);
  for (auto& a : m.receivers) fold_exponent(a);
  for (auto& a : m.reply_to) fold_exponent(a);
  for (auto* e : {&m.language, &m.encoding, &m.ontology, &m.protocol, &m.conversation_id,
                  &m.reply_with, &m.in_reply_to, &m.reply_by}) {
    if (*e) fold_exponent(**e);
  }
  for (auto& [name, value] : m.user_params) fold_exponent(value);
}

void check_bit_efficient(std::string_view in) {
  Message m;
  try {
    m = decode_bit_efficient(in);
  } catch (const ParseError&) {
    return;
  }
  const std::string wire = encode_bit_efficient(m);  // EncodeError would be a bug: crash
  const Message back = decode_bit_efficient(wire, unlimited());
  if (!(back == m)) std::abort();
  if (encode_bit_efficient(back) != wire) std::abort();
  // The string form holds every message the bit-efficient form does.
  if (!(parse_message(encode_message(m), unlimited()) == m)) std::abort();
}

void check_string(std::string_view in) {
  Message m;
  try {
    m = parse_message(in);
  } catch (const ParseError&) {
    return;
  }
  Message back = decode_bit_efficient(encode_bit_efficient(m), unlimited());
  fold_exponent(m);
  if (!(back == m)) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  check_bit_efficient(in);
  // The same bytes behind a bit-efficient header, so that mutations of the
  // body reach the decoder without having to find the header first.
  std::string with_header = "\xfa\x10";
  with_header.append(in);
  check_bit_efficient(with_header);
  check_string(in);
  return 0;
}
