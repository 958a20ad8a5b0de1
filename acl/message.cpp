#include "acl/message.hpp"

#include <array>

#include "acl/text.hpp"

namespace piconet::acl {

namespace {

// Index = enum value; the names of SC00037, as written on the wire.
constexpr std::array<std::string_view, 22> kNames{
    "accept-proposal",  "agree",     "cancel",          "cfp",       "confirm",
    "disconfirm",       "failure",   "inform",          "inform-if", "inform-ref",
    "not-understood",   "propagate", "propose",         "proxy",     "query-if",
    "query-ref",        "refuse",    "reject-proposal", "request",   "request-when",
    "request-whenever", "subscribe",
};
static_assert(static_cast<std::size_t>(Performative::kSubscribe) + 1 == kNames.size());

using text::to_lower;

}  // namespace

std::string_view to_string(Performative p) { return kNames[static_cast<std::size_t>(p)]; }

std::optional<Performative> performative_from_string(std::string_view word) {
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    const std::string_view name = kNames[i];
    if (name.size() != word.size() || name[0] != to_lower(word[0])) continue;
    bool equal = true;
    for (std::size_t k = 1; k < name.size() && equal; ++k) equal = name[k] == to_lower(word[k]);
    if (equal) return static_cast<Performative>(i);
  }
  return std::nullopt;
}

}  // namespace piconet::acl
