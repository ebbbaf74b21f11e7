#pragma once
// The simulated robot: chassis, drive motors, wheels, traction, sensors, kicker and
// dribbler. Every default names its source or derivation.

#include <algorithm>
#include <cstdint>

#include "core/exact_math.hpp"
#include "core/result.hpp"
#include "kinematics/wheel_layout.hpp"

namespace omni::field {

/// A brushed/brushless DC drive motor with gearbox, as seen from its terminals
/// (per-phase-equivalent model: V = R i + k_e ω_motor, τ_motor = k_t i).
/// Defaults: a 50 W-class flat brushless motor of the kind SSL teams use (Maxon EC 45
/// flat 50 W, 24 V winding: k_t ≈ 36 mN·m/A, R ≈ 0.94 Ω — values as given in issue #3,
/// which match that datasheet class), a 3.3 : 1 spur gear, a 9 A driver current limit.
struct MotorSpec {
  double torque_constant_nm_per_a = 0.036;  ///< k_t at the motor shaft
  /// k_e at the motor shaft [V·s/rad]; equals k_t in SI units for an ideal motor.
  double back_emf_constant_v_s_per_rad = 0.036;
  double winding_resistance_ohm = 0.94;
  double supply_voltage_v = 24.0;   ///< commands are clamped to ±this
  double gear_ratio = 3.3;          ///< motor revolutions per wheel revolution
  double current_limit_a = 9.0;     ///< the motor driver's limit, |i| ≤ this
  /// Rotor inertia [kg·m²] at the motor shaft: 92.5 g·cm², EC 45 flat datasheet class.
  double rotor_inertia_kg_m2 = 92.5e-7;
  /// The motor driver's PWM resolution: duty steps from 0 to the full supply voltage (a
  /// 12-bit timer). The terminal voltage is a whole number of steps, as on a real driver;
  /// match logs record the duty, so a re-simulation applies exactly the same voltage.
  int pwm_steps = 4096;
  Status validate() const;
};

/// The PWM duty (−pwm_steps … +pwm_steps) a driver sets for `voltage_v` (clamped to
/// ±supply, rounded to the nearest step), and the terminal voltage of a duty. Inline: the
/// world applies them to every wheel's command each step.
inline std::int32_t pwm_duty(const MotorSpec& motor, double voltage_v) {
  const double duty = std::clamp(voltage_v / motor.supply_voltage_v, -1.0, 1.0) * motor.pwm_steps;
  return static_cast<std::int32_t>(llround_exact(duty));
}
inline double pwm_voltage(const MotorSpec& motor, std::int32_t duty) {
  return static_cast<double>(duty) * (motor.supply_voltage_v / motor.pwm_steps);
}

/// An incremental encoder on the motor shaft.
struct EncoderSpec {
  /// Counts per motor revolution after quadrature: a 1024-line encoder × 4 (a common
  /// choice on SSL drives). Per wheel revolution this is × gear ratio.
  double counts_per_motor_rev = 4096.0;
  /// Standard deviation of the reading [counts], seeded; models edge jitter. The noise
  /// is on each reading, so it never accumulates into the count.
  double noise_counts = 0.3;
  Status validate() const;
};

/// One omni-wheel robot. An aggregate read at start-up; check it with validate().
struct RobotSpec {
  /// Wheel geometry and mass properties (mass M, inertia factor α, R, wheel radius);
  /// the default is the paper's §6 asymmetric robot at 31°/45° — see docs/frames.md.
  kinematics::WheelLayout layout{};
  /// Chassis outline radius [m]: the SSL rules' 0.18 m maximum diameter.
  double chassis_radius_m = 0.09;
  /// Distance from the centre to the flat front (kicker/dribbler) [m]; with 0.09 m
  /// radius this leaves a ≈ 0.1 m wide front face, typical of SSL robots.
  double front_distance_m = 0.075;
  MotorSpec motor{};
  EncoderSpec encoder{};
  /// Wheel + hub inertia about the axle [kg·m²], without the rotor: a 30 g wheel of
  /// 25 mm radius as a disc is ≈ 0.5·0.03·0.025² ≈ 1e-5.
  double wheel_inertia_kg_m2 = 1.0e-5;
  /// Viscous bearing and gear friction at the wheel [N·m·s/rad].
  double bearing_damping_nm_s_per_rad = 2.0e-5;
  /// Floor friction coefficient along each wheel's drive direction: rubber on the SSL
  /// carpet, ≈ 0.8 (issue #3).
  double drive_friction = 0.8;
  /// Friction coefficient along the axle, where the rollers roll: small, because rollers
  /// roll; 0 gives the paper's ideal frictionless rollers.
  double roller_friction = 0.02;
  /// Height of the centre of mass above the floor [m], for load transfer.
  double centre_of_mass_height_m = 0.04;
  /// If true, acceleration shifts normal load between wheels (centre-of-mass height
  /// times acceleration, low-pass filtered); if false, loads are static.
  bool load_transfer = true;
  /// Gyro noise, standard deviation [rad/s], seeded (MEMS gyro class at 1 kHz).
  double gyro_noise_radps = 0.005;
  /// IMU accelerometer (in the chassis plane, at the centre of mass, axes of frame R):
  /// white noise per reading, standard deviation [m/s²], seeded — a MEMS part's
  /// ≈ 150 µg/√Hz over a 1 kHz sample rate's bandwidth.
  double accelerometer_noise_mps2 = 0.05;
  /// What a standstill calibration leaves of the accelerometer's bias: each axis gets a
  /// constant bias drawn once per robot from its seed, with this standard deviation [m/s²].
  double accelerometer_bias_mps2 = 0.05;
  /// Motor current sensor noise, standard deviation [A], seeded.
  double current_noise_a = 0.02;
  /// Kicker: largest ball speed it gives [m/s] (SSL rules cap ball speed at 6.5 m/s).
  double max_kick_speed_mps = 6.5;
  /// Kicker recharge time after a kick [s].
  double kicker_recharge_s = 0.2;
  /// Dribbler: largest force it can exert to hold the ball [N]. A rolling 46 g ball acts
  /// as 7/5 of its mass (64 g), so 0.35 N does not hold it in a spin faster than ≈ 7.5 rad/s
  /// (ball centre ≈ 0.0965 m out; measured 7.7); braking, the world keeps the ball even at
  /// 6.5 m/s², the hardest the default robot brakes (tests/field/ball_test.cpp, Dribbler.*).
  double dribbler_max_force_n = 0.35;
  /// Ball centre within this distance [m] of its resting place in front of the dribbler
  /// counts as "in the dribbler" (the sensor) and is held when the dribbler is on.
  double dribbler_capture_distance_m = 0.015;

