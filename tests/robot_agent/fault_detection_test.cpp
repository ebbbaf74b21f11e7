// Fault detection as a robot team relies on it (issue #13): an open motor found within
// 50 ms on 3, 4 and 5 wheels in any motion, a second failure on a standing robot, a
// locked motor mid-drive, an encoder fault reported as such with its motor still driving,
// a failed motor held at 0 V, and speeds measured over the ticks that really passed.
// The firmware drives the Box2D world in-process through the server's tick loop.
// bench/fault_campaign runs the same faults seeded at random, 360 of them, with 1080
// healthy runs for false alarms.

#include <cmath>
#include <limits>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "field/world.hpp"
#include "kinematics/layout_analysis.hpp"
#include "kinematics/wheel_layout.hpp"
#include "server/harness/rig.hpp"
#include "server/runtime/scenario.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::agent {
namespace {

// The figures for an open motor: p99 ≤ 50 ms, max ≤ 100 ms. Each case here must
// meet the p99 figure.
constexpr double kOpenMotorBudgetS = 0.050;

field::RobotSpec robot_with(int wheels) {
  field::RobotSpec spec;
  if (wheels == 3) {
    spec.layout = kinematics::regular_layout(3, kinematics::deg_to_rad(30));
    spec.layout.contact_radius_m = 0.075;
  } else if (wheels == 5) {
    spec.layout = kinematics::regular_layout(5, kinematics::deg_to_rad(18));
  }
  return spec;
}

server::AgentRig rig_for(const field::RobotSpec& robot, std::uint64_t seed = 1) {
  server::RigOptions options;
  options.seed = seed;
  const server::RigRobot robots[] = {{robot, {0.0, 0.0, 0.4}, {}}};
  Result<server::AgentRig> rig = server::make_agent_rig(robots, options);
  EXPECT_TRUE(rig.ok()) << (rig.ok() ? "" : rig.error().message);
  return std::move(rig).value();
}

proto::WheelHealth health(const server::TickLoop& loop, int wheel) {
  const proto::AgentStatus& status = loop.outputs()[0].status();
  return wheel < status.wheel_health_size() ? status.wheel_health(wheel) : proto::WHEEL_HEALTH_OK;
}

// Runs until `wheel` reports `wanted` or `limit_s` passes; returns the sim time it did (−1:
// never). Fails the test if any other wheel reports failed or encoder-failed on the way.
double run_until(server::TickLoop& loop, const field::World& world, int wheel, proto::WheelHealth wanted,
                 double limit_s, int exempt = -1) {
  while (world.time_s() < limit_s) {
    loop.tick();
    for (int w = 0; w < world.robot(0).wheel_count; ++w) {
      const proto::WheelHealth h = health(loop, w);
      if (w != wheel && w != exempt) {
        EXPECT_TRUE(h == proto::WHEEL_HEALTH_OK || h == proto::WHEEL_HEALTH_SLIPPING)
            << "wheel " << w + 1 << " reported " << proto::WheelHealth_Name(h) << " at " << world.time_s() << " s";
      }
    }
    if (health(loop, wheel) == wanted) return world.time_s();
  }
  return -1.0;
}

struct Motion {
  const char* name;
  server::HighLevelCommand command;
};
const Motion kMotions[] = {
    {"standing", {0.0, 0.0, 0.0, 0.0, false}},
    {"cruising", {0.3, 1.2, 0.0, 0.0, false}},
    {"turning", {0.0, 0.0, 4.0, 0.0, false}},
    {"curving", {0.8, 0.0, -2.0, 0.0, false}},
};

// (vx, vy) in R from `from_s` until `until_s`, standing before and after.
class Between final : public server::Scenario {
 public:
  Between(double vx_mps, double vy_mps, double from_s, double until_s)
      : vx_(vx_mps), vy_(vy_mps), from_s_(from_s), until_s_(until_s) {}
  void command(const field::World& world, const server::ScenarioContext&, server::Requests&,
               std::span<server::HighLevelCommand> commands) override {
    const bool on = world.time_s() >= from_s_ && world.time_s() < until_s_;
    for (server::HighLevelCommand& c : commands) c = {on ? vx_ : 0.0, on ? vy_ : 0.0, 0.0, 0.0, false};
  }
  bool finished() const override { return false; }

