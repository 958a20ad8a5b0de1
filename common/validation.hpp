#pragma once
// Checks of gain fields, shared by every validate() of the control laws.

#include <string>
#include <string_view>

namespace piconet {

/// Shortest round-trip text of a double ("-1", "0.5", "nan", "inf").
std::string format_double(double value);

/// Throws std::invalid_argument("<name> = <value>: must be > <bound>") unless
/// value > bound, and "<name> = <value>: must be finite" for +-inf. NaN fails
/// the comparison and gets the "must be >" message. The scenario reader
/// prefixes the JSON path of the struct to the message.
void require_greater(std::string_view name, double value, double bound);

/// require_greater(name, value, 0).
inline void require_positive(std::string_view name, double value) {
  require_greater(name, value, 0.0);
}

}  // namespace piconet
