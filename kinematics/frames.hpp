#pragma once
// The one conversion between the field frame F and a robot's frame R (docs/frames.md):
// R's y axis (forward) points along the robot's orientation ψ in F, its x axis (right)
// along ψ − π/2.

#include <cmath>
#include <numbers>

namespace omni::kinematics {

struct PlanarVector {
  double x = 0.0;
  double y = 0.0;
};

/// A field-frame vector (velocity, force, offset) seen in the frame of a robot with
/// orientation ψ.
inline PlanarVector field_to_robot(double x_field, double y_field, double orientation_rad) {
  const double s = std::sin(orientation_rad);
  const double c = std::cos(orientation_rad);
  return {s * x_field - c * y_field, c * x_field + s * y_field};
}

/// An angle brought into [−π, π].
inline double wrap_angle(double angle_rad) { return std::remainder(angle_rad, 2.0 * std::numbers::pi); }

}  // namespace omni::kinematics