 private:
  double vx_, vy_, from_s_, until_s_;
};

class OpenMotor : public ::testing::TestWithParam<int> {};

TEST_P(OpenMotor, EveryMotorOfTheLayoutIsFoundWithinFiftyMillisecondsInEveryMotion) {
  const int wheels = GetParam();
  double worst = 0.0;
  for (const Motion& motion : kMotions) {
    for (int wheel = 0; wheel < wheels; ++wheel) {
      SCOPED_TRACE(std::string(motion.name) + ", motor " + std::to_string(wheel + 1));
      server::AgentRig rig = rig_for(robot_with(wheels), 10 + static_cast<std::uint64_t>(wheel));
      const double fault_s = 0.7;
      ASSERT_TRUE(rig.world.schedule_fault(fault_s, {field::FaultKind::motor_open, 0, wheel}).ok());
      server::ConstantScenario scenario(motion.command);
      server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
      const double found_s = run_until(loop, rig.world, wheel, proto::WHEEL_HEALTH_FAILED, fault_s + 0.5);
      ASSERT_GE(found_s, fault_s) << "never found, or reported before it happened";
      EXPECT_LE(found_s - fault_s, kOpenMotorBudgetS);
      worst = std::max(worst, found_s - fault_s);
    }
  }
  std::printf("%d wheels: slowest open-motor detection %.0f ms\n", wheels, worst * 1000);
}

INSTANTIATE_TEST_SUITE_P(Layouts, OpenMotor, ::testing::Values(3, 4, 5),
                         [](const ::testing::TestParamInfo<int>& p) { return std::to_string(p.param) + "wheels"; });

// Robot 1 drives into robot 0 (which is told to stand) from 0.3 s at 1.5 m/s and keeps
// pushing it along the field's x axis.
class Pushed final : public server::Scenario {
 public:
  void command(const field::World& world, const server::ScenarioContext&, server::Requests&,
               std::span<server::HighLevelCommand> commands) override {
    for (server::HighLevelCommand& c : commands) c = {};
    if (commands.size() > 1 && world.time_s() > 0.3) {
      commands[1] = server::to_robot_frame(1.5, 0.0, 0.0, world.robot(1).pose_field.orientation_rad);
    }
  }
  bool finished() const override { return false; }
};

// The "or is pushed": the pushed robot's wheels are turned by the push, not by
// their motors, and its firmware fights it; an open motor is found as fast.
TEST(OpenMotor, EveryMotorOfARobotThatIsPushedIsFoundWithinFiftyMilliseconds) {
  for (int wheels : {3, 4, 5}) {
    for (int wheel = 0; wheel < wheels; ++wheel) {
      SCOPED_TRACE(std::to_string(wheels) + " wheels, motor " + std::to_string(wheel + 1));
      server::RigOptions options;
      options.seed = 40 + static_cast<std::uint64_t>(wheel);
      const server::RigRobot robots[] = {{robot_with(wheels), {0.0, 0.0, 0.4}, {}},
                                         {field::RobotSpec{}, {-0.5, 0.0, 0.0}, {}}};
      server::AgentRig rig = server::make_agent_rig(robots, options).value();
      const double fault_s = 0.8;  // pushed since about 0.45 s
      ASSERT_TRUE(rig.world.schedule_fault(fault_s, {field::FaultKind::motor_open, 0, wheel}).ok());
      Pushed scenario;
      server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
      while (rig.world.time_s() < fault_s) loop.tick();
      EXPECT_GT(std::hypot(rig.world.robot(0).velocity_field.x, rig.world.robot(0).velocity_field.y), 0.2)
          << "robot 0 is being pushed when its motor opens";
      const double found_s = run_until(loop, rig.world, wheel, proto::WHEEL_HEALTH_FAILED, fault_s + 0.5);
      ASSERT_GE(found_s, fault_s) << "never found, or reported before it happened";
      EXPECT_LE(found_s - fault_s, kOpenMotorBudgetS);
    }
  }
}

TEST(OpenMotor, ASecondFailureOnAStandingRobotIsFoundToo) {
  for (int wheels : {4, 5}) {
    SCOPED_TRACE(std::to_string(wheels) + " wheels");
    server::AgentRig rig = rig_for(robot_with(wheels));
    ASSERT_TRUE(rig.world.schedule_fault(0.5, {field::FaultKind::motor_open, 0, 0}).ok());
    ASSERT_TRUE(rig.world.schedule_fault(1.0, {field::FaultKind::motor_open, 0, 2}).ok());
    server::ConstantScenario scenario({});
    server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
    const double first = run_until(loop, rig.world, 0, proto::WHEEL_HEALTH_FAILED, 0.9, 2);
    ASSERT_GE(first, 0.5);
    EXPECT_LE(first - 0.5, kOpenMotorBudgetS);
    const double second = run_until(loop, rig.world, 2, proto::WHEEL_HEALTH_FAILED, 1.5, 0);
    ASSERT_GE(second, 1.0);
    EXPECT_LE(second - 1.0, kOpenMotorBudgetS);
    EXPECT_EQ(health(loop, 0), proto::WHEEL_HEALTH_FAILED) << "the first stays failed";
  }
}

TEST(OpenMotor, AFailedMotorIsDrivenAtZeroVoltsOnAverageWhileTheRobotDrives) {
  server::AgentRig rig = rig_for(field::RobotSpec{});
  ASSERT_TRUE(rig.world.schedule_fault(0.5, {field::FaultKind::motor_open, 0, 1}).ok());
  server::ConstantScenario scenario({0.0, 1.0, 0.0, 0.0, false});
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
  ASSERT_GE(run_until(loop, rig.world, 1, proto::WHEEL_HEALTH_FAILED, 1.0), 0.5);
  // Over the next 0.3 s the wheel rolls at ≈ 1 m/s (its back-EMF would be volts), but its
  // motor gets only the excitation: ± a fraction of a volt, averaging 0.
  double sum = 0.0, largest = 0.0;
  int ticks = 0;
  while (rig.world.time_s() < 1.3) {
    loop.tick();
    const double v = loop.outputs()[0].voltage_v(1);
    sum += v;
    largest = std::max(largest, std::abs(v));
    ++ticks;
  }
  const double rolling = std::abs(rig.world.robot(0).wheels[1].speed_radps) *
                         rig.world.robot_spec(0).motor.back_emf_constant_v_s_per_rad * rig.world.robot_spec(0).motor.gear_ratio;
  std::printf("failed motor: mean %.4f V, largest %.3f V; its back-EMF would be %.2f V\n", sum / ticks, largest, rolling);
  EXPECT_GT(rolling, 1.0) << "the wheel should be rolling";
  EXPECT_LT(std::abs(sum / ticks), 0.01);
  EXPECT_LT(largest, 0.1 * rolling);
}

// With two of four motors failed the robot can translate along one line only (without
// turning): the two working wheels' forces must cancel in torque, fᵢ = −fⱼ, so the line is
// along dᵢ − dⱼ. Its speed scale is the force there over the healthy robot's — never the
// 0 that sampling every 5° gave for four of the six pairs.
TEST(Capability, EveryTwoMotorSubsetReportsTheSpeedScaleOfItsOneTranslationLine) {
  const field::RobotSpec robot;
  const kinematics::Kinematics k = kinematics::Kinematics::create(robot.layout).value();
  for (int a = 0; a < 4; ++a) {
    for (int b = a + 1; b < 4; ++b) {
      SCOPED_TRACE("motors " + std::to_string(a + 1) + " and " + std::to_string(b + 1) + " failed");
      server::AgentRig rig = rig_for(robot);
      ASSERT_TRUE(rig.world.schedule_fault(0.1, {field::FaultKind::motor_open, 0, a}).ok());
      ASSERT_TRUE(rig.world.schedule_fault(0.1, {field::FaultKind::motor_open, 0, b}).ok());
      server::ConstantScenario scenario({});
      server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
      loop.run(0.4);
      ASSERT_EQ(health(loop, a), proto::WHEEL_HEALTH_FAILED);
      ASSERT_EQ(health(loop, b), proto::WHEEL_HEALTH_FAILED);
      const proto::Capability& capability = loop.outputs()[0].status().capability();
      ASSERT_FALSE(capability.omnidirectional());
      int working[2], m = 0;
      for (int w = 0; w < 4; ++w) {
        if (w != a && w != b) working[m++] = w;
      }
      const double ti = robot.layout.axis_angles_rad[static_cast<std::size_t>(working[0])];
      const double tj = robot.layout.axis_angles_rad[static_cast<std::size_t>(working[1])];
      // dᵢ = (−sin θᵢ, cos θᵢ)
      const double direction = std::atan2(std::cos(ti) - std::cos(tj), -std::sin(ti) + std::sin(tj));
      kinematics::WheelMask failed;
      failed.set(static_cast<std::size_t>(a));
      failed.set(static_cast<std::size_t>(b));
      const double expected =
          kinematics::effective_motor_count(k, direction, failed) / kinematics::effective_motor_count(k, direction);
      std::printf("motors %d, %d failed: line at %.1f°, speed scale %.3f\n", a + 1, b + 1, direction * 180 / std::numbers::pi,
                  capability.speed_scale());
      EXPECT_GT(expected, 0.05);
      EXPECT_NEAR(capability.speed_scale(), expected, 1e-9);
    }
  }
}

// One motor already failed, then a wheel slips: the slipping wheel cannot be left out
// (the two others alone could not drive every direction), so its torque is reduced, not
// taken away — the robot must keep driving, not go limp.
// Forward at 1 m/s, then back at 1 m/s from 1.5 s: the robot must brake and reverse.
class ForwardThenBack final : public server::Scenario {
 public:
  void command(const field::World& world, const server::ScenarioContext&, server::Requests&,
               std::span<server::HighLevelCommand> commands) override {
    commands[0] = {0.0, world.time_s() < 1.5 ? 1.0 : -1.0, 0.0, 0.0, false};
  }
  bool finished() const override { return false; }
};

TEST(Slip, WithOneMotorFailedASlipDoesNotLeaveTheRobotLimp) {
  server::AgentRig rig = rig_for(field::RobotSpec{});
  ASSERT_TRUE(rig.world.schedule_fault(0.1, {field::FaultKind::motor_open, 0, 0}).ok());
  ForwardThenBack scenario;
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
  loop.run(0.3);
  ASSERT_EQ(health(loop, 0), proto::WHEEL_HEALTH_FAILED);
  // From now on the whole floor is slippery: wheels slip as the robot accelerates.
  ASSERT_TRUE(rig.world.add_floor_patch({{-4.5, -3.0}, {4.5, 3.0}, 0.3}).ok());
  int slipping_ticks = 0;
  while (rig.world.time_s() < 3.5) {
    loop.tick();
    for (int w = 1; w < 4; ++w) slipping_ticks += health(loop, w) == proto::WHEEL_HEALTH_SLIPPING;
  }
  const double forward = rig.world.robot(0).velocity_robot.y;
  std::printf("one motor failed on a μ = 0.24 floor: %d slipping reports; forward speed 2 s after reversing %.2f m/s\n",
              slipping_ticks, forward);
  EXPECT_GT(slipping_ticks, 0) << "the floor must make a wheel slip";
  EXPECT_LT(forward, -0.2) << "the robot braked and drives back: it did not go limp (it reached -0.07 m/s when it did)";
}

TEST(LockedMotor, AMotorThatLocksMidDriveIsFoundAndTheOthersStayHealthy) {
  for (int wheels : {3, 4, 5}) {
    SCOPED_TRACE(std::to_string(wheels) + " wheels");
    server::AgentRig rig = rig_for(robot_with(wheels));
    ASSERT_TRUE(rig.world.schedule_fault(0.8, {field::FaultKind::motor_locked, 0, 1}).ok());
    server::ConstantScenario scenario({0.5, 1.0, 0.0, 0.0, false});
    server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
    const double found_s = run_until(loop, rig.world, 1, proto::WHEEL_HEALTH_FAILED, 1.8);
    ASSERT_GE(found_s, 0.8) << "a wheel that locks while the robot drives must be found";
    std::printf("%d wheels: locked motor found after %.0f ms\n", wheels, (found_s - 0.8) * 1000);
    EXPECT_LE(found_s - 0.8, 0.2);
  }
}

// Braking, a wheel whose drive direction is nearly across the motion carries little of
// the slowing force, so a lock asks little current; on 3 wheels the robot then pivots
// about it, and the other wheels do not say it should turn either. The reference does: it
// still asks the wheel for its share of the slowing motion. Each wheel, on 3, 4 and 5
// wheels, braking from 0.8 m/s along a direction 80° from its drive direction, locked
// 40 ms into the braking (it turns at about 4 rad/s then).
TEST(LockedMotor, AMotorThatLocksWhileTheRobotBrakesIsFoundBeforeTheRobotStands) {
  const double speed_mps = 0.8;
  const double stop_s = 0.7;
  const double lock_s = 0.74;
  for (int wheels : {3, 4, 5}) {
    const field::RobotSpec robot = robot_with(wheels);
    for (int wheel = 0; wheel < wheels; ++wheel) {
      SCOPED_TRACE(std::to_string(wheels) + " wheels, motor " + std::to_string(wheel + 1));
      const double theta = robot.layout.axis_angles_rad[static_cast<std::size_t>(wheel)];
      const double drive = theta + std::numbers::pi / 2;  // (−sin θ, cos θ)
      const double direction = drive + kinematics::deg_to_rad(80.0);
      server::AgentRig rig = rig_for(robot, 20 + static_cast<std::uint64_t>(wheel));
      ASSERT_TRUE(rig.world.schedule_fault(lock_s, {field::FaultKind::motor_locked, 0, wheel}).ok());
      Between scenario(speed_mps * std::cos(direction), speed_mps * std::sin(direction), 0.0, stop_s);
      server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
      const double found_s = run_until(loop, rig.world, wheel, proto::WHEEL_HEALTH_FAILED, lock_s + 0.5);
      ASSERT_GE(found_s, lock_s) << "never found, or reported before it happened";
      EXPECT_LE(found_s - lock_s, 0.1);
    }
  }
}

TEST(EncoderFault, ADeadEncoderIsAnEncoderFaultItsMotorKeepsDrivingAndTheSquareIsFinished) {
  server::AgentRig rig = rig_for(field::RobotSpec{});
  ASSERT_TRUE(rig.world.schedule_fault(2.0, {field::FaultKind::encoder_dead, 0, 2}).ok());
  auto square = server::WaypointScenario::square(rig.world);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, *square, {}).value();
  double reported_s = -1.0;
  double fastest_estimate = 0.0;
  double weakest_late_current = 1e9;
  while (!square->finished() && rig.world.time_s() < 30.0) {
    loop.tick();
    const proto::AgentStatus& status = loop.outputs()[0].status();
    EXPECT_NE(health(loop, 2), proto::WHEEL_HEALTH_FAILED) << "the motor is fine; only its encoder died";
    if (reported_s < 0 && health(loop, 2) == proto::WHEEL_HEALTH_ENCODER_FAILED) reported_s = rig.world.time_s();
    fastest_estimate = std::max(fastest_estimate, std::hypot(status.estimated_vx_mps(), status.estimated_vy_mps()));
    if (rig.world.time_s() > 3.0 && std::hypot(rig.world.robot(0).velocity_field.x, rig.world.robot(0).velocity_field.y) > 0.8) {
      weakest_late_current = std::min(weakest_late_current, std::abs(rig.world.robot(0).wheels[2].current_a));
    }
  }
  std::printf("dead encoder at 2.000 s reported at %.3f s; fastest speed estimate %.2f m/s\n", reported_s, fastest_estimate);
  ASSERT_GE(reported_s, 2.0);
  EXPECT_LE(reported_s - 2.0, 0.1);
  EXPECT_EQ(health(loop, 2), proto::WHEEL_HEALTH_ENCODER_FAILED) << "a dead encoder stays dead";
  EXPECT_LT(fastest_estimate, 1.5) << "the count jump must not become a speed spike (the square is driven at 1 m/s)";
  ASSERT_TRUE(square->finished());
  for (const auto& arrival : square->arrivals()) {
    std::printf("corner %d: %.1f mm\n", arrival.leg + 1, arrival.position_error_m * 1000);
    EXPECT_LT(arrival.position_error_m, 0.05) << "corner " << arrival.leg + 1;
  }
}

