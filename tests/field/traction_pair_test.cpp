// solve_traction_pair and solve_traction_four are the world's fast paths: two robots'
// traction solves interleaved, and four robots in the lanes of 256-bit vectors (on a
// processor with AVX). Each robot must come out exactly as solve_traction leaves it alone
// (the pinned state hashes depend on it), whether all roll, some slip, a wheel is locked
// or carries no load, or they differ in wheel count.

#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <span>
#include <string>

#include <gtest/gtest.h>

#include "core/cpu.hpp"
#include "field/detail/wheel_model.hpp"
#include "tests/field/field_test_support.hpp"

namespace omni::field::detail {
namespace {

constexpr double kSolveStep_s = 0.001;

struct RobotCase {
  DriveModel model;
  std::array<WheelRuntime, kinematics::kMaxWheels> wheels{};
  TractionCache cache;
  ChassisVelocity velocity;
};

// A robot mid-manoeuvre: wheel speeds and voltages of its own, loads shifted by an
// acceleration, last step's impulses as the warm start; `spin` rad/s on wheel 0 makes it slip.
// Without the spin its wheels roll with the chassis (each wheel's speed is its contact
// point's along its drive direction) under gentle voltages: the all-at-once drive solve.
// `adjust` changes the wheels (a fault) before the loads and motors are stepped.
RobotCase make_case(const RobotSpec& spec, double phase, double spin,
                    const std::function<void(RobotCase&)>& adjust = nullptr) {
  RobotCase c;
  c.model = make_drive_model(spec);
  c.velocity = {0.4 * std::sin(phase), 1.1 * std::cos(phase), 2.0 * std::sin(3.0 * phase)};
  for (int i = 0; i < c.model.wheel_count; ++i) {
    WheelRuntime& w = c.wheels[static_cast<std::size_t>(i)];
    const WheelGeometry& g = c.model.wheels[static_cast<std::size_t>(i)];
    const double rim_mps = (c.velocity.vx_mps - c.velocity.omega_radps * g.contact_robot.y) * g.drive_robot.x +
                           (c.velocity.vy_mps + c.velocity.omega_radps * g.contact_robot.x) * g.drive_robot.y;
    w.speed_radps = rim_mps / c.model.wheel_radius_m + (i == 0 ? spin : 0.0);
    w.voltage_v = w.speed_radps * c.model.motor.back_emf_constant_v_s_per_rad * c.model.motor.gear_ratio +
                  0.3 * std::cos(1.3 * phase + i);
    w.drive_impulse_ns = 0.0002 * std::sin(2.0 * phase + i);
    w.roller_impulse_ns = 0.0001 * std::cos(phase - i);
  }
  if (adjust) adjust(c);
  const std::span<WheelRuntime> wheels(c.wheels.data(), static_cast<std::size_t>(c.model.wheel_count));
  update_normal_loads(c.model, wheels, {0.5 * std::cos(phase), -0.5 * std::sin(phase)});
  step_motors(c.model, wheels, kSolveStep_s);
  if (adjust) adjust(c);  // a load set here stays (update_normal_loads set the others)
  return c;
}

// Whether a robot's first round takes the all-at-once drive solve (every impulse within
// its friction limit afterwards, none at it) — for checking the cases reach both paths.
bool rolls(RobotCase c) {
  const std::span<WheelRuntime> wheels(c.wheels.data(), static_cast<std::size_t>(c.model.wheel_count));
  solve_traction(c.model, wheels, c.cache, c.velocity, kSolveStep_s, 1);
  for (int i = 0; i < c.model.wheel_count; ++i) {
    const WheelRuntime& w = c.wheels[static_cast<std::size_t>(i)];
    if (std::abs(w.drive_impulse_ns) >= c.model.drive_friction * w.friction_scale * w.normal_n * kSolveStep_s) return false;
  }
  return true;
}

void expect_same_bits(const RobotCase& alone, const RobotCase& paired, const ChassisVelocity& alone_velocity) {
  auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  EXPECT_TRUE(same(alone_velocity.vx_mps, paired.velocity.vx_mps));
  EXPECT_TRUE(same(alone_velocity.vy_mps, paired.velocity.vy_mps));
  EXPECT_TRUE(same(alone_velocity.omega_radps, paired.velocity.omega_radps));
  for (int i = 0; i < alone.model.wheel_count; ++i) {
    const WheelRuntime& a = alone.wheels[static_cast<std::size_t>(i)];
    const WheelRuntime& b = paired.wheels[static_cast<std::size_t>(i)];
    EXPECT_TRUE(same(a.speed_radps, b.speed_radps)) << "wheel " << i;
    EXPECT_TRUE(same(a.drive_impulse_ns, b.drive_impulse_ns)) << "wheel " << i;
    EXPECT_TRUE(same(a.roller_impulse_ns, b.roller_impulse_ns)) << "wheel " << i;
  }
}

void check_pair(const RobotSpec& first_spec, double first_spin, const RobotSpec& second_spec, double second_spin) {
  for (double phase = 0.0; phase < 6.0; phase += 0.37) {
    RobotCase first_alone = make_case(first_spec, phase, first_spin);
    RobotCase second_alone = make_case(second_spec, phase + 1.0, second_spin);
    RobotCase first_paired = first_alone;
    RobotCase second_paired = second_alone;
    for (int iterations : {1, 2, 4}) {
      const ChassisVelocity v1 = solve_traction(
          first_alone.model, std::span(first_alone.wheels.data(), static_cast<std::size_t>(first_alone.model.wheel_count)),
          first_alone.cache, first_alone.velocity, kSolveStep_s, iterations);
      const ChassisVelocity v2 = solve_traction(
          second_alone.model,
          std::span(second_alone.wheels.data(), static_cast<std::size_t>(second_alone.model.wheel_count)),
          second_alone.cache, second_alone.velocity, kSolveStep_s, iterations);
      TractionProblem p1{&first_paired.model,
                         std::span(first_paired.wheels.data(), static_cast<std::size_t>(first_paired.model.wheel_count)),
                         &first_paired.cache, first_paired.velocity};
      TractionProblem p2{&second_paired.model,
                         std::span(second_paired.wheels.data(), static_cast<std::size_t>(second_paired.model.wheel_count)),
                         &second_paired.cache, second_paired.velocity};
      solve_traction_pair(p1, p2, kSolveStep_s, iterations);
      first_paired.velocity = p1.velocity;
      second_paired.velocity = p2.velocity;
      expect_same_bits(first_alone, first_paired, v1);
      expect_same_bits(second_alone, second_paired, v2);
      first_alone.velocity = v1;  // the next solve goes on from here, as the paired one does
      second_alone.velocity = v2;
    }
  }
}

std::span<WheelRuntime> wheels_of(RobotCase& c) {
  return std::span(c.wheels.data(), static_cast<std::size_t>(c.model.wheel_count));
}

// Four robots solved together (solve_traction_four, or its vector form directly) against
// each alone, over several solves that go on from each other.
void check_four(const std::array<RobotCase, 4>& start, bool vector_form) {
  std::array<RobotCase, 4> alone = start;
  std::array<RobotCase, 4> together = start;
  for (int iterations : {1, 2, 4, 2}) {
    std::array<ChassisVelocity, 4> velocities;
    for (std::size_t r = 0; r < 4; ++r) {
      velocities[r] = solve_traction(alone[r].model, wheels_of(alone[r]), alone[r].cache, alone[r].velocity, kSolveStep_s,
                                     iterations);
    }
    std::array<TractionProblem, 4> problems;
    for (std::size_t r = 0; r < 4; ++r) {
      problems[r] = {&together[r].model, wheels_of(together[r]), &together[r].cache, together[r].velocity};
    }
    const std::array<TractionProblem*, 4> four{&problems[0], &problems[1], &problems[2], &problems[3]};
    if (vector_form) {
      solve_traction_four_avx(four, kSolveStep_s, iterations);
    } else {
      solve_traction_four(four, kSolveStep_s, iterations);
    }
    for (std::size_t r = 0; r < 4; ++r) {
      together[r].velocity = problems[r].velocity;
      SCOPED_TRACE("robot " + std::to_string(r) + ", " + std::to_string(iterations) + " iterations");
      expect_same_bits(alone[r], together[r], velocities[r]);
      alone[r].velocity = velocities[r];
    }
  }
}

// Four robots of one spec at spread phases, with the given spins (≠ 0: wheel 0 slips).
std::array<RobotCase, 4> four_cases(const RobotSpec& spec, double phase, std::array<double, 4> spins,
                                    const std::function<void(RobotCase&)>& adjust_third = nullptr) {
  return {make_case(spec, phase, spins[0]), make_case(spec, phase + 1.1, spins[1]),
          make_case(spec, phase + 2.3, spins[2], adjust_third), make_case(spec, phase + 3.7, spins[3])};
}

TEST(TractionFour, FourRobotsInVectorLanesComeOutAsEachAlone) {
  if (!cpu_has_avx()) GTEST_SKIP() << "this processor has no AVX: solve_traction_four solves them as two pairs";
  const std::array<std::array<double, 4>, 5> spins{{{0.0, 0.0, 0.0, 0.0},  // all roll
                                                     {300.0, -300.0, 300.0, -300.0},  // all slip
                                                     {300.0, 0.0, 0.0, 0.0},  // the lanes part
                                                     {0.0, -300.0, 0.0, 300.0},
                                                     {0.0, 0.0, 300.0, 0.0}}};
  for (const RobotSpec& spec : {RobotSpec{}, testing::three_wheel_robot(), testing::five_wheel_robot()}) {
    for (const auto& s : spins) {
      for (double phase = 0.0; phase < 6.0; phase += 0.83) check_four(four_cases(spec, phase, s), true);
    }
  }
}

TEST(TractionFour, ALockedMotorAndAnUnloadedWheelInOneLaneComeOutAsAlone) {
  if (!cpu_has_avx()) GTEST_SKIP() << "this processor has no AVX";
  auto locked = [](RobotCase& c) { c.wheels[1].faults.motor_locked = true; };
  // No load: its limits are ±0, so its impulses are clamped to a signed zero.
  auto unloaded = [](RobotCase& c) { c.wheels[2].normal_n = 0.0; };
  for (double phase = 0.0; phase < 6.0; phase += 0.83) {
    check_four(four_cases(RobotSpec{}, phase, {0.0, 300.0, 0.0, 0.0}, locked), true);
    check_four(four_cases(RobotSpec{}, phase, {0.0, 0.0, 300.0, 0.0}, unloaded), true);
  }
}

TEST(TractionFour, FourOfDifferentWheelCountsComeOutAsEachAlone) {
  // solve_traction_four takes these as two pairs (on any processor).
  for (double phase = 0.0; phase < 6.0; phase += 0.83) {
    check_four({make_case(RobotSpec{}, phase, 300.0), make_case(testing::three_wheel_robot(), phase + 1.0, 0.0),
                make_case(RobotSpec{}, phase + 2.0, 0.0), make_case(testing::five_wheel_robot(), phase + 3.0, -300.0)},
               false);
    check_four(four_cases(RobotSpec{}, phase, {0.0, 300.0, 0.0, -300.0}), false);
  }
}

TEST(TractionPair, TwoRollingRobotsComeOutAsEachAlone) { check_pair(RobotSpec{}, 0.0, RobotSpec{}, 0.0); }

TEST(TractionPair, ASlippingRobotBesideARollingOneComeOutAsEachAlone) {
  check_pair(RobotSpec{}, 300.0, RobotSpec{}, 0.0);
  check_pair(RobotSpec{}, 0.0, RobotSpec{}, -300.0);
  check_pair(RobotSpec{}, 300.0, RobotSpec{}, -300.0);
}

TEST(TractionPair, RobotsOfDifferentWheelCountsComeOutAsEachAlone) {
  check_pair(testing::three_wheel_robot(), 0.0, RobotSpec{}, 300.0);
  check_pair(testing::five_wheel_robot(), 300.0, testing::three_wheel_robot(), 0.0);
}

TEST(TractionPair, TheCasesReachBothPathsOfTheSolve) {
  // Without the spin every robot rolls; with it most slip (at some phases the motor's
  // electrical damping makes the wheel stiff enough to be stopped within the grip).
  int phases = 0;
  int four_slip = 0;
  int five_slip = 0;
  for (double phase = 0.0; phase < 6.0; phase += 0.37) {
    ++phases;
    EXPECT_TRUE(rolls(make_case(RobotSpec{}, phase, 0.0))) << phase;
    EXPECT_TRUE(rolls(make_case(testing::three_wheel_robot(), phase, 0.0))) << phase;
    four_slip += rolls(make_case(RobotSpec{}, phase, 300.0)) ? 0 : 1;
    five_slip += rolls(make_case(testing::five_wheel_robot(), phase, 300.0)) ? 0 : 1;
  }
  EXPECT_GE(2 * four_slip, phases);
  EXPECT_GE(2 * five_slip, phases);
}

}  // namespace
}  // namespace omni::field::detail
