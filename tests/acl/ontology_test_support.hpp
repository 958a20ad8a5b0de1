// What the ontology's tests share: a double's bits, and the check of a
// content's decoding error.
#pragma once

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <string>
#include <string_view>

#include "acl/ontology.hpp"

namespace piconet::test {

inline std::uint64_t bits(double d) { return std::bit_cast<std::uint64_t>(d); }

/// Decoding `text` as a content fails with OntologyError (kind content) whose
/// message is `message` and begins with its path.
inline void expect_content_error(std::string_view text, const std::string& message) {
  try {
    (void)acl::ontology::decode_content(text);
    ADD_FAILURE() << "decoded " << text;
  } catch (const acl::ontology::OntologyError& e) {
    EXPECT_EQ(e.kind(), acl::ontology::OntologyError::Kind::kContent);
    EXPECT_EQ(std::string(e.what()), message) << text;
    EXPECT_EQ(std::string(e.what()).substr(0, e.path().size() + 2), e.path() + ": ");
  }
}

}  // namespace piconet::test