  /// Rejects non-finite numbers, non-positive masses, inertias and constants, μ < 0, a
  /// wheel contact outside the chassis, a front face outside the chassis, and a centre
  /// of mass outside the wheels' support polygon. Names the offending field and value.
  Status validate() const;
};

/// The ball: an SSL golf ball. Deceleration is two-phase: sliding (after a kick, the
/// contact slips; friction also spins the ball up) until it rolls, then rolling.
struct BallSpec {
  double radius_m = 0.0215;  ///< SSL rules: 43 mm diameter golf ball
  double mass_kg = 0.046;    ///< SSL rules: ≈ 46 g
  /// Deceleration while sliding [m/s²] (friction coefficient × g ≈ 0.35 × 9.81); with a
  /// solid-sphere spin-up the ball starts rolling at 5/7 of its kick speed.
  double sliding_deceleration_mps2 = 3.4;
  /// Deceleration while rolling [m/s²] on carpet. Both decelerations are typical of what
  /// SSL teams report for their carpets; they are configurable, not measured here.
  double rolling_deceleration_mps2 = 0.4;
  double wall_restitution = 0.6;   ///< ball off walls and goal posts
  double robot_restitution = 0.5;  ///< ball off a robot's chassis
  Status validate() const;
};

}  // namespace omni::field
