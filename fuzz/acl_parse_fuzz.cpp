// libFuzzer target for the SC00070 parser. Any input must either parse or
// throw ParseError (never crash, hang, leak or allocate what a byte-length
// prefix merely claims), and whatever parses must survive the canonical
// round trip: parse(encode(x)) == x, and encode is a fixed point. The
// ontology's canonical reader (the per-step hot path) must agree with the
// general path on whatever it takes (that it takes every step and state the
// writer writes is a unit test), and every content the ontology takes comes
// back from its writer as text that decodes to the same content.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "acl/codec.hpp"
#include "acl/ontology.hpp"

namespace {

using namespace piconet::acl;

// The canonical form may be a little longer than the input (a quoted string
// with \" becomes byte-length); parse it back without the size limit.
ParseLimits reparse_limits() {
  ParseLimits limits;
  limits.max_message_bytes = SIZE_MAX;
  return limits;
}

void check_message(std::string_view in) {
  Message m;
  try {
    m = parse_message(in);
  } catch (const ParseError&) {
    return;
  }
  const std::string wire = encode_message(m);  // EncodeError here would be a bug: let it crash
  const Message back = parse_message(wire, reparse_limits());
  if (!(back == m)) std::abort();
  if (encode_message(back) != wire) std::abort();
}

void check_expression(std::string_view in) {
  Expression e;
  try {
    e = parse_expression(in);
  } catch (const ParseError&) {
    return;
  }
  const std::string wire = encode_expression(e);
  const Expression back = parse_expression(wire, reparse_limits());
  if (!(back == e)) std::abort();
  if (encode_expression(back) != wire) std::abort();
}

void check_canonical(std::string_view in) {
  namespace ont = piconet::acl::ontology;
  const std::optional<ont::Received> fast = ont::decode_canonical(in);
  std::optional<ont::Received> general;
  try {
    general = ont::decode_message(parse_message(in));
  } catch (const ParseError&) {
  } catch (const ont::OntologyError&) {
  }
  if (general) {
    // Whatever the ontology takes (a handover, an agree with its succession,
    // ...) its writer writes back as text that reads to the same content:
    // encode -> decode -> encode is a fixed point.
    const std::string text = ont::encode_content(general->content);
    if (ont::encode_content(ont::decode_content(text)) != text) std::abort();
  }
  if (fast) {
    if (!general) std::abort();  // took what the general path refuses
    // Equal values have equal canonical text (doubles round-trip bit for bit).
    if (ont::encode(fast->envelope, fast->content) !=
        ont::encode(general->envelope, general->content)) {
      std::abort();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  check_message(in);
  check_expression(in);
  check_canonical(in);
  return 0;
}
