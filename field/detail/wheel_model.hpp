#pragma once
// The per-wheel physics of one robot, without Box2D: DC motors driving wheel speeds
// (our own state), then a velocity-level traction solve over the wheels coupled
// through the chassis — clamped impulses, Gauss–Seidel sweeps, warm-started, the same
// scheme Box2D uses for contact friction. The resulting impulses become forces at the
// contact points that World hands to Box2D. Tick code: no allocation, no exceptions.

#include <array>
#include <span>

#include "kinematics/static_loads.hpp"
#include "field/faults.hpp"
#include "field/robot_spec.hpp"
#include "kinematics/types.hpp"

namespace omni::field::detail {

inline constexpr double kGravity_mps2 = 9.81;

/// Constants of one wheel in robot frame R.
struct WheelGeometry {
  Vec2 contact_robot;  ///< floor contact point rᵢ
  Vec2 drive_robot;    ///< drive direction dᵢ = (−sin θᵢ, cos θᵢ)
  Vec2 axle_robot;     ///< roller direction aᵢ = (cos θᵢ, sin θᵢ)
  double r_cross_d;    ///< rᵢ × dᵢ (= R for a wheel on its axis)
  double r_cross_a;    ///< rᵢ × aᵢ (= 0 for a wheel on its axis)
  double roller_mass_kg;  ///< 1 / (1/M + (rᵢ × aᵢ)²/I): impulse per unit axle speed
};

/// Per-robot constants, computed once from a RobotSpec.
struct DriveModel {
  int wheel_count = 0;
  double mass_kg = 0;
  double inertia_kg_m2 = 0;        ///< α M R²
  double wheel_radius_m = 0;
  double wheel_inertia_kg_m2 = 0;  ///< wheel + rotor reflected through the gear (× ratio²)
  double damping_nm_s_per_rad = 0;
  double com_height_m = 0;
  bool load_transfer = true;
  double drive_friction = 0;
  double roller_friction = 0;
  MotorSpec motor;
  std::array<WheelGeometry, kinematics::kMaxWheels> wheels{};
  kinematics::WheelLayout layout;  ///< for the load distribution
  /// loads = this · (M g, moment_x, moment_y); recomputed when a wheel is lifted or put down
  kinematics::WheelFromBody loads;
};

DriveModel make_drive_model(const RobotSpec& spec);
void update_load_distribution(DriveModel& model, const kinematics::WheelMask& lifted);

/// Per-wheel state that persists between steps.
struct WheelRuntime {
  double speed_radps = 0;
  double angle_rad = 0;
  double voltage_v = 0;     ///< commanded, clamped
  double current_a = 0;
  double normal_n = 0;
  double friction_scale = 1;  ///< floor patch under the contact
  /// The wheel's resistance to a traction impulse this step [kg·m²]: its inertia plus h
  /// times the motor's electrical damping k_t k_e / R (and bearing damping). Folding the
  /// back-EMF into the solve makes motor and traction one implicit step; splitting them
  /// would misstate torque by h·k_t k_e/(R J) ≈ 14 % per step at 1 kHz.
  double response_inertia_kg_m2 = 0;
  double drive_impulse_ns = 0;   ///< accumulated this step (warm start for the next)
  double roller_impulse_ns = 0;
  WheelFaults faults;
};

/// Chassis velocity in R: linear [m/s] and yaw rate [rad/s].
struct ChassisVelocity {
  double vx_mps = 0;
  double vy_mps = 0;
  double omega_radps = 0;
};

/// Sets every wheel's normal load from the static distribution plus load transfer for
/// the chassis acceleration a_robot [m/s²] (frame R, inertial); a transfer that would take a
/// wheel below zero is scaled back to the tipping point, so loads stay ≥ 0 and sum to M g.
void update_normal_loads(const DriveModel& model, std::span<WheelRuntime> wheels, Vec2 acceleration_robot);

/// Phase 1: each wheel's speed if it were free, after one implicit step of motor torque
/// (voltage against back-EMF, current-limited) and bearing damping, and its response
/// inertia for the traction solve. Stable for any inertia.
void step_motors(const DriveModel& model, std::span<WheelRuntime> wheels, double h_s);

/// Phase 3: the motor current at the final wheel speed (what a current sensor reads).
void finish_motors(const DriveModel& model, std::span<WheelRuntime> wheels);

/// The inverse of the drive constraints' coupling matrix K = G M⁻¹ Gᵀ + diag(r²/J) —
/// for wheels on their axes exactly the paper's D C_α plus each wheel's own inertia —
/// kept per robot and recomputed only when a wheel's response inertia changes (current
/// limit reached or left, a fault).
struct TractionCache {
  std::array<double, kinematics::kMaxWheels * kinematics::kMaxWheels> inverse{};
  std::array<double, kinematics::kMaxWheels> response_inertia{};
  std::array<double, kinematics::kMaxWheels> wheel_gain{};  ///< r / J_response [1/(kg·m)]
  std::array<double, kinematics::kMaxWheels> drive_mass{};  ///< 1 / K_ii [kg]
  bool valid = false;
};

/// Phase 2: finds traction impulses so that every wheel rolls without slip where friction
/// allows (|drive| ≤ μ N h, |roller| ≤ μ_roller N h), updating wheel speeds. Each of
/// `iterations` rounds relaxes the rollers (Gauss–Seidel) and then solves all drive
/// constraints at once with K⁻¹; if that would exceed a friction limit, the drive
/// constraints get clamped Gauss–Seidel sweeps instead (Box2D's scheme). Warm-started.
/// Returns the chassis velocity the impulses imply; the impulses stay in each WheelRuntime.
ChassisVelocity solve_traction(const DriveModel& model, std::span<WheelRuntime> wheels, TractionCache& cache,
                               ChassisVelocity velocity, double h_s, int iterations);

/// One robot's traction solve, for solve_traction_pair: its inputs, and `velocity`
/// replaced by the chassis velocity the impulses imply.
struct TractionProblem {
  const DriveModel* model;
  std::span<WheelRuntime> wheels;
  TractionCache* cache;
  ChassisVelocity velocity;
};

/// solve_traction for two robots at once, each with exactly the result it gets alone (the
/// two solves' steps interleaved, so the processor overlaps them).
void solve_traction_pair(TractionProblem& first, TractionProblem& second, double h_s, int iterations);

/// solve_traction for four robots, each with exactly the result it gets alone: on a
/// processor with AVX one robot per lane of 256-bit vectors (solve_traction_four_avx) when
/// all four have the same wheel count, otherwise as two pairs.
void solve_traction_four(std::array<TractionProblem*, 4> problems, double h_s, int iterations);

/// The vector form (field/detail/traction_four_avx.cpp): bit for bit two solve_traction_pair
/// calls. All four with the same wheel count; only where cpu_has_avx().
void solve_traction_four_avx(std::array<TractionProblem*, 4> problems, double h_s, int iterations);

/// Brings `cache` up to date with the wheels' response inertias and locks (the solves call it).
void refresh_traction_cache(const DriveModel& model, std::span<const WheelRuntime> wheels, TractionCache& cache);

/// Contact slip along dᵢ [m/s]: chassis contact-point speed minus the wheel's rim speed.
double drive_slip_mps(const DriveModel& model, int wheel, const WheelRuntime& runtime, const ChassisVelocity& v);

}  // namespace omni::field::detail
