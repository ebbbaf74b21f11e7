#include "kinematics/static_loads.hpp"

#include <cmath>
#include <vector>

#include <Eigen/QR>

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
  const Eigen::MatrixXd pinv = a.completeOrthogonalDecomposition().pseudoInverse();
  for (std::size_t k = 0; k < grounded.size(); ++k) result.row(grounded[k]) = pinv.row(static_cast<Eigen::Index>(k));
  return result;
}

}  // namespace omni::kinematics
