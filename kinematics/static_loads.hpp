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

/// Whether the robot still stands on its other wheels with wheel `lifted` off the floor:
/// its centre of mass (R's origin) inside the other contacts' polygon, i.e. at least three
/// contacts and no gap of π or more between neighbouring contact directions. If not, it
/// tips onto the two wheels of the edge it would fall over and cannot drive every
/// direction. (For 4 wheels this agrees with every load of static_load_distribution
/// without the wheel being positive; for 5 or more it asks less.)
bool stands_without(const WheelLayout& layout, int lifted);

}  // namespace omni::kinematics
