#include "acl/message_size.hpp"

namespace piconet::acl {

std::size_t bit_efficient_message_size(link::MessageKind kind, std::size_t robots) {
  if (kind == link::MessageKind::kState) return 306;
  // 281 + 139 n in the string form, less the 127 bytes the envelope saves
  // with a content of at most 255 bytes (1-byte length), 126 with more.
  return 154 + 139 * robots + (robots >= 2 ? 1 : 0);
}

}  // namespace piconet::acl
