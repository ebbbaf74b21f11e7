// The controller driving the simulated robot in-process (no sockets): the same
// AgentSession code as the agent process, through the server's tick loop.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "field/world.hpp"
#include "robot_agent/agent_session.hpp"
#include "server/harness/rig.hpp"
#include "server/runtime/robot_description.hpp"
#include "server/runtime/scenario.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::agent {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

using Rig = server::AgentRig;

Rig make_rig(const std::vector<field::RobotSpec>& robots) {
  Result<Rig> rig = server::make_agent_rig(server::robots_in_a_row(robots));
  EXPECT_TRUE(rig.ok()) << (rig.ok() ? "" : rig.error().message);
  return std::move(rig).value();
}

field::RobotSpec three_wheels() {
  field::RobotSpec spec;
  spec.layout.axis_angles_rad = {30 * kDegree, 150 * kDegree, 270 * kDegree};
  return spec;
}
field::RobotSpec five_wheels() {
  field::RobotSpec spec;
  spec.layout = kinematics::regular_layout(5, 18 * kDegree);
  return spec;
}

// Distance from p to the outline of the square with corner `start` and side `side` (+x, +y).
double distance_to_square(const field::Pose& p, const field::Pose& start, double side) {
  const double x = p.x_m - start.x_m;
  const double y = p.y_m - start.y_m;
  auto segment = [](double px, double py, double ax, double ay, double bx, double by) {
    const double t = std::clamp(((px - ax) * (bx - ax) + (py - ay) * (by - ay)) / ((bx - ax) * (bx - ax) + (by - ay) * (by - ay)), 0.0, 1.0);
    return std::hypot(px - ax - t * (bx - ax), py - ay - t * (by - ay));
  };
  return std::min({segment(x, y, 0, 0, side, 0), segment(x, y, side, 0, side, side), segment(x, y, side, side, 0, side),
                   segment(x, y, 0, side, 0, 0)});
}

class Square : public ::testing::TestWithParam<int> {};

TEST_P(Square, RobotDrivesAOneMetreSquareAndStopsAtEveryCorner) {
  const int wheels = GetParam();
  Rig rig = make_rig({wheels == 3 ? three_wheels() : wheels == 5 ? five_wheels() : field::RobotSpec{}});
  auto scenario = server::WaypointScenario::square(rig.world);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, *scenario, {}).value();
  const field::Pose start = rig.world.robot(0).pose_field;
  double top_speed = 0.0;
  double path_error = 0.0;
  while (!scenario->finished() && rig.world.time_s() < 20.0) {
    loop.tick();
    const field::RobotState& robot = rig.world.robot(0);
    top_speed = std::max(top_speed, std::hypot(robot.velocity_field.x, robot.velocity_field.y));
    path_error = std::max(path_error, distance_to_square(robot.pose_field, start, 1.0));
  }
  std::printf("top speed %.3f m/s, path error %.1f mm\n", top_speed, path_error * 1000);
  EXPECT_NEAR(top_speed, 1.0, 0.05);
  EXPECT_LT(path_error, 0.03);
  ASSERT_TRUE(scenario->finished());
  ASSERT_EQ(scenario->arrivals().size(), 4u);
  double leg_start_s = 0.0;
  for (const auto& arrival : scenario->arrivals()) {
    std::printf("corner %d: %.1f mm, %.2f deg; there at %.2f s (error taken at %.2f s)\n", arrival.leg + 1,
                arrival.position_error_m * 1000, arrival.heading_error_rad / kDegree, arrival.arrived_s, arrival.time_s);
    // Really there before the schedule's end, and after the leg began: 1 m at 1 m/s with a
    // 3 m/s² ramp is ≈ 1.3 s of driving plus the approach.
    EXPECT_GT(arrival.arrived_s, leg_start_s) << "corner " << arrival.leg + 1;
    EXPECT_LT(arrival.arrived_s, leg_start_s + 2.2) << "corner " << arrival.leg + 1;
    EXPECT_LT(arrival.arrived_s, arrival.time_s) << "corner " << arrival.leg + 1;
    leg_start_s = arrival.time_s;
    EXPECT_LT(arrival.position_error_m, 0.02) << "corner " << arrival.leg + 1;
    EXPECT_LT(arrival.heading_error_rad, 2 * kDegree) << "corner " << arrival.leg + 1;
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, Square, ::testing::Values(4, 3, 5),
                         [](const ::testing::TestParamInfo<int>& param_info) {
                           return std::to_string(param_info.param) + "wheels";
                         });

}  // namespace
}  // namespace omni::agent
