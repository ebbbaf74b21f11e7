// STYLE.md §12: after start-up, the control tick allocates nothing. This executable
// replaces the global operator new with a counting one and runs many ticks, through
// slip, failure and watchdog paths.

#include <string>

#include <gtest/gtest.h>

#include "field/robot_spec.hpp"
#include "robot_agent/agent_session.hpp"
#include "server/runtime/robot_description.hpp"
#include "tests/core/counting_operator_new.hpp"

namespace omni::agent {
namespace {

TEST(ControllerTick, AllocatesNothingAfterStartUp) {
  const proto::Welcome welcome = server::make_welcome(field::RobotSpec{}, 0.001);
  Controller controller = Controller::create(model_from_description(welcome.robot()).value(), 0.001).value();
  ControllerInput in;
  in.vy_mps = 1.0;
  in.omega_radps = 1.0;
  // Warm up one tick, then count.
  controller.tick(in);
  const long before = omni::testing::allocations.load();
  for (std::uint64_t t = 1; t < 5000; ++t) {
    in.tick = t;
    in.command_issued_tick = t < 3000 ? t : 3000;  // then the watchdog brakes
    for (int i = 0; i < 4; ++i) {
      // Wheel 1 spins away (slip), wheel 3 draws no current (a dead motor).
      in.encoder_counts[static_cast<std::size_t>(i)] = static_cast<std::int64_t>(t) * (i == 0 ? 40 : 9);
      in.motor_current_a[static_cast<std::size_t>(i)] = i == 2 ? 0.0 : 1.0;
    }
    in.gyro_radps = 0.5;
    in.applied_output_tick_plus_one = t;  // the previous tick's output drove the motors
    controller.tick(in);
  }
  EXPECT_EQ(omni::testing::allocations.load() - before, 0);
  EXPECT_TRUE(controller.failed().any() || controller.slipping_wheel() >= 0);  // the paths ran
}

TEST(ControllerTick, TheCounterReallyCountsAllocations) {
  const long before = omni::testing::allocations.load();
  std::string text(200, 'x');  // too long for the small-string buffer
  asm volatile("" : : "r"(text.data()) : "memory");
  EXPECT_EQ(omni::testing::allocations.load() - before, 1);
}

}  // namespace
}  // namespace omni::agent
