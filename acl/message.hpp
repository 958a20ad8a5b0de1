#pragma once
// A FIPA-ACL message (SC00061) and its agent identifiers.

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "acl/expression.hpp"

namespace piconet::acl {

/// The 22 communicative acts of FIPA SC00037.
enum class Performative {
  kAcceptProposal,
  kAgree,
  kCancel,
  kCallForProposal,
  kConfirm,
  kDisconfirm,
  kFailure,
  kInform,
  kInformIf,
  kInformRef,
  kNotUnderstood,
  kPropagate,
  kPropose,
  kProxy,
  kQueryIf,
  kQueryRef,
  kRefuse,
  kRejectProposal,
  kRequest,
  kRequestWhen,
  kRequestWhenever,
  kSubscribe,
};

/// Lower-case name as written on the wire ("accept-proposal", "cfp", ...).
std::string_view to_string(Performative p);
/// Case-insensitive lookup; nullopt when the word is not one of the 22.
std::optional<Performative> performative_from_string(std::string_view word);

/// A user-defined parameter, ":X-name value" (name kept as written, without the colon).
using UserParameter = std::pair<std::string, Expression>;

/// An agent identifier (SC00023 / SC00070): (agent-identifier :name w ...).
struct AgentIdentifier {
  std::string name;                        ///< a Word
  std::vector<std::string> addresses;      ///< :addresses (sequence URL...)
  std::vector<AgentIdentifier> resolvers;  ///< :resolvers (sequence AID...)
  std::vector<UserParameter> user_params;  ///< :X-... parameters, in order
  friend bool operator==(const AgentIdentifier&, const AgentIdentifier&) = default;
};

/// A message. Optional parameters are absent when nullopt/empty.
struct Message {
  Performative performative = Performative::kInform;
  std::optional<AgentIdentifier> sender;
  std::vector<AgentIdentifier> receivers;  ///< :receiver (set ...)
  std::vector<AgentIdentifier> reply_to;   ///< :reply-to (set ...)
  std::optional<std::string> content;      ///< :content, decoded bytes
  std::optional<Expression> language;
  std::optional<Expression> encoding;
  std::optional<Expression> ontology;
  std::optional<Expression> protocol;
  std::optional<Expression> conversation_id;
  std::optional<Expression> reply_with;
  std::optional<Expression> in_reply_to;
  std::optional<Expression> reply_by;      ///< a DateTime token
  std::vector<UserParameter> user_params;  ///< :X-... parameters, in order
  friend bool operator==(const Message&, const Message&) = default;
};

}  // namespace piconet::acl
