#pragma once
// Which representation a conversation's messages travel in, and how the two
// sides agree on it at join (acl/PROTOCOL.md section 12.1): the follower
// offers the representations it reads in its subscribe
// (:X-acl-representations (NAME ...), most preferred first), the leader
// names the one it picked in its agree (:X-acl-representation NAME), and
// both send every later message in it. The string form is the default and
// the fallback: no offer, no choice, or a name not known means the string
// form. Names are those of FIPA SC00067.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "acl/message.hpp"

namespace piconet::acl {

enum class Representation {
  kString,        ///< fipa.acl.rep.string.std (SC00070)
  kBitEfficient,  ///< fipa.acl.rep.bitefficient.std (SC00069, without code tables)
};

inline constexpr std::string_view kOfferParameter = "X-acl-representations";
inline constexpr std::string_view kChoiceParameter = "X-acl-representation";

/// "fipa.acl.rep.string.std", "fipa.acl.rep.bitefficient.std".
std::string_view to_string(Representation r);
/// Case-insensitive; nullopt for a name not implemented here.
std::optional<Representation> representation_from_name(std::string_view name);
/// The command-line and scenario spelling: "string", "bit-efficient".
std::string_view to_option(Representation r);
std::optional<Representation> representation_from_option(std::string_view option);

/// `m` in representation `r`, appended to out. Throws EncodeError.
void encode_as(const Message& m, Representation r, std::string& out);
std::string encode_as(const Message& m, Representation r);

/// Adds the offer of `accepted` (most preferred first) to a subscribe.
void add_offer(Message& subscribe, const std::vector<Representation>& accepted);
/// The leader's pick for a subscribe: the first name of its offer that is
/// implemented here, the string form when none is; nullopt when it makes no
/// offer (an agree then says nothing about it).
std::optional<Representation> choose(const Message& subscribe);
/// Adds the choice to an agree.
void add_choice(Message& agree, Representation r);
/// The representation an agree names; the string form when it names none or
/// one not known.
Representation chosen(const Message& agree);

}  // namespace piconet::acl
