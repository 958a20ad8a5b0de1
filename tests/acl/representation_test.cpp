// Agreeing on the representation at join (acl/PROTOCOL.md section 12.1):
// the offer in a subscribe, the pick, the choice in an agree, and the string
// form whenever a side says nothing or names what is not known.
#include "acl/representation.hpp"

#include <gtest/gtest.h>

#include "acl/bit_efficient.hpp"
#include "acl/codec.hpp"

namespace piconet::acl {
namespace {

using R = Representation;

TEST(Representation, NamesAreThoseOfSc00067AndCaseInsensitive) {
  EXPECT_EQ(to_string(R::kString), "fipa.acl.rep.string.std");
  EXPECT_EQ(to_string(R::kBitEfficient), "fipa.acl.rep.bitefficient.std");
  EXPECT_EQ(representation_from_name("FIPA.ACL.REP.BITEFFICIENT.STD"), R::kBitEfficient);
  EXPECT_EQ(representation_from_name("fipa.acl.rep.xml.std"), std::nullopt);
  EXPECT_EQ(representation_from_option("bit-efficient"), R::kBitEfficient);
  EXPECT_EQ(representation_from_option("string"), R::kString);
  EXPECT_EQ(representation_from_option("xml"), std::nullopt);
  EXPECT_EQ(to_option(R::kBitEfficient), "bit-efficient");
}

TEST(Representation, TheOfferTravelsAsAUserParameterOfTheSubscribe) {
  Message subscribe = parse_message("(subscribe :content \"(join :robot f1 :version 1)\")");
  add_offer(subscribe, {R::kBitEfficient, R::kString});
  EXPECT_EQ(encode_message(subscribe),
            "(subscribe :content \"(join :robot f1 :version 1)\" :X-acl-representations "
            "(fipa.acl.rep.bitefficient.std fipa.acl.rep.string.std))");
  EXPECT_EQ(choose(parse_message(encode_message(subscribe))), R::kBitEfficient);
}

TEST(Representation, TheLeaderPicksTheFirstNameItImplements) {
  EXPECT_EQ(choose(parse_message("(subscribe)")), std::nullopt);  // no offer: say nothing
  EXPECT_EQ(
      choose(parse_message(
          "(subscribe :x-ACL-representations (fipa.acl.rep.xml.std \"fipa.acl.rep.string.std\" "
          "fipa.acl.rep.bitefficient.std))")),
      R::kString);
  EXPECT_EQ(choose(parse_message("(subscribe :X-acl-representations (fipa.acl.rep.xml.std "
                                 "fipa.acl.rep.bitefficient.std))")),
            R::kBitEfficient);
  EXPECT_EQ(
      choose(parse_message("(subscribe :X-acl-representations fipa.acl.rep.bitefficient.std)")),
      R::kBitEfficient);
  EXPECT_EQ(choose(parse_message("(subscribe :X-acl-representations (fipa.acl.rep.xml.std))")),
            R::kString);
  EXPECT_EQ(choose(parse_message("(subscribe :X-acl-representations 42)")), R::kString);
}

TEST(Representation, TheAgreeNamesTheChoiceAndSilenceMeansTheStringForm) {
  Message agree = parse_message("(agree)");
  EXPECT_EQ(chosen(agree), R::kString);
  add_choice(agree, R::kBitEfficient);
  EXPECT_EQ(encode_message(agree), "(agree :X-acl-representation fipa.acl.rep.bitefficient.std)");
  EXPECT_EQ(chosen(parse_message(encode_message(agree))), R::kBitEfficient);
  EXPECT_EQ(chosen(parse_message("(agree :X-acl-representation fipa.acl.rep.xml.std)")),
            R::kString);
  EXPECT_EQ(chosen(parse_message("(agree :X-acl-representation (a b))")), R::kString);
}

TEST(Representation, EncodeAsWritesTheRepresentation) {
  const Message m = parse_message("(inform :content \"x\")");
  EXPECT_EQ(encode_as(m, R::kString), "(inform :content \"x\")");
  EXPECT_EQ(encode_as(m, R::kBitEfficient), encode_bit_efficient(m));
  EXPECT_EQ(decode_any(encode_as(m, R::kBitEfficient)), m);
}

}  // namespace
}  // namespace piconet::acl
