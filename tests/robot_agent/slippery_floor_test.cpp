// Slippery floors (issue #13): the firmware is told the carpet's grip (μ 0.8) but meets a
// floor with less. It must find out from the wheels that slip, and keep within the grip
// it found, so a 1 m square driven at 1 m/s stays on its corners.

#include <cmath>
#include <cstdint>
#include <cstdio>

#include <gtest/gtest.h>

#include "field/world.hpp"
#include "server/harness/rig.hpp"
#include "server/runtime/scenario.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::agent {
namespace {

struct SquareOutcome {
  bool finished = false;
  double worst_corner_m = 0.0;
  double worst_late_slip_mps = 0.0;  ///< largest contact slip after the first second
};

// The field from x = patch_from_x on (all of it by default) at `scale` of the carpet's
// grip; the firmware is told only the carpet's.
SquareOutcome square_on(double scale, std::uint64_t seed, double patch_from_x = -10.0) {
  const field::RobotSpec robot;
  const server::RigRobot robots[] = {{robot, {0.0, 0.0, 0.0}, {}}};
  server::RigOptions options;
  options.seed = seed;
  server::AgentRig rig = server::make_agent_rig(robots, options).value();
  EXPECT_TRUE(rig.world.add_floor_patch({{patch_from_x, -10.0}, {10.0, 10.0}, scale}).ok());
  auto square = server::WaypointScenario::square(rig.world);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, *square, {}).value();
  SquareOutcome outcome;
  while (!square->finished() && rig.world.time_s() < 40.0) {
    loop.tick();
    const field::RobotState& s = rig.world.robot(0);
    if (rig.world.time_s() < 1.0) continue;  // where the firmware learns the floor
    for (int w = 0; w < s.wheel_count; ++w) {
      outcome.worst_late_slip_mps =
          std::max(outcome.worst_late_slip_mps, std::abs(s.wheels[static_cast<std::size_t>(w)].slip_mps));
    }
  }
  outcome.finished = square->finished();
  for (const auto& arrival : square->arrivals()) {
    std::printf("μ %.2f corner %d: %.1f mm (first within 20 mm at %.2f s)\n", robot.drive_friction * scale,
                arrival.leg + 1, arrival.position_error_m * 1000, arrival.arrived_s);
    outcome.worst_corner_m = std::max(outcome.worst_corner_m, arrival.position_error_m);
  }
  std::printf("worst corner %.1f mm, largest contact slip after 1 s %.3f m/s\n", outcome.worst_corner_m * 1000,
              outcome.worst_late_slip_mps);
  return outcome;
}

// The figure: within 30 mm on μ 0.4 (it was 221 mm: the wheels kept slipping, the
// slip handling kept cutting torque, and the robot overshot the corners).
TEST(SlipperyFloor, ASquareOnHalfTheCarpetsGripStaysWithinThirtyMillimetresOfItsCorners) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {  // the sensors' noise
    SCOPED_TRACE(seed);
    const SquareOutcome outcome = square_on(0.5, seed);
    ASSERT_TRUE(outcome.finished);
    EXPECT_LE(outcome.worst_corner_m, 0.030);
    EXPECT_LT(outcome.worst_late_slip_mps, 0.1) << "once the floor is known, the wheels keep within its grip";
  }
}

// The floor first met while braking: μ 0.4 from x = 0.8 m, where the robot brakes for the
// square's first corner (1, 0). Braking asks its force at once, so the slip there says
// little about the floor and is not learnt from; the slip handling holds the corner, and
// the floor is learnt when the robot next pulls away on it.
TEST(SlipperyFloor, AFloorFirstMetWhileBrakingKeepsTheSquareWithinThirtyMillimetres) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    SCOPED_TRACE(seed);
    const SquareOutcome outcome = square_on(0.5, seed, 0.8);
    ASSERT_TRUE(outcome.finished);
    EXPECT_LE(outcome.worst_corner_m, 0.030);
  }
}

}  // namespace
}  // namespace omni::agent
