// Slip on three wheels (issue #13): with three wheels D D⁺ = I, so the wheels have no
// residual to show a slip; the gyro sees a wrong turn, and the IMU accelerometer, integrated,
// a wrong (vx, vy). The firmware reports the slip and names the wheel whose removal makes
// the other two (with the gyro's turn) agree with the accelerometer.

#include <cmath>
#include <cstdint>
#include <cstdio>

#include <gtest/gtest.h>

#include "field/world.hpp"
#include "server/harness/rig.hpp"
#include "server/runtime/robot_description.hpp"
#include "server/runtime/scenario.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::agent {
namespace {

field::RobotSpec benchmark_three_wheels() {
  for (const server::NamedRobot& robot : server::benchmark_robots()) {
    if (robot.spec.layout.axis_angles_rad.size() == 3) return robot.spec;
  }
  ADD_FAILURE() << "no 3-wheel benchmark robot";
  return {};
}

struct Reports {
  int ticks = 0;             ///< ticks whose status names a slipping wheel
  int naming_lifted = 0;     ///< … naming the lifted wheel
  double worst_corner_m = 0.0;
  double worst_witness_error_mps = 0.0;  ///< the firmware's inertial (vx, vy) against the truth
  bool finished = false;
};

// The 1 m square at 1 m/s, `lifted` (−1: none) lifted from 0.3 s.
Reports square(int lifted, std::uint64_t seed) {
  const server::RigRobot robots[] = {{benchmark_three_wheels(), {0.0, 0.0, 0.0}, {}}};
  server::RigOptions options;
  options.seed = seed;
  server::AgentRig rig = server::make_agent_rig(robots, options).value();
  if (lifted >= 0) {
    EXPECT_TRUE(rig.world.schedule_fault(0.3, {field::FaultKind::wheel_lifted, 0, lifted}).ok());
  }
  auto scenario = server::WaypointScenario::square(rig.world);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, *scenario, {}).value();
  Reports reports;
  while (!scenario->finished() && rig.world.time_s() < 40.0) {
    loop.tick();
    const Eigen::Vector2d& witness = rig.link.session(0).controller().inertial_velocity();
    const field::Vec2 truth = rig.world.robot(0).velocity_robot;
    reports.worst_witness_error_mps = std::max(reports.worst_witness_error_mps, std::hypot(witness.x() - truth.x, witness.y() - truth.y));
    const proto::AgentStatus& status = loop.outputs()[0].status();
    for (int w = 0; w < status.wheel_health_size(); ++w) {
      if (status.wheel_health(w) != proto::WHEEL_HEALTH_SLIPPING) continue;
      ++reports.ticks;
      reports.naming_lifted += w == lifted;
      break;
    }
  }
  reports.finished = scenario->finished();
  for (const auto& arrival : scenario->arrivals()) reports.worst_corner_m = std::max(reports.worst_corner_m, arrival.position_error_m);
  return reports;
}

TEST(ThreeWheelSlip, ALiftedWheelIsReportedAndNamedWhileAHealthySquareReportsNone) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    const Reports healthy = square(-1, seed);
    ASSERT_TRUE(healthy.finished);
    EXPECT_EQ(healthy.ticks, 0) << "no slip on the carpet at 1 m/s";
    EXPECT_LT(healthy.worst_witness_error_mps, 0.04) << "the accelerometer's velocity follows the robot's";
    int ticks = 0;
    int right = 0;
    for (int lifted = 0; lifted < 3; ++lifted) {
      const Reports r = square(lifted, seed);
      std::printf("seed %llu, wheel %d lifted: %d report ticks, %.1f %% naming it, worst corner %.0f mm\n",
                  static_cast<unsigned long long>(seed), lifted + 1, r.ticks, r.ticks ? 100.0 * r.naming_lifted / r.ticks : 0.0,
                  r.worst_corner_m * 1000);
      EXPECT_GT(r.ticks, 1000) << "wheel " << lifted + 1 << ": a wheel without load slips for seconds";
      ticks += r.ticks;
      right += r.naming_lifted;
    }
    // (84.8–92 % over these seeds since the turn rate integrates at the grip's edge; 85–90 %
    // before. Issue #13's goal is 95 %: not met on three wheels.)
    EXPECT_GE(right, 0.80 * ticks) << "the lifted wheel named on most report ticks";
  }
}

// A hard step with the traction limit off spins the wheels (as TractionLimit's test does
// on four): the three-wheel robot reports it.
TEST(ThreeWheelSlip, WheelsSpunByAHardStepAreReported) {
  const field::RobotSpec spec = benchmark_three_wheels();
  proto::Welcome welcome = server::make_welcome(spec, 0.001);
  welcome.mutable_robot()->set_critical_force_n(1e6);
  welcome.mutable_robot()->set_floor_friction(0.0);
  ControllerTuning tuning;
  tuning.max_acceleration_mps2 = 1000.0;
  const server::RigRobot robots[] = {{spec, {0.0, 0.0, 0.0}, welcome}};
  server::RigOptions options;
  options.tuning = tuning;
  server::AgentRig rig = server::make_agent_rig(robots, options).value();
  server::ConstantScenario scenario({0.0, 2.0, 0.0, 0.0, false});
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
  int reports = 0;
  double real_slip = 0.0;
  for (int t = 0; t < 600; ++t) {
    loop.tick();
    const proto::AgentStatus& status = loop.outputs()[0].status();
    for (int w = 0; w < status.wheel_health_size(); ++w) reports += status.wheel_health(w) == proto::WHEEL_HEALTH_SLIPPING;
    for (int w = 0; w < 3; ++w) real_slip = std::max(real_slip, std::abs(rig.world.robot(0).wheels[static_cast<std::size_t>(w)].slip_mps));
  }
  std::printf("hard step on 3 wheels: largest real slip %.2f m/s, %d wheel-ticks reported slipping\n", real_slip, reports);
  ASSERT_GT(real_slip, 0.3) << "the step really spins the wheels";
  EXPECT_GT(reports, 0);
}

}  // namespace
}  // namespace omni::agent
