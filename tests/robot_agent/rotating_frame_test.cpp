// Motion in the rotating frame (issue #13). A robot told at every vision frame, in its own
// frame R, to cross the field while it turns must drive straight: the firmware sees from
// two commands that the team holds the velocity fixed in the field and turns the held
// command on at −ω between frames; the reference's turn with the frame is free of the
// acceleration ramp; the feed-forward carries ω × v; the integral turns with the field.
// And a velocity held in R while turning (a circle) must be followed in R.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "field/world.hpp"
#include "server/harness/rig.hpp"
#include "server/runtime/scenario.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::agent {
namespace {

// At every vision frame: the field-frame velocity (vx, vy) in the robot's frame at that
// frame's heading, and the yaw rate ω. What a vision-based team sends to cross the field
// while it turns.
class StraightWhileTurning final : public server::Scenario {
 public:
  StraightWhileTurning(double vx_field, double vy_field, double omega) : vx_(vx_field), vy_(vy_field), omega_(omega) {}
  void command(const field::World& world, const server::ScenarioContext& context, server::Requests& requests,
               std::span<server::HighLevelCommand> commands) override {
    (void)requests;
    (void)context;
    commands[0] = server::to_robot_frame(vx_, vy_, omega_, world.robot(0).pose_field.orientation_rad);
  }
  bool finished() const override { return false; }

 private:
  double vx_, vy_, omega_;
};

struct Drift {
  double lateral_m = 0.0;  ///< largest distance from the straight line
  double travelled_m = 0.0;
};

// Drives along +x in F at 1 m/s while turning at omega, until 2.7 m are covered (after a
// 0.5 s start at rest), and measures the largest distance from the line y = y0.
Drift drift_while_turning(double omega, int wheels = 4) {
  field::RobotSpec robot;
  if (wheels == 3) robot.layout = kinematics::regular_layout(3, std::numbers::pi / 6);
  if (wheels == 5) robot.layout = kinematics::regular_layout(5, std::numbers::pi / 10);
  const server::RigRobot robots[] = {{robot, {-3.0, 0.0, 0.0}, {}}};
  server::AgentRig rig = server::make_agent_rig(robots).value();
  StraightWhileTurning scenario(1.0, 0.0, omega);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
  const field::Pose start = rig.world.robot(0).pose_field;
  Drift drift;
  while (rig.world.time_s() < 6.0) {
    loop.tick();
    const field::Pose& p = rig.world.robot(0).pose_field;
    drift.travelled_m = p.x_m - start.x_m;
    drift.lateral_m = std::max(drift.lateral_m, std::abs(p.y_m - start.y_m));
    if (drift.travelled_m >= 2.7) break;
  }
  return drift;
}

TEST(RotatingFrame, DrivingStraightWhileTurningAtThreeRadiansPerSecondDriftsAtMostTwentyMillimetres) {
  const Drift d = drift_while_turning(3.0);
  std::printf("ω = 3 rad/s: %.1f mm off the line over %.2f m\n", d.lateral_m * 1000, d.travelled_m);
  ASSERT_GE(d.travelled_m, 2.7) << "the robot must cover the distance";
  EXPECT_LE(d.lateral_m, 0.020);
}

TEST(RotatingFrame, DrivingStraightWhileTurningAtSixRadiansPerSecondDriftsAtMostSixtyMillimetres) {
  const Drift d = drift_while_turning(6.0);
  std::printf("ω = 6 rad/s: %.1f mm off the line over %.2f m\n", d.lateral_m * 1000, d.travelled_m);
  ASSERT_GE(d.travelled_m, 2.7);
  EXPECT_LE(d.lateral_m, 0.060);
}

TEST(RotatingFrame, ThreeAndFiveWheelRobotsDriveStraightWhileTurningToo) {
  for (int wheels : {3, 5}) {
    const Drift d = drift_while_turning(3.0, wheels);
    std::printf("%d wheels, ω = 3 rad/s: %.1f mm off the line over %.2f m\n", wheels, d.lateral_m * 1000, d.travelled_m);
    ASSERT_GE(d.travelled_m, 2.7) << wheels << " wheels";
    EXPECT_LE(d.lateral_m, 0.020) << wheels << " wheels";
  }
}

// vy = 1 m/s with ω = 3 rad/s in frame R, held by the firmware: the velocity in the
// robot's frame (what the robot is told) and the turn rate must settle within 2 % of the
// command. (The circle needs ω·v = 3 m/s² of centripetal force, at the edge of the grip
// the firmware allows itself: ω once stayed 2.3 % low there.)
TEST(RotatingFrame, ARobotFrameVelocityWithTurningSettlesWithinTwoPercent) {
  const server::RigRobot robots[] = {{field::RobotSpec{}, {0.0, 0.0, 0.0}, {}}};
  server::AgentRig r = server::make_agent_rig(robots).value();
  server::ConstantScenario scenario({0.0, 1.0, 3.0, 0.0, false});
  server::TickLoop loop = server::TickLoop::create(r.world, r.link, scenario, {}).value();
  double worst_speed = 0.0, worst_sideways = 0.0, worst_turn = 0.0;
  while (r.world.time_s() < 2.0) {
    loop.tick();
    if (r.world.time_s() < 1.0) continue;  // settling
    const field::RobotState& s = r.world.robot(0);
    worst_speed = std::max(worst_speed, std::abs(s.velocity_robot.y - 1.0));
    worst_sideways = std::max(worst_sideways, std::abs(s.velocity_robot.x));
    worst_turn = std::max(worst_turn, std::abs(s.omega_radps - 3.0) / 3.0);
  }
  std::printf("vy 1 m/s with ω 3 rad/s after 1 s: forward error %.3f m/s, sideways %.3f m/s, turn rate %.2f %%\n",
              worst_speed, worst_sideways, 100.0 * worst_turn);
  EXPECT_LE(worst_speed, 0.02);
  EXPECT_LE(worst_sideways, 0.02);
  EXPECT_LE(worst_turn, 0.02);
}

}  // namespace
}  // namespace omni::agent

