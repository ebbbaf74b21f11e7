// Slip, motor failures, the traction limit and the watchdog, with the controller driving
// the simulated robot in-process through the server's tick loop.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include <gtest/gtest.h>

#include "field/world.hpp"
#include "kinematics/degraded_allocation.hpp"
#include "robot_agent/agent_session.hpp"
#include "server/harness/rig.hpp"
#include "server/runtime/robot_description.hpp"
#include "server/runtime/scenario.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::agent {
namespace {

using Rig = server::AgentRig;
using server::ConstantScenario;

Rig make_rig(const field::RobotSpec& robot = {}, proto::Welcome welcome = {}, const ControllerTuning& tuning = {},
             field::Pose start = {-1.0, -0.5, 0.3}) {
  server::RigOptions options;
  options.tuning = tuning;
  const server::RigRobot robots[] = {{robot, start, std::move(welcome)}};
  return server::make_agent_rig(robots, options).value();
}

// Forwards to another link but freezes each tick's command (and its issue time) after a
// given control tick: the radio went quiet.
class FreezingLink final : public server::AgentLink {
 public:
  FreezingLink(server::AgentLink& inner, std::uint64_t freeze_after) : inner_(inner), freeze_after_(freeze_after) {}
  void exchange(std::span<const proto::ControlTick> ticks, std::span<proto::WheelOutput> outputs,
                std::span<bool> received) override {
    copies_.assign(ticks.begin(), ticks.end());
    for (proto::ControlTick& t : copies_) {
      if (t.tick() <= freeze_after_) {
        frozen_ = t.command();
      } else {
        *t.mutable_command() = frozen_;
      }
    }
    inner_.exchange(copies_, outputs, received);
  }
  /// The control tick at which the last command that got through was issued.
  std::uint64_t last_issued_tick() const { return frozen_.issued_tick(); }

