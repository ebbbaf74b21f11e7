// Field frame F to robot frame R (docs/frames.md): forward is R's +y, right is R's +x.

#include <numbers>

#include <gtest/gtest.h>

#include "kinematics/frames.hpp"

namespace omni::kinematics {
namespace {

TEST(Frames, FieldVelocitiesSeenFromARobotFollowItsHeading) {
  // Facing +x (ψ = 0): +x is forward, +y (to its left) is −x in R.
  PlanarVector v = field_to_robot(1.0, 0.0, 0.0);
  EXPECT_NEAR(v.x, 0.0, 1e-12);
  EXPECT_NEAR(v.y, 1.0, 1e-12);
  v = field_to_robot(0.0, 1.0, 0.0);
  EXPECT_NEAR(v.x, -1.0, 1e-12);
  EXPECT_NEAR(v.y, 0.0, 1e-12);
  // Facing +y (ψ = π/2): R and F coincide.
  v = field_to_robot(0.3, -0.7, std::numbers::pi / 2);
  EXPECT_NEAR(v.x, 0.3, 1e-12);
  EXPECT_NEAR(v.y, -0.7, 1e-12);
  // Lengths are kept for any heading.
  v = field_to_robot(3.0, 4.0, 2.1);
  EXPECT_NEAR(v.x * v.x + v.y * v.y, 25.0, 1e-9);
}

}  // namespace
}  // namespace omni::kinematics