namespace omni::agent {
namespace {


struct BrakingRun {
  double deceleration_mps2 = 0.0;  ///< between 90 % and 10 % of the start speed
  double worst_slip_mps = 0.0;
};

// Drives forward at 2 m/s, then is told to stop; the deceleration between 90 % and 10 % of
// the start speed (the PI's last approach to standstill is not braking).
BrakingRun brake_from_two_metres_per_second(const field::RobotSpec& spec, std::uint64_t seed = 1) {
  const server::RigRobot robots[] = {{spec, {-3.5, 1.0, 0.0}, {}}};
  server::RigOptions options;
  options.seed = seed;
  server::AgentRig rig = server::make_agent_rig(robots, options).value();
  server::DriveThenStop scenario(2.0, 2.0);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, {}).value();
  loop.run(2.0);
  const double start_speed = std::hypot(rig.world.robot(0).velocity_field.x, rig.world.robot(0).velocity_field.y);
  EXPECT_NEAR(start_speed, 2.0, 0.05);
  BrakingRun run;
  double at_90 = -1.0, at_10 = -1.0;
  while (rig.world.time_s() < 3.5 && at_10 < 0) {
    loop.tick();
    const field::RobotState& s = rig.world.robot(0);
    for (int w = 0; w < s.wheel_count; ++w) {
      run.worst_slip_mps = std::max(run.worst_slip_mps, std::abs(s.wheels[static_cast<std::size_t>(w)].slip_mps));
    }
    const double speed = std::hypot(s.velocity_field.x, s.velocity_field.y);
    if (at_90 < 0 && speed < 0.9 * start_speed) at_90 = rig.world.time_s();
    if (at_10 < 0 && speed < 0.1 * start_speed) at_10 = rig.world.time_s();
  }
  EXPECT_GT(at_10, 0.0);
  run.deceleration_mps2 = 0.8 * start_speed / (at_10 - at_90);
  std::printf("%d wheels braking from %.2f m/s: 90 %% → 10 %% in %.3f s, %.2f m/s², largest contact slip %.3f m/s\n",
              spec.layout.wheel_count(), start_speed, at_10 - at_90, run.deceleration_mps2, run.worst_slip_mps);
  return run;
}

// §7 carried through: braking from 2 m/s harder than the driving ramp (3 m/s²), without a
// wheel slipping — the asymmetric robot's forces evened out over its wheels' μNᵢ at the
// loads of the deceleration the grip allows. Issue #13's goal: 5.5 m/s². (It braked at
// 5.41 while each motor's back-EMF was cancelled at the window's speed, 0.4 rad/s faster
// than the wheel by then: a current that drove against the braking.)
TEST(Braking, FromTwoMetresPerSecondTheRobotBrakesHarderThanItsDrivingRampWithoutSlip) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {  // the sensors' noise
    SCOPED_TRACE(seed);
    const BrakingRun run = brake_from_two_metres_per_second(field::RobotSpec{}, seed);
    EXPECT_GE(run.deceleration_mps2, 5.5);
    EXPECT_LT(run.worst_slip_mps, 0.05) << "no wheel slips (a rolling wheel's contact creeps a few cm/s at most)";
  }
}

// A kernel of two dimensions: the regular 5-wheel robot braked at 2.8 m/s² while the
// even-out stopped with two wheels carrying it all. Its front wheel drives sideways, so
// forward braking rests on four wheels at |cos θ| 0.95 and 0.59: about 4.1 m/s² with 0.9
// of the grip at most.
TEST(Braking, TheFiveWheelRobotSharesItsBrakingOverFourWheels) {
  const server::NamedRobot five = server::benchmark_robots()[2];
  ASSERT_EQ(five.spec.layout.wheel_count(), 5);
  const BrakingRun run = brake_from_two_metres_per_second(five.spec);
  EXPECT_GE(run.deceleration_mps2, 3.5);
  EXPECT_LT(run.worst_slip_mps, 0.05);
}

}  // namespace
}  // namespace omni::agent
