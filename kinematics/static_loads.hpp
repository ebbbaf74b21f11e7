#pragma once
// Normal loads on the wheels: statics of a rigid chassis standing on its n ≥ 3 wheel
// contacts, at R along each motor axis θᵢ. The distribution is statically indeterminate
// for n > 3; the minimum-norm solution is what equal, stiff wheel suspensions give (loads
// affine in the contact position). Used by the field (physics), the server (the critical
// traction force it tells an agent) and the agent (its traction limit). Set-up time only.

#include "kinematics/types.hpp"
#include "kinematics/wheel_layout.hpp"

namespace omni::kinematics {

/// The n × 3 matrix L with loads = L · (M g, moment_x, moment_y): Σ Nᵢ = M g and
/// Σ Nᵢ (xᵢ, yᵢ) = the moments about the centre of mass (frame R). Lifted wheels carry
/// nothing (rows of zero); with every wheel lifted L is zero.
WheelFromBody static_load_distribution(const WheelLayout& layout, const WheelMask& lifted = {});

}  // namespace omni::kinematics
