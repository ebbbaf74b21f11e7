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

server::LiftedWheelSquare square_with_lifted(const field::RobotSpec& spec, int lifted, std::uint64_t seed = 1) {
  Result<server::LiftedWheelSquare> run =
      server::lifted_wheel_square(spec, lifted, ControlPeriod::one_millisecond(), 40.0, seed);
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

// Three wheels: a lifted wheel tips the robot onto the other two (its centre of mass is
// outside their contact line), so it cannot drive every direction and its square is not
// the 50 mm — but the lifted wheel is the only one without load for more than moments,
// and the one that spins up as if it carried nothing: each wheel in turn, over three
// sensor seeds, 95 % of all the slip reports name it, and at least 90 % of each run's
// (92–100 % measured; 75–97 %, 88 % of all, while the accelerometer and gyro alone decided).
TEST(LiftedWheel, AThreeWheelRobotNamesTheLiftedWheelOnNinetyFivePercentOfItsSlipReports) {
  const std::vector<server::NamedRobot> robots = server::benchmark_robots();
  const auto three = std::find_if(robots.begin(), robots.end(),
                                  [](const server::NamedRobot& r) { return r.spec.layout.wheel_count() == 3; });
  ASSERT_NE(three, robots.end());
  long long right = 0;
  long long reports = 0;
  for (const std::uint64_t seed : {1u, 2u, 3u}) {  // the sensors' noise
    for (int lifted = 0; lifted < 3; ++lifted) {
      SCOPED_TRACE("seed " + std::to_string(seed) + ", wheel " + std::to_string(lifted + 1));
      EXPECT_FALSE(kinematics::stands_without(three->spec.layout, lifted)) << "this test's premise: the robot tips";
      const server::LiftedWheelSquare outcome = square_with_lifted(three->spec, lifted, seed);
      ASSERT_TRUE(outcome.finished);
      ASSERT_GT(outcome.report_ticks, 0) << "the lifted wheel spins free: it must be reported";
      EXPECT_GE(outcome.right_ticks, 0.90 * outcome.report_ticks) << "and named";
      right += outcome.right_ticks;
      reports += outcome.report_ticks;
    }
  }
  std::printf("3 wheels: %lld of %lld slip reports name the lifted wheel\n", right, reports);
  EXPECT_GE(static_cast<double>(right), 0.95 * static_cast<double>(reports));
}

}  // namespace
}  // namespace omni::agent