TEST(EncoderFault, AStuckEncoderOnAThreeWheelRobotIsAnEncoderFault) {
  server::AgentRig rig = rig_for(robot_with(3));
  ASSERT_TRUE(rig.world.schedule_fault(0.6, {field::FaultKind::encoder_stuck, 0, 0}).ok());
  server::ConstantScenario scenario({0.0, 1.0, 1.0, 0.0, false});
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
  const double found_s = run_until(loop, rig.world, 0, proto::WHEEL_HEALTH_ENCODER_FAILED, 1.2);
  ASSERT_GE(found_s, 0.6);
  EXPECT_LE(found_s - 0.6, 0.05);
}

// A dead encoder on a wheel that hardly turns (the robot moves nearly along its axle) looks
// like a locked motor: the wheel stands while it is driven. The locked-motor test pulses
// it; the motor's back-EMF shows that it turned, so it is the encoder that failed — the
// motor stays in use (it was switched off as locked).
TEST(EncoderFault, ADeadEncoderOnAWheelThatHardlyTurnsIsNotTakenForALockedMotor) {
  const field::RobotSpec robot = robot_with(5);
  const int wheel = 0;
  const double theta = robot.layout.axis_angles_rad[static_cast<std::size_t>(wheel)];
  int pulsed = 0;
  for (const double off_deg : {4.0, 8.0, 12.0, -4.0, -8.0, -12.0}) {
    SCOPED_TRACE(std::to_string(off_deg) + "° off the axle");
    server::AgentRig rig = rig_for(robot);
    // It dies while the robot stands (nothing to see), and the robot pulls away along the
    // axle (cos θ, sin θ) in R, a few degrees off: the wheel turns at a fraction of a
    // radian per second.
    ASSERT_TRUE(rig.world.schedule_fault(0.3, {field::FaultKind::encoder_dead, 0, wheel}).ok());
    const double direction = theta + kinematics::deg_to_rad(off_deg);
    Between scenario(1.2 * std::cos(direction), 1.2 * std::sin(direction), 0.5, 10.0);
    server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
    bool reported = false;
    while (rig.world.time_s() < 2.0) {
      loop.tick();
      EXPECT_NE(health(loop, wheel), proto::WHEEL_HEALTH_FAILED) << "at " << rig.world.time_s() << " s";
      if (health(loop, wheel) == proto::WHEEL_HEALTH_FAILED) break;
      reported = reported || health(loop, wheel) == proto::WHEEL_HEALTH_ENCODER_FAILED;
    }
    pulsed += reported;
  }
  std::printf("dead encoder reported as such in %d of 6 directions near the axle\n", pulsed);
  EXPECT_GE(pulsed, 1) << "the case this test is about never came up";
}

