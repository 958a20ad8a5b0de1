#include "acl/representation.hpp"

#include "acl/bit_efficient.hpp"
#include "acl/codec.hpp"
#include "acl/text.hpp"

namespace piconet::acl {
namespace {

constexpr std::string_view kStringName = "fipa.acl.rep.string.std";
constexpr std::string_view kBitEfficientName = "fipa.acl.rep.bitefficient.std";

using text::iequals;

const Expression* user_parameter(const Message& m, std::string_view name) {
  for (const auto& [key, value] : m.user_params) {
    if (iequals(key, name)) return &value;
  }
  return nullptr;
}

/// A name as a word or a string.
std::optional<Representation> named(const Expression& e) {
  if (e.kind != Expression::Kind::kWord && e.kind != Expression::Kind::kString) return std::nullopt;
  return representation_from_name(e.text);
}

}  // namespace

std::string_view to_string(Representation r) {
  return r == Representation::kBitEfficient ? kBitEfficientName : kStringName;
}

std::optional<Representation> representation_from_name(std::string_view name) {
  if (iequals(name, kStringName)) return Representation::kString;
  if (iequals(name, kBitEfficientName)) return Representation::kBitEfficient;
  return std::nullopt;
}

std::string_view to_option(Representation r) {
  return r == Representation::kBitEfficient ? "bit-efficient" : "string";
}

std::optional<Representation> representation_from_option(std::string_view option) {
  if (option == "string") return Representation::kString;
  if (option == "bit-efficient") return Representation::kBitEfficient;
  return std::nullopt;
}

void encode_as(const Message& m, Representation r, std::string& out) {
  if (r == Representation::kBitEfficient) {
    encode_bit_efficient(m, out);
  } else {
    encode_message(m, out);
  }
}

std::string encode_as(const Message& m, Representation r) {
  std::string out;
  encode_as(m, r, out);
  return out;
}

void add_offer(Message& subscribe, const std::vector<Representation>& accepted) {
  std::vector<Expression> names;
  for (const Representation r : accepted)
    names.push_back(Expression::word(std::string(to_string(r))));
  subscribe.user_params.emplace_back(std::string(kOfferParameter),
                                     Expression::list(std::move(names)));
}

std::optional<Representation> choose(const Message& subscribe) {
  const Expression* offer = user_parameter(subscribe, kOfferParameter);
  if (!offer) return std::nullopt;
  if (offer->kind == Expression::Kind::kList) {
    for (const auto& item : offer->items) {
      if (auto r = named(item)) return r;
    }
  } else if (auto r = named(*offer)) {  // one name alone
    return r;
  }
  return Representation::kString;
}

void add_choice(Message& agree, Representation r) {
  agree.user_params.emplace_back(std::string(kChoiceParameter),
                                 Expression::word(std::string(to_string(r))));
}

Representation chosen(const Message& agree) {
  const Expression* choice = user_parameter(agree, kChoiceParameter);
  if (!choice) return Representation::kString;
  return named(*choice).value_or(Representation::kString);
}

}  // namespace piconet::acl
