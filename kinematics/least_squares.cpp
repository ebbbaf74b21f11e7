#include "kinematics/least_squares.hpp"

#include <Eigen/QR>

namespace omni::kinematics {

Eigen::MatrixXd least_squares_inverse(const Eigen::MatrixXd& a) { return a.completeOrthogonalDecomposition().pseudoInverse(); }

}  // namespace omni::kinematics