 private:
  server::AgentLink& inner_;
  std::uint64_t freeze_after_;
  proto::VelocityCommand frozen_;
  std::vector<proto::ControlTick> copies_;
};

proto::WheelHealth reported(const server::TickLoop& loop, int wheel) {
  const proto::WheelOutput& out = loop.outputs()[0];
  return wheel < out.status().wheel_health_size() ? out.status().wheel_health(wheel) : proto::WHEEL_HEALTH_OK;
}

TEST(Slip, LowFrictionPatchUnderOneWheelIsDetectedAndIsolated) {
  Rig rig = make_rig();
  // A wet spot under wheel 1 where the robot starts: it slips as soon as the robot pulls away.
  const field::RobotState& robot = rig.world.robot(0);
  const double psi = robot.pose_field.orientation_rad - std::numbers::pi / 2;  // R's x axis in F
  const double theta = rig.world.robot_spec(0).layout.axis_angles_rad[0];
  const double r = rig.world.robot_spec(0).layout.contact_radius_m;
  const double cx = robot.pose_field.x_m + r * std::cos(psi + theta);
  const double cy = robot.pose_field.y_m + r * std::sin(psi + theta);
  ASSERT_TRUE(rig.world.add_floor_patch({{cx - 0.04, cy - 0.04}, {cx + 0.04, cy + 0.04}, 0.05}).ok());

  auto scenario = server::WaypointScenario::square(rig.world);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, *scenario, {}).value();
  const field::Pose start = rig.world.robot(0).pose_field;
  double first_slip_s = -1.0;
  double detected_s = -1.0;
  int false_reports = 0;          // a wheel reported slipping that has not slipped for 40 ms
  int wheel_one_reported = 0;
  std::array<int, 4> ticks_since_real_slip{};
  ticks_since_real_slip.fill(1000);
  double path_error = 0.0;
  while (!scenario->finished() && rig.world.time_s() < 20.0) {
    loop.tick();
    const field::RobotState& s = rig.world.robot(0);
    if (first_slip_s < 0 && std::abs(s.wheels[0].slip_mps) > 0.02) first_slip_s = rig.world.time_s();
    if (detected_s < 0 && reported(loop, 0) == proto::WHEEL_HEALTH_SLIPPING) detected_s = rig.world.time_s();
    for (int w = 0; w < 4; ++w) {
      int& since = ticks_since_real_slip[static_cast<std::size_t>(w)];
      since = std::abs(s.wheels[static_cast<std::size_t>(w)].slip_mps) > 0.003 ? 0 : since + 1;
      if (reported(loop, w) == proto::WHEEL_HEALTH_SLIPPING) {
        false_reports += since > 40;
        wheel_one_reported += w == 0;
      }
    }
    if (std::getenv("DEBUG_SLIP") && loop.control_tick() % 5 == 0) {
      bool any = false;
      for (int w = 0; w < 4; ++w) any = any || std::abs(s.wheels[static_cast<std::size_t>(w)].slip_mps) > 0.005 || reported(loop, w) != proto::WHEEL_HEALTH_OK;
      if (any) std::printf("t %.3f slip %.3f %.3f %.3f %.3f reported %d %d %d %d residual %.4f\n", rig.world.time_s(), s.wheels[0].slip_mps, s.wheels[1].slip_mps, s.wheels[2].slip_mps, s.wheels[3].slip_mps, reported(loop, 0), reported(loop, 1), reported(loop, 2), reported(loop, 3), loop.outputs()[0].status().slip_residual_mps());
    }
    // Distance to the square's outline.
    const double x = s.pose_field.x_m - start.x_m;
    const double y = s.pose_field.y_m - start.y_m;
    const double outline = std::min({std::abs(y) + std::max(0.0, -x) + std::max(0.0, x - 1),
                                     std::abs(x - 1) + std::max(0.0, -y) + std::max(0.0, y - 1),
                                     std::abs(y - 1) + std::max(0.0, -x) + std::max(0.0, x - 1),
                                     std::abs(x) + std::max(0.0, -y) + std::max(0.0, y - 1)});
    path_error = std::max(path_error, outline);
  }
  std::printf("wheel 1 slips at %.3f s, reported at %.3f s (%d ticks); false reports on %d ticks; path error %.1f mm\n",
              first_slip_s, detected_s, wheel_one_reported, false_reports, path_error * 1000);
  ASSERT_GE(first_slip_s, 0.0) << "the patch did not make wheel 1 slip";
  ASSERT_GE(detected_s, 0.0) << "slip never reported";
  EXPECT_LE(detected_s - first_slip_s, 0.050);
  EXPECT_GT(wheel_one_reported, 20);
  EXPECT_EQ(false_reports, 0);
  EXPECT_LT(path_error, 0.05);
  EXPECT_TRUE(scenario->finished());
}

TEST(MotorFailure, OpenMotorMidPathIsDetectedAndTheSquareIsFinished) {
  Rig rig = make_rig();
  ASSERT_TRUE(rig.world.schedule_fault(4.0, {field::FaultKind::motor_open, 0, 1}).ok());
  auto scenario = server::WaypointScenario::square(rig.world);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, *scenario, {}).value();
  double detected_s = -1.0;
  while (!scenario->finished() && rig.world.time_s() < 30.0) {
    loop.tick();
    if (detected_s < 0 && reported(loop, 1) == proto::WHEEL_HEALTH_FAILED) detected_s = rig.world.time_s();
  }
  std::printf("motor 2 opened at 4.000 s, reported failed at %.3f s\n", detected_s);
  ASSERT_GE(detected_s, 4.0);
  EXPECT_LE(detected_s - 4.0, 0.050);
  ASSERT_TRUE(scenario->finished());
  for (const auto& arrival : scenario->arrivals()) {
    std::printf("corner %d: %.1f mm, %.2f deg\n", arrival.leg + 1, arrival.position_error_m * 1000,
                arrival.heading_error_rad * 180.0 / std::numbers::pi);
    EXPECT_LT(arrival.position_error_m, 0.05) << "corner " << arrival.leg + 1;
  }
  const proto::Capability& capability = loop.outputs()[0].status().capability();
  EXPECT_TRUE(capability.omnidirectional());
  EXPECT_LT(capability.speed_scale(), 1.0);
  // No false alarms on the healthy motors.
  for (int w : {0, 2, 3}) EXPECT_NE(reported(loop, w), proto::WHEEL_HEALTH_FAILED) << "wheel " << w + 1;
}

