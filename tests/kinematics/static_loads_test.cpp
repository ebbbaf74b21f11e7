// Static wheel loads of a rigid chassis: balance, symmetry, lifted wheels.

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "kinematics/static_loads.hpp"

namespace omni::kinematics {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

void expect_balanced(const WheelLayout& layout, const WheelFromBody& loads, const Eigen::Vector3d& applied) {
  const Eigen::VectorXd n = loads * applied;
  double total = 0, mx = 0, my = 0;
  for (int i = 0; i < layout.wheel_count(); ++i) {
    const double theta = layout.axis_angles_rad[static_cast<std::size_t>(i)];
    total += n(i);
    mx += n(i) * layout.contact_radius_m * std::cos(theta);
    my += n(i) * layout.contact_radius_m * std::sin(theta);
  }
  EXPECT_NEAR(total, applied(0), 1e-9);
  EXPECT_NEAR(mx, applied(1), 1e-9);
  EXPECT_NEAR(my, applied(2), 1e-9);
}

TEST(StaticLoads, TheWeightIsCarriedAndTheMomentsBalanceForAnyLayout) {
  for (const WheelLayout& layout : {symmetric_four_wheel_layout(30 * kDeg), asymmetric_four_wheel_layout(31 * kDeg, 45 * kDeg),
                                    WheelLayout{{0.0, 2.1, 4.2}}, WheelLayout{{0.1, 1.0, 2.0, 3.0, 4.0, 5.0}}}) {
    const WheelFromBody loads = static_load_distribution(layout);
    ASSERT_EQ(loads.rows(), layout.wheel_count());
    expect_balanced(layout, loads, {24.5, 0.0, 0.0});
    expect_balanced(layout, loads, {24.5, -0.3, 0.7});  // load transfer under acceleration
  }
}

TEST(StaticLoads, ASymmetricRobotLoadsItsWheelsEquallyAndALiftedWheelCarriesNothing) {
  const WheelLayout layout = symmetric_four_wheel_layout(45 * kDeg);
  const Eigen::VectorXd even = static_load_distribution(layout) * Eigen::Vector3d(20.0, 0, 0);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(even(i), 5.0, 1e-9);
  WheelMask lifted;
  lifted.set(2);
  const WheelFromBody three = static_load_distribution(layout, lifted);
  const Eigen::VectorXd n = three * Eigen::Vector3d(20.0, 0, 0);
  EXPECT_EQ(n(2), 0.0);
  EXPECT_NEAR(n.sum(), 20.0, 1e-9);
  lifted.set();
  EXPECT_TRUE(static_load_distribution(layout, lifted).isZero());
}

}  // namespace
}  // namespace omni::kinematics
