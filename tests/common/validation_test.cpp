#include "common/validation.hpp"
#include "validation_test_support.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <string>

namespace piconet {
namespace {

std::string bound_message(std::string_view name, double value, double bound) {
  return piconet::test::error_message([&] { require_greater(name, value, bound); });
}

TEST(RequireGreater, AcceptsValuesAboveTheBound) {
  EXPECT_NO_THROW(require_positive("k", 1e-300));
  EXPECT_NO_THROW(require_greater("c_3", -0.999, -1.0));
}

TEST(RequireGreater, NamesFieldValueAndRule) {
  EXPECT_EQ(bound_message("k_p1", -1.0, 0.0), "k_p1 = -1: must be > 0");
  EXPECT_EQ(bound_message("zeta", 0.0, 0.0), "zeta = 0: must be > 0");
  EXPECT_EQ(bound_message("c_3", -1.5, -1.0), "c_3 = -1.5: must be > -1");
  EXPECT_EQ(bound_message("b", 0.1 - 0.3, 0.0), "b = -0.19999999999999998: must be > 0");
}

TEST(RequireGreater, RejectsNanAndInfinity) {
  EXPECT_EQ(bound_message("k", std::numeric_limits<double>::quiet_NaN(), 0.0),
            "k = nan: must be > 0");
  EXPECT_EQ(bound_message("k", std::numeric_limits<double>::infinity(), 0.0),
            "k = inf: must be finite");
  EXPECT_EQ(bound_message("k", -std::numeric_limits<double>::infinity(), 0.0),
            "k = -inf: must be > 0");
}

}  // namespace
}  // namespace piconet
