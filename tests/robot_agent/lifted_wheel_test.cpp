// A lifted wheel (issue #13): the wheel loses its load and spins free; the firmware must
// name it, drive on the others, and not take its slips for a slippery floor. A lifted
// wheel slips again each time §10 gives its torque back; read as the floor, those slips
// once cut a 5-wheel robot's grip to a fifth and sent it 0.7 m past a corner.

#include <algorithm>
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

}  // namespace
}  // namespace omni::agent
