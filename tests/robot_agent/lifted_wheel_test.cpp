// A lifted wheel (issue #13): the wheel loses its load and spins free; the firmware must
// name it, drive on the others, and not take its slips for a slippery floor. A lifted
// wheel slips again each time §10 gives its torque back; read as the floor, those slips
// once cut a 5-wheel robot's grip to a fifth and sent it 0.7 m past a corner.

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "field/world.hpp"
#include "kinematics/static_loads.hpp"
#include "server/harness/rig.hpp"

namespace omni::agent {
namespace {

server::LiftedWheelSquare square_with_lifted(const field::RobotSpec& spec, int lifted) {
  Result<server::LiftedWheelSquare> run = server::lifted_wheel_square(spec, lifted);
  EXPECT_TRUE(run.ok());
  if (!run) return {};
  const server::LiftedWheelSquare& outcome = run.value();
  std::printf("wheel %d lifted: worst corner %.1f mm, %d of %d slip reports name it\n", lifted + 1,
              outcome.worst_corner_m * 1000, outcome.right_ticks, outcome.report_ticks);
  return outcome;
}

// Five wheels: any four still drive every direction and the centre of mass stays inside
// the other four contacts, so the square is the 50 mm whichever wheel is lifted.
TEST(LiftedWheel, AFiveWheelRobotKeepsItsSquareWithinFiftyMillimetresWhicheverWheelIsLifted) {
  const std::vector<server::NamedRobot> robots = server::benchmark_robots();
  const auto five = std::find_if(robots.begin(), robots.end(),
                                 [](const server::NamedRobot& r) { return r.spec.layout.wheel_count() == 5; });
  ASSERT_NE(five, robots.end());
  for (int lifted = 0; lifted < 5; ++lifted) {
    SCOPED_TRACE("wheel " + std::to_string(lifted + 1));
    const server::LiftedWheelSquare outcome = square_with_lifted(five->spec, lifted);
    ASSERT_TRUE(outcome.finished);
    EXPECT_LE(outcome.worst_corner_m, 0.050);
    ASSERT_GT(outcome.report_ticks, 0) << "the lifted wheel spins free: it must be reported";
    EXPECT_GE(outcome.right_ticks, 0.9 * outcome.report_ticks) << "and named";
  }
}

// The asymmetric 4-wheel robot stands on three wheels only with a rear wheel lifted (with
// a front one its centre of mass is outside the other contacts and it tips onto two).
// With a rear wheel lifted the front wheel on that side carries less than half the load
// the firmware believes; held to the lesser load while the lifted wheel is isolated, it
// does not slip in its place, and the square keeps within the 50 mm. The gyro alone
// cannot say which wheel slips (one residual direction), but a wheel that spins up as if
// it carried nothing, and no other wheel does, is the one: the 95 % of the slip
// reports name it.
TEST(LiftedWheel, TheDefaultRobotKeepsItsSquareWithinFiftyMillimetresWithAWheelItStandsWithout) {
  const field::RobotSpec spec;
  int standing = 0;
  for (int lifted = 0; lifted < spec.layout.wheel_count(); ++lifted) {
    if (!kinematics::stands_without(spec.layout, lifted)) continue;
    ++standing;
    SCOPED_TRACE("wheel " + std::to_string(lifted + 1));
    const server::LiftedWheelSquare outcome = square_with_lifted(spec, lifted);
    ASSERT_TRUE(outcome.finished);
    EXPECT_LE(outcome.worst_corner_m, 0.050);
    ASSERT_GT(outcome.report_ticks, 0);
    EXPECT_GE(outcome.right_ticks, 0.95 * outcome.report_ticks);
  }
  EXPECT_GT(standing, 0) << "the default robot stands without some wheel";
}

}  // namespace
}  // namespace omni::agent