// Once failed, an encoder is trusted again only on its own word: the firmware's count for
// it follows the motor, and agreeing with that proves nothing. A dead or stuck encoder on
// a wheel that keeps turning stays an encoder fault, in any motion.
TEST(EncoderFault, AFailedEncoderOnATurningWheelStaysFailed) {
  for (const field::FaultKind kind : {field::FaultKind::encoder_dead, field::FaultKind::encoder_stuck}) {
    for (const Motion& motion : kMotions) {
      if (motion.command.vx_mps == 0.0 && motion.command.vy_mps == 0.0 && motion.command.omega_radps == 0.0) continue;
      SCOPED_TRACE(std::string(motion.name) + (kind == field::FaultKind::encoder_dead ? ", dead" : ", stuck"));
      server::AgentRig rig = rig_for(field::RobotSpec{});
      ASSERT_TRUE(rig.world.schedule_fault(0.5, {kind, 0, 1}).ok());
      server::ConstantScenario scenario(motion.command);
      server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
      const double found_s = run_until(loop, rig.world, 1, proto::WHEEL_HEALTH_ENCODER_FAILED, 1.0);
      ASSERT_GE(found_s, 0.5);
      int trusted_ticks = 0;
      while (rig.world.time_s() < 2.5) {
        loop.tick();
        if (health(loop, 1) != proto::WHEEL_HEALTH_ENCODER_FAILED) ++trusted_ticks;
      }
      EXPECT_EQ(trusted_ticks, 0) << "the failed encoder was trusted again";
    }
  }
}

