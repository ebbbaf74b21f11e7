#pragma once
// The minimum-norm least-squares inverse, for the parts that need one at set-up: compiled
// here once (Eigen's complete orthogonal decomposition costs about 6 s of compile time at
// -O3 and 14 s under ASan+UBSan in every translation unit that instantiates it).

#include <Eigen/Core>

namespace omni::kinematics {

/// A⁺ by complete orthogonal decomposition (Eigen's rank-revealing default threshold):
/// x = A⁺ b is the least-squares solution of A x ≈ b of least norm. Used for the static
/// wheel loads and for the firmware's velocity estimates without one wheel. Allocates;
/// never called in the tick.
Eigen::MatrixXd least_squares_inverse(const Eigen::MatrixXd& a);

}  // namespace omni::kinematics
