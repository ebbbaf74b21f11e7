// The world as a whole: determinism, faults and their schedule, floor patches,
// placement, and spec validation.

#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/helper_thread.hpp"
#include "core/hex.hpp"
#include "field/world.hpp"
#include "tests/field/field_test_support.hpp"

namespace omni::field {
namespace {

using ::testing::HasSubstr;
using testing::make_world;

WorldSpec busy_world(std::uint64_t seed) {
  WorldSpec spec;
  spec.seed = seed;
  for (int i = 0; i < 6; ++i) {
    spec.robots.push_back({i % 2 ? testing::three_wheel_robot() : RobotSpec{}, {-2.0 + 0.8 * i, 0.3 * i, 0.5 * i}, true});
  }
  spec.ball_position_field = {0.2, 0.1};
  return spec;
}

// Deterministic, robot-dependent voltages that push robots into each other and the ball.
void drive_for(World& world, int steps, int first_step = 0) {
  for (int step = first_step; step < first_step + steps; ++step) {
    for (int r = 0; r < world.robot_count(); ++r) {
      RobotCommand command;
      for (int i = 0; i < world.robot(r).wheel_count; ++i) {
        command.voltages_v[static_cast<std::size_t>(i)] = 6.0 * std::sin(0.003 * step + r + 1.7 * i);
      }
      command.kick_speed_mps = (step % 700 == 0) ? 4.0 : 0.0;
      command.dribbler_on = r % 2 == 0;
      ASSERT_TRUE(world.set_command(r, command).ok());
    }
    world.step();
  }
}

TEST(Determinism, SameSeedAndInputsGiveTheSameStateHashAfterTenSeconds) {
  World a = make_world(busy_world(7));
  World b = make_world(busy_world(7));
  drive_for(a, 10000);
  drive_for(b, 10000);
  EXPECT_EQ(a.state_hash(), b.state_hash());
  EXPECT_DOUBLE_EQ(a.time_s(), 10.0);
  // The robots really moved (the hash covers something that changed).
  World idle = make_world(busy_world(7));
  EXPECT_NE(a.state_hash(), idle.state_hash());
}

// The golden hash of a fixed scene (as Box2D keeps one for its own): six robots of two
// layouts, the ball, kicks, the dribbler and collisions for 3 s. Not derived from
// anything: it records what the physics did when it was pinned. A commit that changes the
// physics on purpose updates it and says why; any other change must leave it alone.
TEST(Determinism, TheFixedSceneEndsOnItsGoldenStateHash) {
  World world = make_world(busy_world(5));
  drive_for(world, 3000);
  EXPECT_EQ(hex16(world.state_hash()), "31e8a02793a3e57e");
}

// A world that runs half of its robots' wheel models and sensors on a helper thread ends
// where the same world ends alone, bit for bit: seven robots of three layouts (so the cut
// between the threads falls between robots of different kinds, wherever it moves), a
// slippery patch, a dead motor and a lifted wheel, collisions, kicks and the dribbler.
TEST(SharedSteps, AWorldThatSharesItsStepsWithAHelperThreadEndsBitForBitAsAlone) {
  WorldSpec spec = busy_world(5);
  spec.robots.push_back({testing::five_wheel_robot(), {1.5, -1.5, 2.0}, true});
  HelperThread::Options every_step_shared;
  every_step_shared.trial = std::chrono::microseconds(0);  // no trials of one thread: every step shared
  HelperThread helper(every_step_shared);
  World alone = make_world(spec);
  World shared = make_world(spec);
  shared.share_steps_with(&helper);
  for (World* world : {&alone, &shared}) {
    ASSERT_TRUE(world->add_floor_patch({{-1.0, -1.0}, {0.5, 0.5}, 0.3}).ok());
    ASSERT_TRUE(world->schedule_fault(0.5, {FaultKind::motor_open, 2, 1}).ok());
    ASSERT_TRUE(world->schedule_fault(1.0, {FaultKind::wheel_lifted, 6, 3}).ok());
  }
  for (int step = 0; step < 3000; ++step) {
    drive_for(alone, 1, step);
    drive_for(shared, 1, step);
    for (int r = 0; r < alone.robot_count(); ++r) {
      ASSERT_EQ(alone.sensors(r).encoder_counts, shared.sensors(r).encoder_counts) << "robot " << r << ", step " << step;
      ASSERT_EQ(alone.sensors(r).gyro_radps, shared.sensors(r).gyro_radps) << "robot " << r << ", step " << step;
    }
    ASSERT_EQ(alone.state_hash(), shared.state_hash()) << "step " << step;
  }
  // The robots really moved, so the comparison compared something; the helper did its half.
  EXPECT_NE(alone.state_hash(), make_world(spec).state_hash());
  EXPECT_EQ(helper.shared_pieces(), 2u * 3000u) << "the wheel models and the sensors of every step";
}

TEST(Determinism, DifferentSeedChangesSensorNoiseButNotPhysics) {
  World a = make_world(busy_world(1));
  World b = make_world(busy_world(2));
  drive_for(a, 2000);
  drive_for(b, 2000);
  EXPECT_EQ(a.state_hash(), b.state_hash());
  int differing = 0;
  for (int r = 0; r < a.robot_count(); ++r) {
    differing += a.sensors(r).gyro_radps != b.sensors(r).gyro_radps;
    for (int i = 0; i < a.robot(r).wheel_count; ++i) {
      differing += a.sensors(r).motor_current_a[static_cast<std::size_t>(i)] != b.sensors(r).motor_current_a[static_cast<std::size_t>(i)];
    }
  }
  EXPECT_GT(differing, 10);
}

TEST(Faults, ScheduledFaultTakesEffectAtItsTimeAndIsReported) {
  World world = make_world(testing::single_robot());
  ASSERT_TRUE(world.schedule_fault(0.5, {FaultKind::motor_open, 0, 2}).ok());
  ASSERT_TRUE(world.schedule_fault(0.25, {FaultKind::motor_weak, 0, 1, 0.5}).ok());
  int open_tick = -1;
  int weak_tick = -1;
  for (int step = 0; step < 1000; ++step) {
    world.step();
    for (const FieldEvent& event : world.events()) {
      if (event.kind != FieldEvent::Kind::fault_applied) continue;
      if (event.fault == FaultKind::motor_open) open_tick = static_cast<int>(event.tick);
      if (event.fault == FaultKind::motor_weak) weak_tick = static_cast<int>(event.tick);
    }
  }
  EXPECT_EQ(weak_tick, 250);
  EXPECT_EQ(open_tick, 500);
  EXPECT_TRUE(world.robot(0).wheels[2].faults.motor_open);
  EXPECT_EQ(world.robot(0).wheels[1].faults.torque_scale, 0.5);
  ASSERT_TRUE(world.apply_fault({FaultKind::clear, 0, 2}).ok());
  EXPECT_FALSE(world.robot(0).wheels[2].faults.any());
}

// A real motor driver stops when its firmware falls silent: after motor_timeout_s without a
// command the world cuts the robot's motors to 0 V, once, and says so; a command revives them.
TEST(MotorTimeout, ASilentRobotsMotorsAreCutAfterTheTimeoutAndACommandRevivesThem) {
  WorldSpec spec = testing::single_robot();
  spec.motor_timeout_s = 0.05;
  World world = make_world(spec);
  RobotCommand drive;
  for (int i = 0; i < world.robot(0).wheel_count; ++i) drive.voltages_v[static_cast<std::size_t>(i)] = i % 2 ? 8.0 : -8.0;
  ASSERT_TRUE(world.set_command(0, drive).ok());
  const auto timeout_steps = static_cast<int>(std::lround(spec.motor_timeout_s / spec.step_s));
  int events = 0;
  int cut_at = -1;
  for (int step = 0; step < 3 * timeout_steps; ++step) {
    world.step();
    for (const FieldEvent& e : world.events()) {
      if (e.kind != FieldEvent::Kind::motor_timeout) continue;
      ++events;
      EXPECT_EQ(e.robot, 0);
      if (cut_at < 0) cut_at = step;
    }
  }
  EXPECT_EQ(events, 1) << "reported once per silence";
  EXPECT_EQ(cut_at, timeout_steps);
  EXPECT_TRUE(world.robot(0).motors_timed_out);
  for (int i = 0; i < world.robot(0).wheel_count; ++i) {
    EXPECT_EQ(world.robot(0).wheels[static_cast<std::size_t>(i)].voltage_v, 0.0) << "wheel " << i + 1;
  }
  ASSERT_TRUE(world.set_command(0, drive).ok());
  EXPECT_FALSE(world.robot(0).motors_timed_out);
  world.step();
  EXPECT_NE(world.robot(0).wheels[0].voltage_v, 0.0);
}

TEST(MotorTimeout, AStoppedDriverStopsTheRobotInsteadOfLettingItDriveOn) {
  World world = make_world(testing::single_robot());
  RobotCommand drive;
  // The same voltage on every wheel turns the robot on the spot: it keeps spinning while
  // the voltages hold, and stops once they are cut.
  for (int i = 0; i < world.robot(0).wheel_count; ++i) drive.voltages_v[static_cast<std::size_t>(i)] = 6.0;
  ASSERT_TRUE(world.set_command(0, drive).ok());
  for (int step = 0; step < 40; ++step) world.step();
  EXPECT_GT(std::abs(world.robot(0).omega_radps), 1.0) << "spinning while the command is fresh";
  for (int step = 0; step < 1000; ++step) world.step();
  EXPECT_LT(std::abs(world.robot(0).omega_radps), 0.05) << "a second after the last command";
}

TEST(Faults, BadFaultsAreRejectedWithReasons) {
  World world = make_world(testing::single_robot());
  EXPECT_THAT(world.apply_fault({FaultKind::motor_open, 3, 0}).error().message, HasSubstr("no robot 3"));
  EXPECT_THAT(world.apply_fault({FaultKind::motor_open, 0, 4}).error().message, HasSubstr("wheels 1 to 4, not 5"));
  EXPECT_THAT(world.apply_fault({FaultKind::motor_weak, 0, 0, 1.5}).error().message, HasSubstr("outside [0, 1]"));
  for (int step = 0; step < 10; ++step) world.step();
  EXPECT_THAT(world.schedule_fault(0.001, {FaultKind::motor_open, 0, 0}).error().message, HasSubstr("in the past"));
}

TEST(Faults, EncoderDeadReadsZeroAndStuckKeepsItsCount) {
  const RobotSpec spec;
  World world = make_world(testing::single_robot(spec));
  const testing::WheelSpeedDriver driver(spec);
  for (int step = 0; step < 300; ++step) {
    ASSERT_TRUE(world.set_command(0, driver.command(world.robot(0), 0, 0.5, 0)).ok());
    world.step();
  }
  ASSERT_TRUE(world.apply_fault({FaultKind::encoder_dead, 0, 0}).ok());
  ASSERT_TRUE(world.apply_fault({FaultKind::encoder_stuck, 0, 1}).ok());
  world.step();
  const std::int64_t stuck = world.sensors(0).encoder_counts[1];
  for (int step = 0; step < 100; ++step) {
    ASSERT_TRUE(world.set_command(0, driver.command(world.robot(0), 0, 0.5, 0)).ok());
    world.step();
    EXPECT_EQ(world.sensors(0).encoder_counts[0], 0);
    EXPECT_EQ(world.encoder_speed_radps(0, 0), 0.0);
    EXPECT_EQ(world.sensors(0).encoder_counts[1], stuck);
  }
  EXPECT_GT(std::abs(world.robot(0).wheels[0].speed_radps), 5.0);  // the wheel still turns
  EXPECT_GT(std::abs(world.encoder_speed_radps(0, 2)), 5.0);  // healthy encoders still count
}

TEST(Faults, LiftedWheelCarriesNoLoadAndTheOthersCarryTheRobot) {
  World world = make_world(testing::single_robot());
  ASSERT_TRUE(world.apply_fault({FaultKind::wheel_lifted, 0, 3}).ok());
  world.step();
  double total = 0.0;
  for (int i = 0; i < 4; ++i) total += world.robot(0).wheels[static_cast<std::size_t>(i)].normal_load_n;
  EXPECT_EQ(world.robot(0).wheels[3].normal_load_n, 0.0);
  EXPECT_NEAR(total, 2.5 * 9.81, 1e-9);
  // A lifted wheel spins freely under voltage: no traction.
  RobotCommand command;
  command.voltages_v[3] = 3.0;
  ASSERT_TRUE(world.set_command(0, command).ok());
  for (int step = 0; step < 50; ++step) world.step();
  EXPECT_EQ(world.robot(0).wheels[3].traction_n, 0.0);
  EXPECT_GT(world.robot(0).wheels[3].speed_radps, 20.0);
  EXPECT_LT(testing::norm(world.robot(0).velocity_field), 1e-3);
}

TEST(FloorPatch, SlipperyPatchLimitsTraction) {
  const RobotSpec spec;
  World world = make_world(testing::single_robot(spec));
  ASSERT_TRUE(world.add_floor_patch({{-1, -1}, {1, 1}, 0.1}).ok());
  RobotCommand command;
  command.voltages_v[0] = 6.0;
  ASSERT_TRUE(world.set_command(0, command).ok());
  world.step();
  const WheelState& w = world.robot(0).wheels[0];
  EXPECT_NEAR(std::abs(w.traction_n), 0.1 * spec.drive_friction * w.normal_load_n, 1e-9);
  EXPECT_THAT(world.add_floor_patch({{1, 1}, {0, 0}, 0.5}).error().message, HasSubstr("min corner"));
  EXPECT_THAT(world.add_floor_patch({{0, 0}, {1, 1}, -1}).error().message, HasSubstr(">= 0"));
}

TEST(Placement, TeleportAndAbsentRobots) {
  WorldSpec spec = testing::single_robot();
  spec.robots.push_back({RobotSpec{}, {1.0, 1.0, 0.0}, false});
  World world = make_world(spec);
  EXPECT_FALSE(world.robot(1).present);
  ASSERT_TRUE(world.place_robot(0, {2.0, -1.0, 1.0}).ok());
  world.step();
  EXPECT_NEAR(world.robot(0).pose_field.x_m, 2.0, 1e-4);
  EXPECT_NEAR(world.robot(0).pose_field.y_m, -1.0, 1e-4);
  EXPECT_NEAR(world.robot(0).pose_field.orientation_rad, 1.0, 1e-4);
  ASSERT_TRUE(world.set_robot_present(1, true, {-1.0, 0.5, 0.0}).ok());
  world.step();
  EXPECT_TRUE(world.robot(1).present);
  EXPECT_NEAR(world.robot(1).pose_field.x_m, -1.0, 1e-4);
  world.place_ball({1.5, 1.5}, {0.5, 0.0});
  world.step();
  EXPECT_NEAR(world.ball().position_field.x, 1.5005, 1e-4);
}

TEST(Commands, NonFiniteCommandsAreRejectedAndIgnored) {
  World world = make_world(testing::single_robot());
  RobotCommand command;
  command.voltages_v[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(world.set_command(0, command).error().message, HasSubstr("wheel 3 is not finite"));
  EXPECT_THAT(world.set_command(5, RobotCommand{}).error().message, HasSubstr("no such robot"));
  world.step();
  EXPECT_EQ(world.robot(0).wheels[2].voltage_v, 0.0);
}

TEST(Specs, InvalidSpecsAreRejectedWithClearErrors) {
  auto error_of = [](const WorldSpec& spec) {
    const Result<World> world = World::create(spec);
    return world.ok() ? std::string("<accepted>") : world.error().message;
  };
  RobotSpec robot;
  robot.layout.mass_kg = -2.5;
  EXPECT_THAT(error_of(testing::single_robot(robot)), HasSubstr("mass M [kg] = -2.5"));
  robot = {};
  robot.layout.contact_radius_m = 0.12;
  EXPECT_THAT(error_of(testing::single_robot(robot)), HasSubstr("outside the chassis"));
  robot = {};
  robot.drive_friction = -0.1;
  EXPECT_THAT(error_of(testing::single_robot(robot)), HasSubstr("drive_friction = -0.1"));
  robot = {};
  robot.motor.winding_resistance_ohm = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(error_of(testing::single_robot(robot)), HasSubstr("winding_resistance_ohm = nan, must be a finite number"));
  robot = {};
  robot.layout.axis_angles_rad = {0.0, 0.2, 0.4};  // all wheels on one side
  EXPECT_THAT(error_of(testing::single_robot(robot)), HasSubstr("support polygon"));
  WorldSpec spec;
  spec.field.goal_depth_m = 0.5;
  EXPECT_THAT(error_of(spec), HasSubstr("goal_depth_m"));
  spec = {};
  spec.field.length_m = -9;
  EXPECT_THAT(error_of(spec), HasSubstr("length_m = -9"));
  spec = {};
  spec.ball.wall_restitution = 1.5;
  EXPECT_THAT(error_of(spec), HasSubstr("at most 1"));
  spec = {};
  spec.motor_timeout_s = 0.0;
  EXPECT_THAT(error_of(spec), HasSubstr("motor_timeout_s = 0, must be in [step_s, 10] s"));
  spec.motor_timeout_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(error_of(spec), HasSubstr("motor_timeout_s = nan"));
  spec = testing::single_robot();
  spec.robots[0].pose_field.x_m = std::numeric_limits<double>::infinity();
  EXPECT_THAT(error_of(spec), HasSubstr("robot 0: starting pose"));
  EXPECT_TRUE(FieldSpec::division_a().validate().ok());
}

TEST(FieldSpec, DivisionsFollowTheRules) {
  const FieldSpec b = FieldSpec::division_b();
  EXPECT_EQ(b.length_m, 9.0);
  EXPECT_EQ(b.width_m, 6.0);
  EXPECT_EQ(b.goal_width_m, 1.0);
  const FieldSpec a = FieldSpec::division_a();
  EXPECT_EQ(a.length_m, 12.0);
  EXPECT_EQ(a.goal_width_m, 1.8);
  EXPECT_TRUE(b.inside_defense_area({-4.2, 0.5}, -1));
  EXPECT_FALSE(b.inside_defense_area({-3.2, 0.5}, -1));
  EXPECT_TRUE(b.inside_playing_area({4.5, 3.0}));
  EXPECT_FALSE(b.inside_playing_area({4.6, 0.0}));
}

// The accelerometer reads the centre of mass's acceleration in the field, along R's axes:
// exactly so without noise and bias, for a robot that speeds up and turns.
TEST(Accelerometer, ReadsTheCentreOfMassAccelerationInTheRobotsAxes) {
  RobotSpec spec;
  spec.accelerometer_noise_mps2 = 0.0;
  spec.accelerometer_bias_mps2 = 0.0;
  World world = make_world(testing::single_robot(spec, {0.0, 0.0, 0.7}));
  const testing::WheelSpeedDriver driver(spec);
  double largest = 0.0;
  for (int step = 0; step < 800; ++step) {
    const Vec2 before = world.robot(0).velocity_field;
    ASSERT_TRUE(world.set_command(0, driver.command(world.robot(0), 0.3, 1.2, 2.0)).ok());
    world.step();
    const RobotState& r = world.robot(0);
    const double h = world.step_s();
    const double ax = (r.velocity_field.x - before.x) / h;
    const double ay = (r.velocity_field.y - before.y) / h;
    // Frame R: y forward along the heading ψ, x to its right (docs/frames.md).
    const double psi = r.pose_field.orientation_rad;
    const Vec2 expected{ax * std::sin(psi) - ay * std::cos(psi), ax * std::cos(psi) + ay * std::sin(psi)};
    EXPECT_NEAR(world.sensors(0).accelerometer_mps2.x, expected.x, 1e-6 + 1e-6 * std::abs(expected.x)) << "step " << step;
    EXPECT_NEAR(world.sensors(0).accelerometer_mps2.y, expected.y, 1e-6 + 1e-6 * std::abs(expected.y)) << "step " << step;
    largest = std::max(largest, std::hypot(expected.x, expected.y));
  }
  EXPECT_GT(largest, 1.0) << "the robot really accelerated";
}

// Standing still, each robot's accelerometer reads its own constant bias plus white noise
// of the specified spread; the biases spread as specified across robots; and the other
// sensors read the same with or without it (its own noise stream).
TEST(Accelerometer, HasASeededBiasPerRobotAndNoiseOfTheSpecifiedSpreadAndLeavesTheOtherSensorsAlone) {
  RobotSpec spec;
  spec.accelerometer_noise_mps2 = 0.05;
  spec.accelerometer_bias_mps2 = 0.08;
  RobotSpec quiet = spec;
  quiet.accelerometer_noise_mps2 = 0.0;
  quiet.accelerometer_bias_mps2 = 0.0;
  std::vector<double> biases;
  for (std::uint64_t seed = 1; seed <= 24; ++seed) {
    WorldSpec noisy_world = testing::single_robot(spec);
    noisy_world.seed = seed;
    WorldSpec quiet_world = testing::single_robot(quiet);
    quiet_world.seed = seed;
    World noisy = make_world(noisy_world);
    World calm = make_world(quiet_world);
    double sum = 0.0;
    double sum_sq = 0.0;
    constexpr int kSteps = 1000;
    for (int step = 0; step < kSteps; ++step) {
      noisy.step();
      calm.step();
      const double reading = noisy.sensors(0).accelerometer_mps2.x - calm.sensors(0).accelerometer_mps2.x;
      sum += reading;
      sum_sq += reading * reading;
      ASSERT_EQ(noisy.sensors(0).gyro_radps, calm.sensors(0).gyro_radps) << "seed " << seed << " step " << step;
      ASSERT_EQ(noisy.sensors(0).encoder_counts[0], calm.sensors(0).encoder_counts[0]);
    }
    const double mean = sum / kSteps;
    const double spread = std::sqrt(sum_sq / kSteps - mean * mean);
    EXPECT_NEAR(spread, spec.accelerometer_noise_mps2, 0.1 * spec.accelerometer_noise_mps2) << "seed " << seed;
    biases.push_back(mean);
  }
  double sum_sq = 0.0;
  for (double b : biases) sum_sq += b * b;
  const double bias_spread = std::sqrt(sum_sq / static_cast<double>(biases.size()));
  EXPECT_GT(bias_spread, 0.5 * spec.accelerometer_bias_mps2);
  EXPECT_LT(bias_spread, 1.6 * spec.accelerometer_bias_mps2);
}

}  // namespace
}  // namespace omni::field