// Sensors that read nonsense — counts jumping across the whole 64-bit range, currents of
// 1e300 A — are faults of those sensors, not of the firmware: every voltage stays finite
// and within the supply, and the encoders are reported failed. (Run under UBSan too: no
// overflow anywhere.)
TEST(EncoderFault, CountsAcrossTheWholeCounterRangeAndAbsurdCurrentsAreSensorFaultsNotACrash) {
  RobotModel model;
  Result<Controller> created = Controller::create(model, 0.001);
  ASSERT_TRUE(created.ok()) << created.error().message;
  Controller& controller = created.value();
  ControllerInput in;
  in.vy_mps = 1.0;
  for (std::uint64_t t = 1; t <= 300; ++t) {
    in.tick = t;
    in.command_issued_tick = t;
    in.applied_output_tick_plus_one = t;
    for (std::size_t w = 0; w < 4; ++w) {
      constexpr std::int64_t kWild[] = {std::numeric_limits<std::int64_t>::max(), 0,
                                        std::numeric_limits<std::int64_t>::min() / 2};
      in.encoder_counts[w] = w == 0 ? kWild[t % 3] : static_cast<std::int64_t>(t * 40);
      in.motor_current_a[w] = w == 1 ? (t % 2 ? 1e300 : -1e300) : 0.5;
    }
    const ControllerOutput& out = controller.tick(in);
    for (int w = 0; w < 4; ++w) {
      const double v = out.voltages_v[static_cast<std::size_t>(w)];
      ASSERT_TRUE(std::isfinite(v)) << "tick " << t << ", wheel " << w + 1;
      ASSERT_LE(std::abs(v), model.supply_voltage_v);
    }
    ASSERT_TRUE(std::isfinite(out.estimated_vx_mps) && std::isfinite(out.estimated_vy_mps));
  }
  EXPECT_TRUE(controller.encoder_failed().test(0)) << "a counter that jumps by 2^64 is an encoder fault";
  // Tick numbers that repeat or go back (found by the agent-datagram fuzzer: a zero time
  // span made the speeds infinite and the count step overflow).
  for (std::uint64_t t : {300u, 300u, 300u, 299u, 5u, 5u, 301u}) {
    in.tick = t;
    const ControllerOutput& out = controller.tick(in);
    for (int w = 0; w < 4; ++w) ASSERT_TRUE(std::isfinite(out.voltages_v[static_cast<std::size_t>(w)])) << "tick " << t;
    ASSERT_TRUE(std::isfinite(out.estimated_vx_mps) && std::isfinite(out.estimated_vy_mps)) << "tick " << t;
  }
}

