#pragma once
// The sizes simulate() gives the messages of a run under a link model that
// counts bytes (common/link/link_schedule.hpp), in the bit-efficient
// representation (acl/PROTOCOL.md section 12.3): the examples of
// PROTOCOL.md section 4 encoded bit-efficiently, as
// link::nominal_message_size is for the string form. A step carrying n
// robot states is 154 + 139 n bytes, one more from n = 2 on (its content
// then needs a 2-byte length): 293 with one robot, 433 with two; a state 306
// bytes. tests/acl/bit_efficient_test.cpp holds them to the encoder.

#include <cstddef>

#include "common/link/link_schedule.hpp"

namespace piconet::acl {

std::size_t bit_efficient_message_size(link::MessageKind kind, std::size_t robots);

}  // namespace piconet::acl
