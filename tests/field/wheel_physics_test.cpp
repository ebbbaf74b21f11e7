// The per-wheel motor and traction model against the paper's mathematics and the
// physics it must reproduce: no-slip acceleration a = C_α f, slip past the critical
// torque, the §8 back-EMF voltage ramp, dead, locked and weak motors.

#include <cmath>
#include <cstdio>
#include <numbers>

#include <Eigen/LU>
#include <gtest/gtest.h>

#include "field/world.hpp"
#include "kinematics/kinematics.hpp"
#include "kinematics/layout_analysis.hpp"
#include "kinematics/static_loads.hpp"
#include "tests/field/field_test_support.hpp"

namespace omni::field {
namespace {

using kinematics::WheelVector;
using testing::make_world;
using testing::single_robot;

// Predicted no-slip traction forces for wheel torques τ: each wheel obeys
// J ω̇ᵢ = τᵢ − r fᵢ and rolls, r ω̇ᵢ = (D a)ᵢ with a = C_α f, so
// f = (I + (J/r²) D C_α)⁻¹ τ / r — the paper's D C_α (§3) coupling the wheels through the chassis.
WheelVector predicted_traction(const kinematics::Kinematics& k, const RobotSpec& spec, const WheelVector& torque_nm) {
  const double r = spec.layout.wheel_radius_m;
  const double j = spec.wheel_inertia_kg_m2 + spec.motor.rotor_inertia_kg_m2 * spec.motor.gear_ratio * spec.motor.gear_ratio;
  const int n = k.wheel_count();
  const Eigen::MatrixXd system = Eigen::MatrixXd::Identity(n, n) + (j / (r * r)) * Eigen::MatrixXd(k.speed_increment_coupling());
  return system.partialPivLu().solve(Eigen::VectorXd(torque_nm / r));
}

class GentleVoltages : public ::testing::TestWithParam<int> {};

TEST_P(GentleVoltages, AccelerationMatchesForceCouplingWithoutSlip) {
  RobotSpec spec = GetParam() == 3 ? testing::three_wheel_robot() : RobotSpec{};
  spec.roller_friction = 0.0;  // the paper's ideal rollers (§1: "slide frictionless")
  const kinematics::Kinematics k = kinematics::Kinematics::create(spec.layout).value();
  World world = make_world(single_robot(spec, {0.0, 0.0, 0.3}));

  // Gentle voltages for a mixed forward/sideways/turning acceleration.
  const WheelVector pattern = k.forces(kinematics::BodyVector(0.4, 1.0, 0.3));
  RobotCommand command;
  for (int i = 0; i < k.wheel_count(); ++i) command.voltages_v[static_cast<std::size_t>(i)] = 0.6 * pattern(i) / pattern.cwiseAbs().maxCoeff();
  ASSERT_TRUE(world.set_command(0, command).ok());

  const double kt = testing::wheel_torque_constant(spec);
  const double ke = testing::wheel_back_emf_constant(spec);
  const double h = world.step_s();
  double worst_error = 0.0;
  double initial_acceleration = 0.0;
  int compared = 0;
  double largest_residual = 0.0;
  for (int step = 0; step < 300; ++step) {
    const RobotState before = world.robot(0);
    world.step();
    const RobotState& after = world.robot(0);
    // Measured acceleration in R (ax, ay, R·ω̇), rotating the field-frame change into R at mid-step.
    const double psi = 0.5 * (before.pose_field.orientation_rad + after.pose_field.orientation_rad) - std::numbers::pi / 2;
    const double dvx = after.velocity_field.x - before.velocity_field.x;
    const double dvy = after.velocity_field.y - before.velocity_field.y;
    const kinematics::BodyVector measured(
        (std::cos(psi) * dvx + std::sin(psi) * dvy) / h, (-std::sin(psi) * dvx + std::cos(psi) * dvy) / h,
        spec.layout.contact_radius_m * (after.omega_radps - before.omega_radps) / h);
    // Expected: motor torques at mid-step wheel speeds (back-EMF), then a = C_α f.
    WheelVector torque(k.wheel_count());
    for (int i = 0; i < k.wheel_count(); ++i) {
      const auto w = static_cast<std::size_t>(i);
      const double omega = 0.5 * (before.wheels[w].speed_radps + after.wheels[w].speed_radps);
      // The driver applies the command in whole PWM steps: the terminal voltage it reports.
      torque(i) = kt * (after.wheels[w].voltage_v - ke * omega) / spec.motor.winding_resistance_ohm -
                  spec.bearing_damping_nm_s_per_rad * omega;
    }
    const kinematics::BodyVector expected = k.acceleration(predicted_traction(k, spec, torque));
    // While the robot accelerates (back-EMF makes the acceleration decay towards a steady
    // speed; near zero a relative error says nothing).
    if (step == 0) initial_acceleration = expected.norm();
    if (expected.norm() > 0.3 * initial_acceleration) {
      worst_error = std::max(worst_error, (measured - expected).norm() / expected.norm());
      ++compared;
    }
    const WheelVector m = testing::rim_speeds(after, spec.layout.wheel_radius_m);
    if (step > 10) largest_residual = std::max(largest_residual, k.slip_residual_norm(m) / m.norm());
  }
  EXPECT_GT(compared, 50);
  EXPECT_LT(worst_error, 0.02);
  EXPECT_LT(largest_residual, 1e-4);
  for (int i = 0; i < k.wheel_count(); ++i) EXPECT_LT(std::abs(world.robot(0).wheels[static_cast<std::size_t>(i)].slip_mps), 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Robots, GentleVoltages, ::testing::Values(4, 3),
                         [](const ::testing::TestParamInfo<int>& param_info) {
                           return std::to_string(param_info.param) + "wheels";
                         });

// Voltages along the forward minimum-norm allocation, scaled to peak volts.
RobotCommand forward_voltages(const kinematics::Kinematics& k, double peak_v) {
  const WheelVector pattern = k.forces(kinematics::BodyVector(0.0, 1.0, 0.0));
  RobotCommand command;
  for (int i = 0; i < k.wheel_count(); ++i) command.voltages_v[static_cast<std::size_t>(i)] = peak_v * pattern(i) / pattern.cwiseAbs().maxCoeff();
  return command;
}

TEST(WheelSlip, FullVoltageFromStandstillSpinsTheWheels) {
  const RobotSpec spec;
  const kinematics::Kinematics k = kinematics::Kinematics::create(spec.layout).value();
  World world = make_world(single_robot(spec, {0.0, 0.0, 0.0}));
  ASSERT_TRUE(world.set_command(0, forward_voltages(k, spec.motor.supply_voltage_v)).ok());
  double max_acceleration = 0.0;
  double max_residual = 0.0;
  double max_slip = 0.0;
  Vec2 previous = world.robot(0).velocity_field;
  for (int step = 0; step < 200; ++step) {
    world.step();
    const RobotState& s = world.robot(0);
    max_acceleration = std::max(max_acceleration, testing::norm({s.velocity_field.x - previous.x, s.velocity_field.y - previous.y}) / world.step_s());
    previous = s.velocity_field;
    max_residual = std::max(max_residual, k.slip_residual_norm(testing::rim_speeds(s, spec.layout.wheel_radius_m)));
    for (int i = 0; i < 4; ++i) max_slip = std::max(max_slip, std::abs(s.wheels[static_cast<std::size_t>(i)].slip_mps));
  }
  // Total floor friction bounds the acceleration: |a| ≤ (μ Σ Nᵢ + μ_roller Σ Nᵢ)/M = (μ + μ_r) g.
  EXPECT_LE(max_acceleration, (spec.drive_friction + spec.roller_friction) * 9.81 * 1.01);
  EXPECT_GT(max_slip, 0.5);       // wheels spin well past the ground speed
  EXPECT_GT(max_residual, 0.05);  // the §9 consistency test sees it
}

TEST(WheelSlip, BackEmfCompensatingRampIsFasterThanConstantVoltageAndDoesNotSlip) {
  // §8: find the largest voltage that does not slip from standstill (V₀); then keep the
  // effective voltage at V₀ by adding each wheel's back-EMF (V = V₀ + E). The motor torque
  // stays at the critical value, so the robot gains speed linearly instead of levelling off.
  RobotSpec spec;
  spec.load_transfer = false;
  const kinematics::Kinematics k = kinematics::Kinematics::create(spec.layout).value();
  const double ke = testing::wheel_back_emf_constant(spec);

  auto run = [&](double v0, bool compensate, double* max_slip) {
    World world = make_world(single_robot(spec, {-3.0, 0.0, 0.0}));
    const RobotCommand base = forward_voltages(k, v0);
    *max_slip = 0.0;
    for (int step = 0; step < 400; ++step) {
      RobotCommand command = base;
      if (compensate) {
        for (int i = 0; i < 4; ++i) command.voltages_v[static_cast<std::size_t>(i)] += ke * world.robot(0).wheels[static_cast<std::size_t>(i)].speed_radps;
      }
      EXPECT_TRUE(world.set_command(0, command).ok());
      world.step();
      for (int i = 0; i < 4; ++i) *max_slip = std::max(*max_slip, std::abs(world.robot(0).wheels[static_cast<std::size_t>(i)].slip_mps));
    }
    return testing::norm(world.robot(0).velocity_field);
  };

  // The slip-free voltage from standstill, found as the paper suggests: increase until it slips.
  double v0 = 0.0;
  for (double candidate = 0.1; candidate < 6.0; candidate += 0.1) {
    double slip = 0.0;
    World world = make_world(single_robot(spec));
    ASSERT_TRUE(world.set_command(0, forward_voltages(k, candidate)).ok());
    for (int step = 0; step < 20; ++step) {
      world.step();
      for (int i = 0; i < 4; ++i) slip = std::max(slip, std::abs(world.robot(0).wheels[static_cast<std::size_t>(i)].slip_mps));
    }
    if (slip > 1e-3) break;
    v0 = candidate;
  }
  ASSERT_GT(v0, 0.2);
  v0 *= 0.8;  // a margin below the measured limit, as one would on a real robot
  double constant_slip = 0.0;
  double ramp_slip = 0.0;
  const double constant_speed = run(v0, false, &constant_slip);
  const double ramp_speed = run(v0, true, &ramp_slip);
  EXPECT_LT(constant_slip, 1e-3);
  EXPECT_LT(ramp_slip, 1e-3);
  EXPECT_GT(ramp_speed, 1.3 * constant_speed) << "ramp " << ramp_speed << " m/s, constant " << constant_speed << " m/s";
}

TEST(MotorFaults, OpenMotorRollsPassivelyWithZeroCurrent) {
  const RobotSpec spec;
  World world = make_world(single_robot(spec, {-2.0, 0.0, 0.0}));
  const testing::WheelSpeedDriver driver(spec);
  for (int step = 0; step < 500; ++step) {
    ASSERT_TRUE(world.set_command(0, driver.command(world.robot(0), 0.0, 0.8, 0.0)).ok());
    world.step();
  }
  ASSERT_TRUE(world.apply_fault({FaultKind::motor_open, 0, 0}).ok());
  double largest_current = 0.0;
  double largest_slip = 0.0;
  for (int step = 0; step < 300; ++step) {
    ASSERT_TRUE(world.set_command(0, driver.command(world.robot(0), 0.0, 0.8, 0.0)).ok());
    world.step();
    largest_current = std::max(largest_current, std::abs(world.robot(0).wheels[0].current_a));
    largest_current = std::max(largest_current, std::abs(world.sensors(0).motor_current_a[0]));
    largest_slip = std::max(largest_slip, std::abs(world.robot(0).wheels[0].slip_mps));
  }
  EXPECT_EQ(largest_current, 0.0);
  EXPECT_TRUE(world.robot(0).wheels[0].faults.motor_open);
  // The wheel keeps turning with the floor (it rolls, it is not stopped) and barely slips.
  EXPECT_GT(std::abs(world.robot(0).wheels[0].speed_radps), 5.0);
  EXPECT_LT(largest_slip, 0.01);
}

TEST(MotorFaults, LockedWheelDragsOnTheFloor) {
  const RobotSpec spec;
  World world = make_world(single_robot(spec, {-2.0, 0.0, 0.0}));
  world.place_ball({3, 2});
  // Push the robot forward by giving it a speed, then lock wheel 1 with all motors off.
  const testing::WheelSpeedDriver driver(spec);
  for (int step = 0; step < 500; ++step) {
    ASSERT_TRUE(world.set_command(0, driver.command(world.robot(0), 0.0, 1.0, 0.0)).ok());
    world.step();
  }
  ASSERT_TRUE(world.apply_fault({FaultKind::motor_locked, 0, 0}).ok());
  ASSERT_TRUE(world.set_command(0, RobotCommand{}).ok());
  world.step();
  const WheelState& wheel = world.robot(0).wheels[0];
  EXPECT_EQ(wheel.speed_radps, 0.0);
  EXPECT_GT(std::abs(wheel.slip_mps), 0.1);
  // Kinetic friction at its limit, opposing the contact's motion along the drive direction.
  EXPECT_NEAR(std::abs(wheel.traction_n), spec.drive_friction * wheel.normal_load_n, 1e-6);
  EXPECT_LT(wheel.traction_n * wheel.slip_mps, 0.0);
}

TEST(MotorFaults, WeakMotorGivesProportionallyLessTorque) {
  auto first_step_traction = [](double scale) {
    const RobotSpec spec;
    World world = make_world(single_robot(spec));
    if (scale < 1.0) {
      EXPECT_TRUE(world.apply_fault({FaultKind::motor_weak, 0, 1, scale}).ok());
    }
    RobotCommand command;
    command.voltages_v[1] = 0.5;
    EXPECT_TRUE(world.set_command(0, command).ok());
    world.step();
    return world.robot(0).wheels[1].traction_n;
  };
  const double healthy = first_step_traction(1.0);
  ASSERT_GT(std::abs(healthy), 0.1);
  EXPECT_NEAR(first_step_traction(0.5) / healthy, 0.5, 0.01);
  EXPECT_NEAR(first_step_traction(0.25) / healthy, 0.25, 0.01);
}

TEST(MotorModel, CurrentFollowsOhmsLawWithBackEmfAndIsLimited) {
  const RobotSpec spec;
  World world = make_world(single_robot(spec));
  RobotCommand command;
  command.voltages_v[0] = spec.motor.supply_voltage_v;
  ASSERT_TRUE(world.set_command(0, command).ok());
  world.step();
  // 24 V at standstill would be 25.5 A; the driver limits it to 9 A.
  EXPECT_NEAR(std::abs(world.robot(0).wheels[0].current_a), spec.motor.current_limit_a, 1e-9);
  command.voltages_v[0] = 100.0;  // clamped to the supply
  ASSERT_TRUE(world.set_command(0, command).ok());
  world.step();
  EXPECT_EQ(world.robot(0).wheels[0].voltage_v, spec.motor.supply_voltage_v);
  command.voltages_v[0] = 0.3;
  ASSERT_TRUE(world.set_command(0, command).ok());
  for (int step = 0; step < 50; ++step) world.step();
  const WheelState& w = world.robot(0).wheels[0];
  // 0.3 V is not a whole PWM step: the driver applies the nearest one.
  EXPECT_EQ(w.voltage_v, pwm_voltage(spec.motor, pwm_duty(spec.motor, 0.3)));
  EXPECT_NEAR(w.current_a, (w.voltage_v - testing::wheel_back_emf_constant(spec) * w.speed_radps) / spec.motor.winding_resistance_ohm, 1e-9);
}

TEST(MotorModel, TheDriverAppliesWholePwmStepsAndTheirVoltageRoundTrips) {
  MotorSpec motor;
  const double step = motor.supply_voltage_v / motor.pwm_steps;
  EXPECT_EQ(pwm_duty(motor, 0.0), 0);
  EXPECT_EQ(pwm_duty(motor, motor.supply_voltage_v), motor.pwm_steps);
  EXPECT_EQ(pwm_duty(motor, -100.0), -motor.pwm_steps);  // clamped to the supply
  EXPECT_EQ(pwm_duty(motor, 10.4 * step), 10);
  EXPECT_EQ(pwm_duty(motor, -10.6 * step), -11);
  // A logged duty gives back exactly the voltage the driver applied (re-simulation).
  for (std::int32_t duty = -motor.pwm_steps; duty <= motor.pwm_steps; duty += 7) {
    EXPECT_EQ(pwm_duty(motor, pwm_voltage(motor, duty)), duty);
  }
  motor.pwm_steps = 0;
  EXPECT_FALSE(motor.validate().ok());
  motor.pwm_steps = 255;
  motor.supply_voltage_v = 12.0;
  EXPECT_EQ(pwm_voltage(motor, 255), 12.0);
}

TEST(NormalLoads, StaticLoadsCarryTheWeightAndBalance) {
  const RobotSpec spec;
  World world = make_world(single_robot(spec));
  world.step();
  const RobotState& s = world.robot(0);
  double total = 0.0;
  double moment_x = 0.0;
  double moment_y = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double n = s.wheels[static_cast<std::size_t>(i)].normal_load_n;
    const double theta = spec.layout.axis_angles_rad[static_cast<std::size_t>(i)];
    total += n;
    moment_x += n * spec.layout.contact_radius_m * std::cos(theta);
    moment_y += n * spec.layout.contact_radius_m * std::sin(theta);
  }
  EXPECT_NEAR(total, spec.layout.mass_kg * 9.81, 1e-9);
  EXPECT_NEAR(moment_x, 0.0, 1e-9);
  EXPECT_NEAR(moment_y, 0.0, 1e-9);
  // The asymmetric robot's front wheels (at 31°, closer to the x axis) carry more.
  EXPECT_GT(s.wheels[0].normal_load_n, s.wheels[2].normal_load_n);
}

double total_load(const RobotState& state) {
  double sum = 0.0;
  for (int i = 0; i < state.wheel_count; ++i) sum += state.wheels[static_cast<std::size_t>(i)].normal_load_n;
  return sum;
}

TEST(NormalLoads, AWallImpactAt6MetresPerSecondKeepsEveryLoadPositiveAndTheirSumTheWeight) {
  RobotSpec spec;
  WorldSpec world_spec = single_robot(spec, {-1.0, 1.5, 0.0});  // facing +x (beside the goal), 5.8 m from the end wall
  World world = make_world(world_spec);
  const double weight = spec.layout.mass_kg * 9.81;
  // Drive it at the end wall as hard as it goes, and on into it.
  const testing::WheelSpeedDriver driver(spec);
  double lightest = 1e9, heaviest_sum = 0.0, lightest_sum = 1e9, fastest = 0.0;
  for (int step = 0; step < 2500; ++step) {
    ASSERT_TRUE(world.set_command(0, driver.command(world.robot(0), 0.0, 6.0, 0.0, 5.0, 24.0)).ok());
    world.step();
    const RobotState& s = world.robot(0);
    fastest = std::max(fastest, s.velocity_field.x);
    for (int i = 0; i < s.wheel_count; ++i) lightest = std::min(lightest, s.wheels[static_cast<std::size_t>(i)].normal_load_n);
    heaviest_sum = std::max(heaviest_sum, total_load(s));
    lightest_sum = std::min(lightest_sum, total_load(s));
  }
  std::printf("wall impact at %.2f m/s: total load %.3f … %.3f N (M g = %.3f N), lightest wheel %.3f N\n", fastest,
              lightest_sum, heaviest_sum, weight, lightest);
  EXPECT_GT(fastest, 5.5) << "the robot must reach the wall fast";
  EXPECT_LT(world.robot(0).pose_field.x_m, world.field().length_m / 2 + world.field().boundary_width_m) << "stopped by the wall";
  EXPECT_LT(lightest, 1.0) << "the impact must unload a wheel nearly to zero";
  EXPECT_GE(lightest, 0.0);
  EXPECT_NEAR(heaviest_sum, weight, 1e-6 * weight);
  EXPECT_NEAR(lightest_sum, weight, 1e-6 * weight);
}

TEST(NormalLoads, ACircleShiftsLoadOutwardsAndASpinInPlaceShiftsNone) {
  RobotSpec spec;
  const testing::WheelSpeedDriver driver(spec);
  // Driving a circle in R: v = (0.3, 0.5) m/s, ω = 2 rad/s; the centripetal acceleration
  // ω × v = (−ω vy, ω vx) shifts load away from the centre, as the statics give it.
  World world = make_world(single_robot(spec, {0.0, 0.0, 0.0}));
  for (int step = 0; step < 2000; ++step) {
    ASSERT_TRUE(world.set_command(0, driver.command(world.robot(0), 0.3, 0.5, 2.0)).ok());
    world.step();
  }
  const RobotState& s = world.robot(0);
  const double a_x = -s.omega_radps * s.velocity_robot.y, a_y = s.omega_radps * s.velocity_robot.x;
  const double m = spec.layout.mass_kg, h = spec.centre_of_mass_height_m;
  const WheelVector expected =
      kinematics::static_load_distribution(spec.layout) * Eigen::Vector3d(m * 9.81, -m * h * a_x, -m * h * a_y);
  const WheelVector at_rest = kinematics::static_load_distribution(spec.layout) * Eigen::Vector3d(m * 9.81, 0.0, 0.0);
  for (int i = 0; i < 4; ++i) {
    const double load = s.wheels[static_cast<std::size_t>(i)].normal_load_n;
    EXPECT_NEAR(load, expected(i), 0.05 * std::abs(expected(i) - at_rest(i)) + 0.02) << "wheel " << i + 1;
  }
  EXPECT_GT((expected - at_rest).cwiseAbs().maxCoeff(), 0.2) << "the circle must shift load measurably";
  // Spinning in place at 8 rad/s: the centre does not accelerate, the loads stay static.
  World spin = make_world(single_robot(spec, {0.0, 0.0, 0.0}));
  double worst = 0.0;
  for (int step = 0; step < 1500; ++step) {
    ASSERT_TRUE(spin.set_command(0, driver.command(spin.robot(0), 0.0, 0.0, 8.0)).ok());
    spin.step();
    if (step < 500) continue;
    for (int i = 0; i < 4; ++i) {
      worst = std::max(worst, std::abs(spin.robot(0).wheels[static_cast<std::size_t>(i)].normal_load_n - at_rest(i)));
    }
  }
  EXPECT_LT(worst, 0.1) << "N";
}

TEST(NormalLoads, AccelerationShiftsLoadToTheRear) {
  RobotSpec spec;
  spec.load_transfer = true;
  const kinematics::Kinematics k = kinematics::Kinematics::create(spec.layout).value();
  World world = make_world(single_robot(spec, {-3.0, 0.0, 0.0}));
  const double front_static = [&] { world.step(); return world.robot(0).wheels[0].normal_load_n; }();
  for (int step = 0; step < 60; ++step) {
    ASSERT_TRUE(world.set_command(0, forward_voltages(k, 2.0)).ok());  // fresh, as firmware sends it
    world.step();
  }
  // Accelerating forward (+y in R): front wheels 1, 2 lose load, rear wheels 3, 4 gain it.
  EXPECT_LT(world.robot(0).wheels[0].normal_load_n, front_static - 0.2);
}

TEST(Sensors, EncodersAndGyroMeasureTheTruthWithinResolution) {
  const RobotSpec spec;
  World world = make_world(single_robot(spec));
  const testing::WheelSpeedDriver driver(spec);
  double sum_gyro_error = 0.0;
  const double count_speed = 2 * std::numbers::pi / (spec.encoder.counts_per_motor_rev * spec.motor.gear_ratio) / world.step_s();
  for (int step = 0; step < 1000; ++step) {
    ASSERT_TRUE(world.set_command(0, driver.command(world.robot(0), 0.3, 0.5, 2.0)).ok());
    world.step();
    for (int i = 0; i < 4; ++i) {
      // One count per step is 0.46 rad/s at the wheel; noise adds about as much again.
      EXPECT_NEAR(world.encoder_speed_radps(0, i),
                  world.robot(0).wheels[static_cast<std::size_t>(i)].speed_radps, 4.0 * count_speed);
    }
    sum_gyro_error += world.sensors(0).gyro_radps - world.robot(0).omega_radps;
  }
  EXPECT_NEAR(world.robot(0).omega_radps, 2.0, 0.1);
  EXPECT_LT(std::abs(sum_gyro_error / 1000), 0.002);  // zero-mean noise
}

}  // namespace
}  // namespace omni::field