// Forwards to another link, but loses a share of the control ticks at random: the tick
// never reaches the agent and no answer comes back (the world keeps the last voltages).
class LossyLink final : public server::AgentLink {
 public:
  LossyLink(server::AgentLink& inner, double loss, std::uint64_t seed) : inner_(inner), loss_(loss), random_(seed) {}
  void exchange(std::span<const proto::ControlTick> ticks, std::span<proto::WheelOutput> outputs,
                std::span<bool> received) override {
    if (std::uniform_real_distribution<double>(0.0, 1.0)(random_) < loss_) {
      for (bool& r : received) r = false;
      ++lost_;
      return;
    }
    inner_.exchange(ticks, outputs, received);
  }
  int lost() const { return lost_; }

 private:
  server::AgentLink& inner_;
  double loss_;
  std::mt19937_64 random_;
  int lost_ = 0;
};

TEST(LostTicks, WithOneTickInFiveLostNoMotorFailsAndTheSpeedEstimateStaysWithinFivePercent) {
  server::AgentRig rig = rig_for(field::RobotSpec{});
  LossyLink lossy(rig.link, 0.2, 99);
  server::ConstantScenario scenario({0.0, 1.0, 0.0, 0.0, false});
  server::TickLoop loop = server::TickLoop::create(rig.world, lossy, scenario, {}).value();
  double worst_error = 0.0;
  int samples = 0;
  while (rig.world.time_s() < 2.5) {
    loop.tick();
    for (int w = 0; w < 4; ++w) EXPECT_NE(health(loop, w), proto::WHEEL_HEALTH_FAILED) << "wheel " << w + 1;
    const field::RobotState& truth = rig.world.robot(0);
    const double speed = std::hypot(truth.velocity_robot.x, truth.velocity_robot.y);
    if (rig.world.time_s() > 1.0 && speed > 0.5) {
      const proto::AgentStatus& status = loop.outputs()[0].status();
      const double estimate = std::hypot(status.estimated_vx_mps(), status.estimated_vy_mps());
      worst_error = std::max(worst_error, std::abs(estimate - speed) / speed);
      ++samples;
    }
  }
  std::printf("%d of %llu ticks lost; worst speed-estimate error %.1f %% over %d ticks\n", lossy.lost(),
              static_cast<unsigned long long>(loop.control_tick()), worst_error * 100, samples);
  EXPECT_GT(lossy.lost(), 400);
  ASSERT_GT(samples, 500);
  EXPECT_LE(worst_error, 0.05);
  const double speed = std::hypot(rig.world.robot(0).velocity_robot.x, rig.world.robot(0).velocity_robot.y);
  EXPECT_NEAR(speed, 1.0, 0.05) << "the robot drives as commanded";
}

}  // namespace
}  // namespace omni::agent