TEST(MotorFailure, TwoOpenMotorsMakeTheRobotNonOmnidirectionalWithTheRightMotions) {
  Rig rig = make_rig();
  ASSERT_TRUE(rig.world.schedule_fault(1.0, {field::FaultKind::motor_open, 0, 0}).ok());
  ASSERT_TRUE(rig.world.schedule_fault(1.0, {field::FaultKind::motor_open, 0, 2}).ok());
  // Keep the robot busy so the dead motors are asked for torque: turn and drive.
  ConstantScenario scenario({0.3, 0.4, 1.0, 0.0, false});
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
  loop.run(2.0);
  const proto::AgentStatus& status = loop.outputs()[0].status();
  EXPECT_EQ(status.wheel_health(0), proto::WHEEL_HEALTH_FAILED);
  EXPECT_EQ(status.wheel_health(2), proto::WHEEL_HEALTH_FAILED);
  EXPECT_FALSE(status.capability().omnidirectional());
  // The achievable motions are those of kinematics' degraded allocation for motors 1 and 3.
  const kinematics::Kinematics k = kinematics::Kinematics::create(rig.world.robot_spec(0).layout).value();
  const int failed[] = {0, 2};
  const kinematics::DegradedAllocation expected = kinematics::DegradedAllocation::create(k, failed).value();
  ASSERT_EQ(status.capability().achievable_motions_size(), 3 * expected.rank());
  for (int c = 0; c < expected.rank(); ++c) {
    const kinematics::BodyVector reported_motion(status.capability().achievable_motions(3 * c),
                                                 status.capability().achievable_motions(3 * c + 1),
                                                 status.capability().achievable_motions(3 * c + 2));
    EXPECT_LT((expected.achievable_part(reported_motion) - reported_motion).norm(), 1e-9);
  }
}

double max_residual_over_threshold(bool traction_limit) {
  proto::Welcome welcome = server::make_welcome(field::RobotSpec{}, 0.001);
  if (!traction_limit) {
    welcome.mutable_robot()->set_critical_force_n(1e6);
    welcome.mutable_robot()->set_floor_friction(0.0);  // no per-wheel grip model either
  }
  ControllerTuning tuning;
  tuning.max_acceleration_mps2 = 1000.0;  // no reference ramp: a hard step
  Rig rig = make_rig(field::RobotSpec{}, welcome, tuning);
  ConstantScenario scenario({0.0, 2.0, 0.0, 0.0, false});
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
  const double threshold = rig.link.session(0).controller().slip_threshold_mps();
  double worst = 0.0;
  for (int t = 0; t < 600; ++t) {
    loop.tick();
    worst = std::max(worst, loop.outputs()[0].status().slip_residual_mps() / threshold);
  }
  return worst;
}

TEST(TractionLimit, HardStepCommandDoesNotSpinTheWheelsButWouldWithoutTheLimit) {
  const double with_limit = max_residual_over_threshold(true);
  const double without_limit = max_residual_over_threshold(false);
  std::printf("largest residual / threshold: %.2f with the traction limit, %.2f without\n", with_limit, without_limit);
  EXPECT_LT(with_limit, 1.0);
  EXPECT_GT(without_limit, 2.0);
}

