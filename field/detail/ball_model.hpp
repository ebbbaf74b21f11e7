#pragma once
// The ball on the carpet, without Box2D: the two-phase floor friction of one step.
// World hands it the ball's velocity and its rolling speed and applies what comes back.

#include "field/field_spec.hpp"
#include "field/robot_spec.hpp"

namespace omni::field::detail {

/// The ball's planar motion: its velocity and its rolling speed ω × r (equal while it
/// rolls; after a kick the contact slips until they meet).
struct BallMotion {
  Vec2 velocity_field{};
  Vec2 roll_field{};
};

/// One step of h seconds. While the contact slips, kinetic friction decelerates the ball
/// by spec.sliding_deceleration_mps2 and, for a solid sphere (I = 2/5 m r²), spins it up
/// 5/2 times as fast — so rolling starts at 5/7 of the kick speed. Once slip would reverse
/// within the step, the ball rolls (velocity and roll meet at the momentum-weighted point)
/// and rolling resistance spec.rolling_deceleration_mps2 decelerates both, to rest.
BallMotion ball_floor_step(const BallMotion& now, const BallSpec& spec, double h);

}  // namespace omni::field::detail
