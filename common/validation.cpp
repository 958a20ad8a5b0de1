#include "common/validation.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace piconet {

std::string format_double(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

void require_greater(std::string_view name, double value, double bound) {
  if (!(value > bound)) {
    throw std::invalid_argument(std::string(name) + " = " + format_double(value) + ": must be > " +
                                format_double(bound));
  }
  if (std::isinf(value)) {
    throw std::invalid_argument(std::string(name) + " = " + format_double(value) +
                                ": must be finite");
  }
}

}  // namespace piconet
