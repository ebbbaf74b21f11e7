// The control period: validated once, and the one place ticks and seconds convert.

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/sim_time.hpp"

namespace omni {
namespace {

using ::testing::HasSubstr;

TEST(ControlPeriod, RefusesPeriodsThatAreNotFinitePositiveAndAtMostTheLimit) {
  for (double bad : {0.0, -0.001, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                     ControlPeriod::kMaxSeconds * 1.5}) {
    const Result<ControlPeriod> period = ControlPeriod::from_seconds(bad);
    ASSERT_FALSE(period.ok()) << bad;
    EXPECT_THAT(period.error().message, HasSubstr("control period"));
  }
  EXPECT_TRUE(ControlPeriod::from_seconds(ControlPeriod::kMaxSeconds).ok());
}

TEST(ControlPeriod, TicksAndSecondsConvertBothWaysWithNearestRounding) {
  const double seconds = 0.002;
  const ControlPeriod period = ControlPeriod::from_seconds(seconds).value();
  EXPECT_DOUBLE_EQ(period.seconds(), seconds);
  EXPECT_DOUBLE_EQ(period.time_at(1500), 1500 * seconds);
  // Every tick's start time maps back to that tick, even after accumulated rounding.
  double t = 0.0;
  for (std::uint64_t tick = 0; tick < 100000; ++tick, t += seconds) ASSERT_EQ(period.tick_at(t), tick) << t;
  EXPECT_EQ(period.tick_at(0.4 * seconds), 0u);
  EXPECT_EQ(period.tick_at(0.6 * seconds), 1u);
  EXPECT_EQ(period.tick_at(-1.0), 0u);
  EXPECT_EQ(period.tick_at(std::numeric_limits<double>::quiet_NaN()), 0u);
  EXPECT_EQ(period.ticks_in(121.0), static_cast<std::uint64_t>(std::llround(121.0 / seconds)));
}

TEST(ControlPeriod, StepsOfAcceptsOnlyWholeNumbersOfPhysicsSteps) {
  const double step_s = 0.001;
  const Result<int> two = ControlPeriod::from_seconds(2 * step_s).value().steps_of(step_s);
  ASSERT_TRUE(two.ok());
  EXPECT_EQ(two.value(), 2);
  const Result<int> half = ControlPeriod::from_seconds(1.5 * step_s).value().steps_of(step_s);
  ASSERT_FALSE(half.ok());
  EXPECT_THAT(half.error().message, HasSubstr("whole number of physics steps"));
  EXPECT_FALSE(ControlPeriod::from_seconds(0.5 * step_s).value().steps_of(step_s).ok());
}

}  // namespace
}  // namespace omni
