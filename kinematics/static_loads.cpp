#include "kinematics/static_loads.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "kinematics/least_squares.hpp"

namespace omni::kinematics {

WheelFromBody static_load_distribution(const WheelLayout& layout, const WheelMask& lifted) {
  const int n = layout.wheel_count();
  std::vector<int> grounded;
  for (int i = 0; i < n; ++i) {
    if (!lifted.test(static_cast<std::size_t>(i))) grounded.push_back(i);
  }
  WheelFromBody result = WheelFromBody::Zero(n, 3);
  if (grounded.empty()) return result;
  Eigen::MatrixXd a(3, static_cast<Eigen::Index>(grounded.size()));
  for (std::size_t k = 0; k < grounded.size(); ++k) {
    const double theta = layout.axis_angles_rad[static_cast<std::size_t>(grounded[k])];
    a.col(static_cast<Eigen::Index>(k)) << 1.0, layout.contact_radius_m * std::cos(theta),
        layout.contact_radius_m * std::sin(theta);
  }
  const Eigen::MatrixXd pinv = least_squares_inverse(a);
  for (std::size_t k = 0; k < grounded.size(); ++k) result.row(grounded[k]) = pinv.row(static_cast<Eigen::Index>(k));
  return result;
}

bool stands_without(const WheelLayout& layout, int lifted) {
  std::vector<double> angles;
  for (int i = 0; i < layout.wheel_count(); ++i) {
    if (i != lifted) angles.push_back(std::remainder(layout.axis_angles_rad[static_cast<std::size_t>(i)], 2.0 * std::numbers::pi));
  }
  if (angles.size() < 3) return false;
  std::sort(angles.begin(), angles.end());
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const double next = i + 1 < angles.size() ? angles[i + 1] : angles[0] + 2.0 * std::numbers::pi;
    if (next - angles[i] >= std::numbers::pi - 1e-9) return false;
  }
  return true;
}

}  // namespace omni::kinematics