// Watchdog 0.1 s, then braking as hard as the wheels' grip allows. With load transfer
// (braking unloads the rear wheels) this robot decelerates at ≈ 2.5–3 m/s², so the 0.3 s
// bound holds from 0.5 m/s; from 1 m/s the same stop takes ≈ 0.5 s (printed by the
// second case, which checks only that it stops).
double stop_time_after_last_command(double speed_mps) {
  Rig rig = make_rig();
  ConstantScenario scenario({0.0, speed_mps, 0.0, 0.0, false});
  FreezingLink link(rig.link, 2000);  // the last command is issued at control tick ≤ 2000 (2 s)
  server::TickLoop loop = server::TickLoop::create(rig.world, link, scenario, {}).value();
  loop.run(1.99);
  const double moving = std::hypot(rig.world.robot(0).velocity_field.x, rig.world.robot(0).velocity_field.y);
  EXPECT_GT(moving, 0.95 * speed_mps);
  // The last command reached the robot at its issue tick (the last vision tick before 2 s).
  double stopped_s = -1.0;
  const double last_issue_s = static_cast<double>(link.last_issued_tick()) * 0.001;
  while (rig.world.time_s() < 4.0) {
    loop.tick();
    const double speed = std::hypot(rig.world.robot(0).velocity_field.x, rig.world.robot(0).velocity_field.y);
    if (stopped_s < 0 && rig.world.time_s() > 2.0 && speed < 0.02) stopped_s = rig.world.time_s();
  }
  EXPECT_TRUE(loop.outputs()[0].status().watchdog_braking());
  std::printf("from %.1f m/s: stopped %.3f s after the last command\n", speed_mps, stopped_s - last_issue_s);
  return stopped_s < 0 ? 1e9 : stopped_s - last_issue_s;
}

TEST(Watchdog, RobotStopsWithinThreeTenthsOfASecondOfTheLastCommand) {
  EXPECT_LE(stop_time_after_last_command(0.5), 0.3);
  EXPECT_LE(stop_time_after_last_command(1.0), 1.0);
}

}  // namespace
}  // namespace omni::agent

namespace omni::agent {
namespace {

// Counts health changes of one wheel over a run.
struct HealthHistory {
  proto::WheelHealth last = proto::WHEEL_HEALTH_OK;
  int to_failed = 0;
  int to_ok_from_failed = 0;
  void observe(proto::WheelHealth now) {
    if (now == proto::WHEEL_HEALTH_FAILED && last != proto::WHEEL_HEALTH_FAILED) ++to_failed;
    if (last == proto::WHEEL_HEALTH_FAILED && now != proto::WHEEL_HEALTH_FAILED) ++to_ok_from_failed;
    last = now;
  }
};

TEST(MotorFailure, WeakMotorIsNotDeclaredDeadAndTheSquareIsFinished) {
  field::WorldSpec spec;
  Rig rig = make_rig();
  ASSERT_TRUE(rig.world.schedule_fault(2.0, {field::FaultKind::motor_weak, 0, 2, 0.4}).ok());
  auto scenario = server::WaypointScenario::square(rig.world);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, *scenario, {}).value();
  HealthHistory history;
  while (!scenario->finished() && rig.world.time_s() < 30.0) {
    loop.tick();
    history.observe(reported(loop, 2));
  }
  EXPECT_EQ(history.to_failed, 0) << "a weak motor still drives: it is not dead";
  ASSERT_TRUE(scenario->finished());
  for (const auto& arrival : scenario->arrivals()) EXPECT_LT(arrival.position_error_m, 0.03);
}

TEST(MotorFailure, RecoveringMotorIsFailedOnceAndRecoveredOnceWithoutFlapping) {
  Rig rig = make_rig();
  ASSERT_TRUE(rig.world.schedule_fault(2.0, {field::FaultKind::motor_open, 0, 1}).ok());
  ASSERT_TRUE(rig.world.schedule_fault(5.0, {field::FaultKind::clear, 0, 1}).ok());
  auto scenario = server::WaypointScenario::square(rig.world);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, *scenario, {}).value();
  HealthHistory history;
  double recovered_s = -1.0;
  while (!scenario->finished() && rig.world.time_s() < 30.0) {
    loop.tick();
    const int before = history.to_ok_from_failed;
    history.observe(reported(loop, 1));
    if (history.to_ok_from_failed > before && recovered_s < 0) recovered_s = rig.world.time_s();
  }
  std::printf("motor 2 recovered at %.3f s (cleared at 5.000 s)\n", recovered_s);
  EXPECT_EQ(history.to_failed, 1);
  EXPECT_EQ(history.to_ok_from_failed, 1);
  EXPECT_GT(recovered_s, 5.0);
  EXPECT_LT(recovered_s, 5.2);
  EXPECT_TRUE(scenario->finished());
}

}  // namespace
}  // namespace omni::agent
