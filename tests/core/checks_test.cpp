// The shared value checks every config struct uses.

#include <limits>

#include <gtest/gtest.h>

#include "core/checks.hpp"
#include "core/sim_time.hpp"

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

namespace omni {
namespace {

TEST(NumberText, AtMostSixSignificantDigitsAndNoTrailingZeros) {
  EXPECT_EQ(number_text(10.0), "10");
  EXPECT_EQ(number_text(0.5), "0.5");
  EXPECT_EQ(number_text(1e-5), "1e-05");
  EXPECT_EQ(number_text(1.0 / 3.0), "0.333333");
  EXPECT_EQ(number_text(-2.25), "-2.25");
  // As the messages use it: a control period of 150 ms, not "150.000000 ms".
  const Result<ControlPeriod> period = ControlPeriod::from_seconds(0.15);
  ASSERT_FALSE(period.ok());
  EXPECT_NE(period.error().message.find("control period 150 ms"), std::string::npos) << period.error().message;
}

}  // namespace
}  // namespace omni
