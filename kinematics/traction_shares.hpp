#pragma once
// §7 carried through: forces along the kernel of C_α move nothing, so they are free to
// even out how much of its grip each wheel uses. The minimum-norm forces (C_α⁺ a) load
// the wheels unevenly against their grip (the asymmetric robot's
// rear wheels first); adding the right kernel forces makes the largest share |fᵢ| / Lᵢ as
// small as it can be, so the robot reaches the most acceleration before any wheel slips.

#include "kinematics/types.hpp"

namespace omni::kinematics {

/// Adds forces along `kernel` (n × k, orthonormal columns: C_α's kernel, or a degraded
/// allocation's) to `forces` so that maxᵢ |fᵢ| / limitsᵢ is minimal. Every limit must be
/// > 0. k = 0 leaves the forces as they are. Allocation-free.
void even_out_shares(const WheelBasis& kernel, const WheelVector& limits, WheelVector& forces);

}  // namespace omni::kinematics
