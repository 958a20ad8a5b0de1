// parse_* / encode_*: the SC00070 grammar, its errors with byte offsets, and
// the limits that keep hostile input harmless.
#include "acl/codec.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cctype>
#include <string>
#include <vector>

namespace piconet::acl {
namespace {

using ::testing::HasSubstr;

/// Runs f, expects a ParseError at `offset` whose message holds `text`.
template <typename F>
void expect_parse_error(F&& f, std::size_t offset, const std::string& text) {
  try {
    f();
    ADD_FAILURE() << "no ParseError; expected offset " << offset << ": " << text;
  } catch (const ParseError& e) {
    EXPECT_EQ(e.offset(), offset) << e.what();
    EXPECT_THAT(e.what(), HasSubstr(text));
    EXPECT_THAT(e.what(), HasSubstr("offset " + std::to_string(offset) + ": "));
  }
}

void expect_expression_error(std::string_view text, std::size_t offset, const std::string& what,
                             const ParseLimits& limits = {}) {
  SCOPED_TRACE(std::string(text));
  expect_parse_error([&] { parse_expression(text, limits); }, offset, what);
}

void expect_message_error(std::string_view text, std::size_t offset, const std::string& what,
                          const ParseLimits& limits = {}) {
  SCOPED_TRACE(std::string(text));
  expect_parse_error([&] { parse_message(text, limits); }, offset, what);
}

// ------------------------------------------------------------- expressions

TEST(ParseExpression, AtomsKeepTheirTextAndCase) {
  EXPECT_EQ(parse_expression("Leader"), Expression::word("Leader"));
  EXPECT_EQ(parse_expression("  -1.5e-3 "), Expression::number("-1.5e-3"));
  EXPECT_EQ(parse_expression(".5"), Expression::number(".5"));
  EXPECT_EQ(parse_expression("+007"), Expression::number("+007"));
  EXPECT_EQ(parse_expression("20261212T183000000Z"), Expression::date_time("20261212T183000000Z"));
  EXPECT_EQ(parse_expression("+x"), Expression::word("+x"));
}

TEST(ParseExpression, NestedListsKeepOrder) {
  const Expression e = parse_expression("(step :k 12 :robots ((robot :name leader) ()))");
  const Expression expected = Expression::list({
      Expression::word("step"),
      Expression::word(":k"),
      Expression::number("12"),
      Expression::word(":robots"),
      Expression::list({Expression::list({Expression::word("robot"), Expression::word(":name"),
                                          Expression::word("leader")}),
                        Expression::list({})}),
  });
  EXPECT_EQ(e, expected);
}

TEST(ParseExpression, TokensNeedNoSpaceAroundParenthesesOrStrings) {
  const Expression e = parse_expression("(a(b)\"c\"#1\"d)");
  EXPECT_EQ(e, Expression::list({Expression::word("a"), Expression::list({Expression::word("b")}),
                                 Expression::string("c"), Expression::string("d")}));
}

TEST(ParseExpression, QuotedStringHasOnlyTheQuoteEscape) {
  EXPECT_EQ(parse_expression(R"("say \"hi\"")").text, "say \"hi\"");
  // Any other backslash is itself: \n stays two bytes.
  EXPECT_EQ(parse_expression(R"("a\nb\\c")").text, R"(a\nb\\c)");
  EXPECT_EQ(parse_expression("\"tab\there\nnewline\"").text, "tab\there\nnewline");
  EXPECT_EQ(parse_expression("\"\"").text, "");
  EXPECT_FALSE(parse_expression("\"x\"").byte_length_encoded);
}

TEST(ParseExpression, ByteLengthStringCountsBytesNotCharacters) {
  const std::string body("caf\xc3\xa9\0\")", 8);
  const Expression e = parse_expression("#8\"" + body);
  EXPECT_EQ(e.kind, Expression::Kind::kString);
  EXPECT_EQ(e.text, body);
  EXPECT_TRUE(e.byte_length_encoded);
  EXPECT_EQ(parse_expression("#0\"").text, "");
  EXPECT_EQ(parse_expression("(#3\"a b x)"),
            Expression::list({Expression::string("a b"), Expression::word("x")}));
}

TEST(ParseExpression, ErrorsNameTheOffsetAndTheRule) {
  expect_expression_error("", 0, "expected an expression, found end of input");
  expect_expression_error("   )", 3, "expected an expression, found ')'");
  expect_expression_error("(a (b c)", 8, "end of input inside the list opened at offset 0");
  expect_expression_error("a b", 2, "unexpected 'b' after the expression");
  expect_expression_error("(a) (b)", 4, "after the expression");
  expect_expression_error("\"abc", 0, "unterminated string");
  expect_expression_error("\"ab\\\"", 0, "unterminated string");
  expect_expression_error("(x 12ab)", 3,
                          "'12ab' is not a number or DateTime, and a word may "
                          "not start with a digit");
  expect_expression_error("-x", 0, "a word may not start with '-'");
  expect_expression_error("(@home)", 1, "a word may not start with '@'");
  expect_expression_error("#abc", 0, "a word may not start with '#'");
  expect_expression_error("#12abc", 3, "expected '\"' after the length");
  expect_expression_error("0x1F", 0, "not a number");
}

TEST(ParseExpression, ByteLengthLongerThanTheInputIsRefusedBeforeAllocating) {
  expect_expression_error("(a #10\"abc)", 3, "claims 10 bytes but only 4 follow");
  // A length that would not even fit in size_t: refused, never allocated.
  expect_expression_error("#99999999999999999999999999\"x", 0, "claims 9999");
  expect_expression_error("#4294967296\"", 0, "but only 0 follow");
}

TEST(ParseExpression, NulAndControlBytesOutsideByteLengthStrings) {
  expect_expression_error(std::string("(a\0b)", 5), 2, "NUL byte outside a byte-length string");
  expect_expression_error(std::string("\"a\0b\"", 5), 2, "NUL byte in a quoted string");
  expect_expression_error("(a \x01)", 3, "unexpected control byte '\\x01'");
  expect_expression_error(std::string("x \0", 3), 2, "NUL byte");
}

TEST(ParseExpression, InvalidUtf8InWords) {
  expect_expression_error("(ok caf\xc3)", 7, "invalid UTF-8 in word");
  expect_expression_error("ab\xff", 2, "invalid UTF-8");
  // Strings are bytes: no UTF-8 rule applies to them.
  EXPECT_EQ(parse_expression("\"\xff\"").text, "\xff");
}

TEST(ParseExpression, DepthLimit) {
  ParseLimits limits;
  limits.max_depth = 3;
  EXPECT_NO_THROW(parse_expression("(((x)))", limits));
  expect_expression_error("((((x))))", 3, "nesting deeper than the limit of 3", limits);
  // The default limit stops a deep bomb long before the stack could suffer.
  expect_expression_error(std::string(10000, '('), 32, "nesting deeper than the limit of 32");
}

TEST(ParseExpression, SizeLimit) {
  ParseLimits limits;
  limits.max_message_bytes = 8;
  EXPECT_NO_THROW(parse_expression("(a b c)", limits));
  expect_expression_error("(a b c d e)", 8, "input of 11 bytes is over the limit of 8 bytes",
                          limits);
}

TEST(EncodeExpression, CanonicalForm) {
  const Expression e = Expression::list(
      {Expression::word("step"), Expression::word(":t"), Expression::number("0.120"),
       Expression::string("plain text"), Expression::string("say \"hi\""),
       Expression::date_time("20261212T183000000Z"), Expression::list({})});
  EXPECT_EQ(encode_expression(e),
            "(step :t 0.120 \"plain text\" #8\"say \"hi\" 20261212T183000000Z ())");
  std::string out = "prefix ";
  encode_expression(Expression::word("x"), out);
  EXPECT_EQ(out, "prefix x");
}

TEST(EncodeExpression, ByteLengthWhenTheStringNeedsItOrArrivedSo) {
  EXPECT_EQ(encode_expression(Expression::string("a\\b")), "#3\"a\\b");
  EXPECT_EQ(encode_expression(Expression::string("\xc3\xa9")), "#2\"\xc3\xa9");
  EXPECT_EQ(encode_expression(Expression::string(std::string("\0", 1))), std::string("#1\"\0", 4));
  Expression counted = Expression::string("abc");
  counted.byte_length_encoded = true;
  EXPECT_EQ(encode_expression(counted), "#3\"abc");
}

TEST(EncodeExpression, RefusesValuesWithoutARepresentation) {
  EXPECT_THROW(encode_expression(Expression::word("1abc")), EncodeError);
  EXPECT_THROW(encode_expression(Expression::word("a b")), EncodeError);
  EXPECT_THROW(encode_expression(Expression::word("+5")), EncodeError);  // would read as number
  EXPECT_THROW(encode_expression(Expression::word("")), EncodeError);
  EXPECT_THROW(encode_expression(Expression::number("0x10")), EncodeError);
  EXPECT_THROW(encode_expression(Expression::date_time("2026-12-12")), EncodeError);
  try {
    encode_expression(Expression::list({Expression::word("ok"), Expression::word("@x")}));
    ADD_FAILURE() << "no EncodeError";
  } catch (const EncodeError& e) {
    EXPECT_THAT(e.what(), HasSubstr("word = '@x': not a Word"));
  }
}

TEST(ExpressionRoundTrip, ParseOfEncodeIsIdentity) {
  for (const char* text : {"(step :k 12 :t 0.12 :robots ((robot :name leader :x 1.25 :y -0.5)))",
                           "-0.0", "(a \"b c\" #3\"\"\\\" 20261212T183000000 (()))", "word"}) {
    const Expression e = parse_expression(text);
    EXPECT_EQ(parse_expression(encode_expression(e)), e) << text;
  }
}

// ---------------------------------------------------------------- messages

constexpr const char* kInform =
    "(inform :sender (agent-identifier :name leader@piconet :addresses (sequence "
    "tcp://127.0.0.1:7000)) :receiver (set (agent-identifier :name f1) (agent-identifier :name "
    "f2)) :content \"(step :k 12)\" :language fipa-sl :ontology piconet-formation :protocol "
    "fipa-subscribe :conversation-id run-7 :reply-with step-12)";

TEST(ParseMessage, AllStandardParameters) {
  const Message m = parse_message(
      "(query-ref :sender (agent-identifier :name a) :receiver (set (agent-identifier :name b)) "
      ":reply-to (set (agent-identifier :name c) (agent-identifier :name d)) :content \"x\" "
      ":language fipa-sl :encoding utf-8 :ontology (onto 1) :protocol fipa-query "
      ":conversation-id #3\"c 1 :reply-with r1 :in-reply-to 42 :reply-by 20261212T183000000Z "
      ":X-hops 3 :x-Trace \"t\")");
  EXPECT_EQ(m.performative, Performative::kQueryRef);
  ASSERT_TRUE(m.sender.has_value());
  EXPECT_EQ(m.sender->name, "a");
  ASSERT_EQ(m.receivers.size(), 1u);
  EXPECT_EQ(m.receivers[0].name, "b");
  ASSERT_EQ(m.reply_to.size(), 2u);
  EXPECT_EQ(m.reply_to[1].name, "d");
  EXPECT_EQ(m.content, "x");
  EXPECT_EQ(m.language, Expression::word("fipa-sl"));
  EXPECT_EQ(m.encoding, Expression::word("utf-8"));
  EXPECT_EQ(m.ontology, Expression::list({Expression::word("onto"), Expression::number("1")}));
  EXPECT_EQ(m.protocol, Expression::word("fipa-query"));
  EXPECT_EQ(m.conversation_id, Expression::string("c 1"));
  EXPECT_EQ(m.reply_with, Expression::word("r1"));
  EXPECT_EQ(m.in_reply_to, Expression::number("42"));
  EXPECT_EQ(m.reply_by, Expression::date_time("20261212T183000000Z"));
  ASSERT_EQ(m.user_params.size(), 2u);
  EXPECT_EQ(m.user_params[0], (UserParameter{"X-hops", Expression::number("3")}));
  EXPECT_EQ(m.user_params[1], (UserParameter{"x-Trace", Expression::string("t")}));
}

TEST(ParseMessage, AllTwentyTwoPerformativesCaseInsensitive) {
  const char* names[] = {"accept-proposal",  "agree",           "cancel",         "cfp",
                         "confirm",          "disconfirm",      "failure",        "inform",
                         "inform-if",        "inform-ref",      "not-understood", "propagate",
                         "propose",          "proxy",           "query-if",       "query-ref",
                         "refuse",           "reject-proposal", "request",        "request-when",
                         "request-whenever", "subscribe"};
  int index = 0;
  for (const char* name : names) {
    std::string upper(name);
    for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    const auto expected = static_cast<Performative>(index++);
    EXPECT_EQ(parse_message(std::string("(") + name + ")").performative, expected) << name;
    EXPECT_EQ(parse_message("( " + upper + " )").performative, expected) << upper;
    EXPECT_EQ(to_string(expected), name);
  }
  EXPECT_EQ(index, 22);
  EXPECT_FALSE(performative_from_string("inform-all").has_value());
}

TEST(ParseMessage, KeywordsAreCaseInsensitiveWordsAndStringsKeepCase) {
  const Message m = parse_message(
      "(INFORM :Sender (AGENT-IDENTIFIER :NAME Leader :Addresses (Sequence Tcp://H:1)) "
      ":RECEIVER (SET (Agent-Identifier :name F1)) :CONTENT \"MiXed\" :Language FIPA-SL)");
  EXPECT_EQ(m.sender->name, "Leader");
  EXPECT_EQ(m.sender->addresses, std::vector<std::string>{"Tcp://H:1"});
  EXPECT_EQ(m.receivers[0].name, "F1");
  EXPECT_EQ(m.content, "MiXed");
  EXPECT_EQ(m.language, Expression::word("FIPA-SL"));
}

TEST(ParseMessage, AgentIdentifierWithResolversAndUserParameters) {
  const Message m = parse_message(
      "(inform :sender (agent-identifier :name a@p :addresses (sequence tcp://h:1 \"bt://x y\") "
      ":resolvers (sequence (agent-identifier :name ams@p :addresses (sequence tcp://h:2))) "
      ":X-role leader))");
  const AgentIdentifier& a = *m.sender;
  EXPECT_EQ(a.addresses, (std::vector<std::string>{"tcp://h:1", "bt://x y"}));
  ASSERT_EQ(a.resolvers.size(), 1u);
  EXPECT_EQ(a.resolvers[0].name, "ams@p");
  EXPECT_EQ(a.resolvers[0].addresses, std::vector<std::string>{"tcp://h:2"});
  ASSERT_EQ(a.user_params.size(), 1u);
  EXPECT_EQ(a.user_params[0], (UserParameter{"X-role", Expression::word("leader")}));
}

TEST(ParseMessage, ContentMayBeByteLength) {
  const std::string body("a\0\"\\)", 5);
  const Message m = parse_message("(inform :content #5\"" + body + " :language x)");
  EXPECT_EQ(m.content, std::string("a\0\"\\)", 5));
  EXPECT_EQ(m.language, Expression::word("x"));
}

TEST(ParseMessage, Errors) {
  expect_message_error("", 0, "expected '(' to start a message, found end of input");
  expect_message_error("inform", 0, "expected '(' to start a message, found 'inform'");
  expect_message_error("()", 1, "expected a performative after '(', found ')'");
  expect_message_error("(tell)", 1, "unknown performative 'tell'");
  expect_message_error("(inform :sender", 15, "expected '(' after :sender, found end of input");
  expect_message_error("(inform :receiver (agent-identifier :name x))", 19,
                       "expected 'set' after '(' of :receiver, found 'agent-identifier'");
  expect_message_error("(inform :receiver x)", 18, "expected '(' after :receiver, found 'x)'");
  expect_message_error("(inform :receiver (sequence))", 19,
                       "expected 'set' after '(' of :receiver, found 'sequence'");
  expect_message_error("(inform :reply-to (set x))", 23,
                       "expected '(' after :reply-to, found 'x))'");
  expect_message_error("(inform :sender (aid :name x))", 17,
                       "expected 'agent-identifier' after '(' of :sender, found 'aid'");
  expect_message_error("(inform :sender (agent-identifier))", 16, "agent-identifier without :name");
  expect_message_error("(inform :sender (agent-identifier :name 7up))", 40,
                       "a word may not start with a digit");
  expect_message_error("(inform :sender (agent-identifier :name \"x\"))", 40,
                       "expected a word after :name, found '\"x\"))'");
  expect_message_error("(inform :sender (agent-identifier :name a :name b))", 42,
                       ":name given twice");
  expect_message_error("(inform :sender (agent-identifier :name a :port 1))", 42,
                       "unknown agent-identifier parameter ':port'");
  expect_message_error("(inform :sender (agent-identifier :name a :addresses (set u)))", 54,
                       "expected 'sequence' after '(' of :addresses");
  expect_message_error("(inform :content x)", 17, "expected a string after :content, found 'x)'");
  expect_message_error("(inform :content (a b))", 17, "expected a string after :content");
  expect_message_error("(inform :content \"a\" :content \"b\")", 21,
                       "parameter ':content' given twice");
  expect_message_error("(inform :X-a 1 :x-A 2)", 15, "parameter ':x-A' given twice");
  expect_message_error("(inform :sender (agent-identifier :name a :X-p 1 :X-q 2 :x-P 3))", 56,
                       "parameter ':x-P' given twice");
  // The same name in two lists (message and agent-identifier) is no duplicate.
  EXPECT_NO_THROW(parse_message("(inform :sender (agent-identifier :name a :X-p 1) :X-p 2)"));
  expect_message_error("(inform :color red)", 8,
                       "unknown message parameter ':color' (user-defined parameters start with "
                       ":X-)");
  expect_message_error("(inform :X- 1)", 8, "unknown message parameter ':X-'");
  expect_message_error("(inform sender x)", 8,
                       "expected a parameter name (':...') or ')' in the message, found 'sender");
  expect_message_error("(inform :reply-by tomorrow)", 18,
                       "expected a DateTime (YYYYMMDDThhmmssmmm) after :reply-by, found "
                       "'tomorrow)'");
  expect_message_error("(inform :protocol (a))", 18, "expected a word after :protocol");
  expect_message_error("(inform :language)", 17, "expected an expression, found ')'");
  expect_message_error("(inform :content \"x\"", 20,
                       "end of input inside the message opened at offset 0");
  expect_message_error("(inform) (inform)", 9, "unexpected '(inform)' after the message");
  expect_message_error("(inform) x", 9, "after the message (exactly one is allowed)");
  expect_message_error(std::string("(inform)\0", 9), 8, "NUL byte outside a byte-length string");
  expect_message_error("(inform :content #100\"short)", 17,
                       "byte-length string claims 100 bytes but only 6 follow");
}

TEST(ParseMessage, OnlyWhitespaceAroundTheMessage) {
  EXPECT_NO_THROW(parse_message(" \t\r\n(inform)\n\r\n \f\v"));
}

TEST(ParseMessage, Limits) {
  ParseLimits limits;
  limits.max_depth = 2;
  EXPECT_NO_THROW(parse_message("(inform :language (x))", limits));
  // The message counts as one level: a receiver's agent-identifier is level 3.
  expect_message_error("(inform :receiver (set (agent-identifier :name a)))", 23,
                       "nesting deeper than the limit of 2", limits);
  limits = ParseLimits{};
  limits.max_message_bytes = 16;
  expect_message_error("(inform :content \"0123456789\")", 16, "over the limit of 16 bytes",
                       limits);
}

TEST(EncodeMessage, CanonicalForm) {
  Message m = parse_message(
      "( INFORM :X-z 1 :reply-with r :content \"say \\\"hi\\\"\" :RECEIVER (set "
      "(agent-identifier :name f1 :addresses (sequence)) ) :sender (agent-identifier :name l) )");
  EXPECT_EQ(encode_message(m),
            "(inform :sender (agent-identifier :name l) :receiver (set (agent-identifier :name "
            "f1)) :content #8\"say \"hi\" :reply-with r :X-z 1)");
  EXPECT_EQ(encode_message(parse_message(kInform)), kInform);
}

TEST(EncodeMessage, RefusesValuesWithoutARepresentation) {
  Message m;
  m.sender = AgentIdentifier{};
  EXPECT_THROW(encode_message(m), EncodeError);  // empty :name
  m.sender->name = "ok";
  m.protocol = Expression::string("fipa request");
  EXPECT_THROW(encode_message(m), EncodeError);  // :protocol must be a word
  m.protocol.reset();
  m.reply_by = Expression::word("soon");
  EXPECT_THROW(encode_message(m), EncodeError);
  m.reply_by.reset();
  m.user_params = {{"color", Expression::word("red")}};
  EXPECT_THROW(encode_message(m), EncodeError);  // not X-...
  m.user_params = {{"X-a", Expression::word("1")}, {"x-A", Expression::word("2")}};
  EXPECT_THROW(encode_message(m), EncodeError);  // twice
  m.user_params = {{"X-a", Expression::word("1")},
                   {"X-b", Expression::word("2")},
                   {"X-c", Expression::word("3")},
                   {"X-B", Expression::word("4")}};
  EXPECT_THROW(encode_message(m), EncodeError);  // twice, not next to each other
  m.user_params.clear();
  EXPECT_EQ(encode_message(m), "(inform :sender (agent-identifier :name ok))");
}

}  // namespace
}  // namespace piconet::acl
