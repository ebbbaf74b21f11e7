// The shared value checks every config struct uses.

#include <limits>

#include <gtest/gtest.h>

#include "core/checks.hpp"

namespace omni {
namespace {

TEST(Checks, PositiveAndNonNegativeNameTheOwnerTheValueAndTheRule) {
  EXPECT_TRUE(require_positive("motor spec", "gear_ratio", 3.3).ok());
  const Status zero = require_positive("motor spec", "gear_ratio", 0.0);
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.error().message, "motor spec: gear_ratio = 0, must be a finite number > 0");
  EXPECT_FALSE(require_positive("x", "y", std::numeric_limits<double>::infinity()).ok());
  EXPECT_TRUE(require_non_negative("ball spec", "restitution", 0.0).ok());
  const Status negative = require_non_negative("ball spec", "restitution", -0.5);
  ASSERT_FALSE(negative.ok());
  EXPECT_EQ(negative.error().message, "ball spec: restitution = -0.5, must be a finite number >= 0");
  EXPECT_FALSE(require_non_negative("x", "y", std::numeric_limits<double>::quiet_NaN()).ok());
}

}  // namespace
}  // namespace omni
