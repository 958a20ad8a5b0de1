#pragma once
// Shared by the tests of every validate(): the message a check throws.

#include <stdexcept>
#include <string>

namespace piconet::test {

/// The message of the std::invalid_argument that f() throws, or "valid".
template <typename F>
std::string error_message(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "valid";
}

/// error_message of value.validate().
template <typename T>
std::string validate_message(const T& value) {
  return error_message([&] { value.validate(); });
}

}  // namespace piconet::test
