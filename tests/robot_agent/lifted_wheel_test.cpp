// A lifted wheel (issue #13): the wheel loses its load and spins free; the firmware must
// name it, drive on the others, and not take its slips for a slippery floor. A lifted
// wheel slips again each time §10 gives its torque back; read as the floor, those slips
// once cut a 5-wheel robot's grip to a fifth and sent it 0.7 m past a corner.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "field/world.hpp"
#include "server/harness/rig.hpp"
#include "server/runtime/scenario.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::agent {
namespace {

struct LiftedSquare {
  bool finished = false;
  double worst_corner_m = 0.0;
  int report_ticks = 0;  ///< ticks whose status names a slipping wheel
  int right_ticks = 0;   ///< … naming the lifted one
};

LiftedSquare square_with_lifted(const field::RobotSpec& spec, int lifted) {
  const server::RigRobot robots[] = {{spec, {0.0, 0.0, 0.0}, {}}};
  server::AgentRig rig = server::make_agent_rig(robots).value();
  EXPECT_TRUE(rig.world.schedule_fault(0.3, {field::FaultKind::wheel_lifted, 0, lifted}).ok());
  auto square = server::WaypointScenario::square(rig.world);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, *square, {}).value();
  LiftedSquare outcome;
  while (!square->finished() && rig.world.time_s() < 40.0) {
    loop.tick();
    const proto::AgentStatus& status = loop.outputs()[0].status();
    int named = -1;
    for (int w = 0; w < status.wheel_health_size(); ++w) {
      if (status.wheel_health(w) == proto::WHEEL_HEALTH_SLIPPING) named = w;
    }
    outcome.report_ticks += named >= 0;
    outcome.right_ticks += named == lifted;
  }
  outcome.finished = square->finished();
  for (const auto& arrival : square->arrivals()) outcome.worst_corner_m = std::max(outcome.worst_corner_m, arrival.position_error_m);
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
    const LiftedSquare outcome = square_with_lifted(five->spec, lifted);
    ASSERT_TRUE(outcome.finished);
    EXPECT_LE(outcome.worst_corner_m, 0.050);
    ASSERT_GT(outcome.report_ticks, 0) << "the lifted wheel spins free: it must be reported";
    EXPECT_GE(outcome.right_ticks, 0.9 * outcome.report_ticks) << "and named";
  }
}

// Whether the robot stands on its other wheels with `lifted` off the floor: no gap of π or
// more between neighbouring contact directions (its centre of mass inside their polygon).
bool stands_without(const kinematics::WheelLayout& layout, int lifted) {
  std::vector<double> angles;
  for (int i = 0; i < layout.wheel_count(); ++i) {
    if (i != lifted) angles.push_back(std::remainder(layout.axis_angles_rad[static_cast<std::size_t>(i)], 2.0 * std::numbers::pi));
  }
  std::sort(angles.begin(), angles.end());
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const double next = i + 1 < angles.size() ? angles[i + 1] : angles[0] + 2.0 * std::numbers::pi;
    if (next - angles[i] >= std::numbers::pi) return false;
  }
  return angles.size() >= 3;
}

// The asymmetric 4-wheel robot stands on three wheels only with a rear wheel lifted (with
// a front one its centre of mass is outside the other contacts and it tips onto two).
// With a rear wheel lifted the front wheel on that side carries less than half the load
// the firmware believes; held to the lesser load while the lifted wheel is isolated, it
// does not slip in its place, and the square keeps within the 50 mm.
TEST(LiftedWheel, TheDefaultRobotKeepsItsSquareWithinFiftyMillimetresWithAWheelItStandsWithout) {
  const field::RobotSpec spec;
  int standing = 0;
  for (int lifted = 0; lifted < spec.layout.wheel_count(); ++lifted) {
    if (!stands_without(spec.layout, lifted)) continue;
    ++standing;
    SCOPED_TRACE("wheel " + std::to_string(lifted + 1));
    const LiftedSquare outcome = square_with_lifted(spec, lifted);
    ASSERT_TRUE(outcome.finished);
    EXPECT_LE(outcome.worst_corner_m, 0.050);
    ASSERT_GT(outcome.report_ticks, 0);
    EXPECT_GE(outcome.right_ticks, 0.9 * outcome.report_ticks);
  }
  EXPECT_GT(standing, 0) << "the default robot stands without some wheel";
}

}  // namespace
}  // namespace omni::agent
