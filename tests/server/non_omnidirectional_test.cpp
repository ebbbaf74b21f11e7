// A robot left with two motors, driven by a vision-based go-to through the health monitor
// and its own in-process firmware: it must still get where it is sent. Every two-motor
// subset of the 4-wheel robot, eight targets each.

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "server/harness/rig.hpp"
#include "server/match/health_monitor.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::server {
namespace {

constexpr double kReachedM = 0.1;      // "there": within 0.1 m
constexpr double kBudgetS = 15.0;      // per target
constexpr double kFailAtS = 0.1;       // both motors open from here
constexpr double kStartDrivingS = 0.5; // the go-to starts once the firmware has reported

// A team's position controller (field frame, no wish about the heading), its commands
// adapted by the health monitor as in a match; it records which targets were reached.
class MonitoredGoTo final : public Scenario {
 public:
  explicit MonitoredGoTo(std::vector<field::Vec2> targets)
      : monitor_({}, {TeamColor::blue}, {0}), targets_(std::move(targets)), previous_(1) {}

  void command(const field::World& world, const ScenarioContext& context, Requests& requests,
               std::span<HighLevelCommand> commands) override {
    monitor_.observe(world, requests, context.outputs, context.last_answer_time_s, context.consecutive_missed,
                     previous_, context.link_given_up, false);
    const field::RobotState& robot = world.robot(0);
    const double now = world.time_s();
    HighLevelCommand wanted{};
    if (now >= kStartDrivingS && !finished()) {
      if (leg_started_s_ < 0) leg_started_s_ = now;
      const field::Vec2 target = targets_[current_];
      const double ex = target.x - robot.pose_field.x_m;
      const double ey = target.y - robot.pose_field.y_m;
      const double distance = std::hypot(ex, ey);
      if (distance <= kReachedM || now - leg_started_s_ > kBudgetS) {
        reached_.push_back(distance <= kReachedM);
        ++current_;
        leg_started_s_ = now;
      } else {
        const double speed = std::min({1.0, std::sqrt(2.0 * 2.0 * distance), 4.0 * distance});
        wanted = to_robot_frame(ex / distance * speed, ey / distance * speed, 0.0, robot.pose_field.orientation_rad);
      }
    }
    commands[0] = monitor_.adapt(0, wanted, previous_[0], context.vision_period_s, robot);
    previous_[0] = commands[0];
  }
  bool finished() const override { return current_ >= targets_.size(); }

  const HealthMonitor& monitor() const { return monitor_; }
  const std::vector<bool>& reached() const { return reached_; }

 private:
  HealthMonitor monitor_;
  std::vector<field::Vec2> targets_;
  std::vector<HighLevelCommand> previous_;
  std::size_t current_ = 0;
  double leg_started_s_ = -1.0;
  std::vector<bool> reached_;
};

// Eight points on a circle of 0.8 m round the start, visited as a star (every third one),
// so each leg is 1.5 m long and points somewhere new.
std::vector<field::Vec2> star_targets() {
  std::vector<field::Vec2> targets;
  for (int k = 0; k < 8; ++k) {
    const double angle = (3 * k + 1) % 8 * std::numbers::pi / 4;
    targets.push_back({0.8 * std::cos(angle), 0.8 * std::sin(angle)});
  }
  return targets;
}

struct TwoMotors {
  int wheels;               // 3: benchmark_robots()'s 3-wheel robot; 4: the default robot
  std::vector<int> failed;  // 0-based
};

class TwoMotorsLeft : public ::testing::TestWithParam<TwoMotors> {};

std::string subset_name(const ::testing::TestParamInfo<TwoMotors>& info) {
  std::string name = std::to_string(info.param.wheels) + "_wheels_motor";
  for (int wheel : info.param.failed) name += "_" + std::to_string(wheel + 1);
  return name + "_failed";
}

TEST_P(TwoMotorsLeft, TheRobotStillReachesItsTargets) {
  const TwoMotors& param = GetParam();
  RigRobot robot;
  for (const NamedRobot& named : benchmark_robots()) {
    if (named.spec.layout.axis_angles_rad.size() == static_cast<std::size_t>(param.wheels)) robot.spec = named.spec;
  }
  ASSERT_EQ(robot.spec.layout.axis_angles_rad.size(), static_cast<std::size_t>(param.wheels));
  robot.start = {0.0, 0.0, 0.4};
  AgentRig rig = make_agent_rig(std::span<const RigRobot>(&robot, 1)).value();
  for (int wheel : param.failed) {
    ASSERT_TRUE(rig.world.schedule_fault(kFailAtS, {field::FaultKind::motor_open, 0, wheel}).ok());
  }
  MonitoredGoTo scenario(star_targets());
  TickLoop loop = TickLoop::create(rig.world, rig.link, scenario, {}).value();
  loop.run(kStartDrivingS + 8 * kBudgetS + 1.0);
  ASSERT_TRUE(scenario.finished());
  ASSERT_EQ(scenario.monitor().records()[0].state, strategy::RobotHealth::non_omnidirectional)
      << scenario.monitor().records()[0].reason;
  int reached = 0;
  for (bool r : scenario.reached()) reached += r;
  std::printf("%s: %d of %zu targets reached, %.1f s\n", subset_name({param, 0}).c_str(), reached, scenario.reached().size(),
              rig.world.time_s());
  EXPECT_GE(10 * reached, 9 * static_cast<int>(scenario.reached().size())) << "at least 90 % of the targets";
}


// Every pair of motors left on the 3-, 4- and 5-wheel robots.
std::vector<TwoMotors> every_pair_left() {
  std::vector<TwoMotors> subsets;
  for (int wheels : {3, 4, 5}) {
    for (int a = 0; a < wheels; ++a) {
      for (int b = a + 1; b < wheels; ++b) {
        TwoMotors subset{wheels, {}};
        for (int w = 0; w < wheels; ++w) {
          if (w != a && w != b) subset.failed.push_back(w);
        }
        subsets.push_back(subset);
      }
    }
  }
  return subsets;
}

INSTANTIATE_TEST_SUITE_P(EverySubset, TwoMotorsLeft, ::testing::ValuesIn(every_pair_left()), subset_name);

}  // namespace
}  // namespace omni::server
