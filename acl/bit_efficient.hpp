#pragma once
// The FIPA-ACL bit-efficient representation (FIPA SC00069) of a Message,
// beside the string codec of acl/codec.hpp: the same Message, the same
// limits (ParseLimits), the same errors (ParseError with the byte offset and
// the rule, EncodeError naming the value). acl/PROTOCOL.md section 12 states
// the encoding byte by byte, what of SC00069 is implemented and what not,
// and gives test vectors.
//
//   Message    = 0xFA Version MessageType MessageParameter* 0x01
//   Version    = 0x10                               (1.0)
//   MessageType = 0x01 .. 0x16 (the 22 of SC00037)  | 0x00 BinWord
//   MessageParameter = 0x02 AgentIdentifier         :sender
//              | 0x03 AgentIdentifier* 0x01          :receiver
//              | 0x04 BinString                      :content
//              | 0x05 BinExpression                  :reply-with
//              | 0x06 BinDateTimeToken               :reply-by
//              | 0x07 BinExpression                  :in-reply-to
//              | 0x08 AgentIdentifier* 0x01          :reply-to
//              | 0x09 .. 0x0B BinExpression          :language :encoding :ontology
//              | 0x0C BinWord                        :protocol
//              | 0x0D BinExpression                  :conversation-id
//              | 0x00 BinWord BinExpression          :X-... (name without the colon)
//   AgentIdentifier = 0x02 BinWord [0x02 Url* 0x01] [0x03 AgentIdentifier* 0x01]
//                     (0x04 BinWord BinExpression)* 0x01
//   BinWord    = 0x10 bytes 0x00
//   BinString  = 0x14 String 0x00 | 0x16 len8 bytes | 0x17 len16 bytes | 0x19 len32 bytes
//   BinNumber  = 0x12 Digits                         (two digit codes a byte, 0 ends)
//   BinExpression = BinWord | BinString | BinNumber | ExprStart BinExpression* ExprEnd
//                 | 0xFF BinString
//
// Only the mode without code tables (message id 0xFA) is implemented: the
// index forms and ids 0xFB/0xFC are refused with the reason.

#include <string>
#include <string_view>

#include "acl/codec.hpp"
#include "acl/message.hpp"

namespace piconet::acl {

inline constexpr unsigned char kBitEfficientId = 0xFA;       ///< no code tables
inline constexpr unsigned char kBitEfficientVersion = 0x10;  ///< SC00069 version 1.0

/// True when `body` starts with a bit-efficient message id (0xFA, 0xFB or
/// 0xFC). A string-form message starts with '(' or whitespace, so one byte
/// tells the two apart.
bool is_bit_efficient(std::string_view body);

/// The bit-efficient bytes of `m`: decode_bit_efficient(encode_bit_efficient(m))
/// == m. Parameters in the order of encode_message; strings as
/// length-prefixed byte sequences; a list whose first item is a word opens
/// with 0x70. Throws EncodeError for what encode_message refuses too.
std::string encode_bit_efficient(const Message& m);
void encode_bit_efficient(const Message& m, std::string& out);  ///< appends to out

/// Decodes exactly one message: nothing may follow its end byte. Throws
/// ParseError with the byte offset and the rule broken. Sizes are checked
/// against the bytes present before anything is allocated.
Message decode_bit_efficient(std::string_view bytes, const ParseLimits& limits = {});

/// A frame body in either representation: decode_bit_efficient when
/// is_bit_efficient(body), parse_message otherwise.
Message decode_any(std::string_view body, const ParseLimits& limits = {});

}  // namespace piconet::acl
