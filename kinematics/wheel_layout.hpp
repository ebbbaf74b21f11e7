#pragma once
// The definition of an omni-wheel robot's drive geometry (paper §2–§4).
// Conventions are in docs/frames.md: robot frame R has x to the right and y forward;
// motor-axis angle θᵢ is counter-clockwise from R's x axis; wheel i touches the floor
// at distance R along θᵢ and drives along θᵢ + π/2.

#include <string>
#include <vector>

#include "core/result.hpp"

namespace omni::kinematics {

/// A wheel layout and the mass properties the coupling matrices need.
/// An aggregate read at start-up, never in the tick; check it with validate().
struct WheelLayout {
  /// Motor-axis angles θ₁ … θₙ [rad], counter-clockwise from robot x (right); wheel i
  /// is entry i − 1. Defaults to the project's asymmetric robot (31°, 149°, 225°, 315°).
  std::vector<double> axis_angles_rad = default_axis_angles_rad();
  /// Distance from the robot's centre of mass to each wheel's floor contact [m] (R).
  double contact_radius_m = 0.08;
  /// Radius of each omni wheel [m]; converts rim speeds [m/s] to wheel rates [rad/s].
  double wheel_radius_m = 0.025;
  /// Robot mass [kg] (M).
  double mass_kg = 2.5;
  /// Inertia factor α in I = α·M·R² [dimensionless]; 0.5 is a homogeneous disc (§2).
  double inertia_factor = 0.5;

  /// Number of wheels n.
  int wheel_count() const { return static_cast<int>(axis_angles_rad.size()); }

  /// Checks count (3 … 8), finiteness and signs, and that at least three distinct
  /// motor-axis directions exist (rank D = 3, paper §4). The error names the
  /// offending value.
  Status validate() const;

  /// 31°, 149°, 225°, 315°: the paper's §6 asymmetric robot with φ = 31° at the front
  /// and θ = 45° at the rear — the project's default robot.
  static std::vector<double> default_axis_angles_rad();
};

/// The paper's symmetric 4-wheel robot (§2, §3): axes at φ, π − φ, π + φ, 2π − φ.
WheelLayout symmetric_four_wheel_layout(double phi_rad);
/// The paper's asymmetric 4-wheel robot (§6): front axes at φ, π − φ; rear at π + θ, 2π − θ.
WheelLayout asymmetric_four_wheel_layout(double front_phi_rad, double rear_theta_rad);
/// n wheels evenly spaced, the first at first_angle_rad (e.g. a 3-wheel robot).
WheelLayout regular_layout(int wheel_count, double first_angle_rad);

/// Degrees to radians, for the edges (command line, config files).
constexpr double deg_to_rad(double degrees) { return degrees * 3.14159265358979323846 / 180.0; }
/// Radians to degrees, for the edges.
constexpr double rad_to_deg(double radians) { return radians * 180.0 / 3.14159265358979323846; }

/// "31, 149, 225, 315" — the layout's axis angles in degrees, for messages.
std::string format_axis_angles_deg(const std::vector<double>& axis_angles_rad);

}  // namespace omni::kinematics
