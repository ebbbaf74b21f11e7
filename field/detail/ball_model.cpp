#include "field/detail/ball_model.hpp"

#include <cmath>

namespace omni::field::detail {

BallMotion ball_floor_step(const BallMotion& now, const BallSpec& spec, double h) {
  Vec2 velocity = now.velocity_field;
  Vec2 roll = now.roll_field;
  const Vec2 slip{velocity.x - roll.x, velocity.y - roll.y};
  const double slip_speed = std::hypot(slip.x, slip.y);
  const double sliding = spec.sliding_deceleration_mps2 * h;
  if (slip_speed > 3.5 * sliding) {
    velocity.x -= sliding * slip.x / slip_speed;
    velocity.y -= sliding * slip.y / slip_speed;
    roll.x += 2.5 * sliding * slip.x / slip_speed;
    roll.y += 2.5 * sliding * slip.y / slip_speed;
  } else {
    velocity = {(5.0 * velocity.x + 2.0 * roll.x) / 7.0, (5.0 * velocity.y + 2.0 * roll.y) / 7.0};
    const double speed = std::hypot(velocity.x, velocity.y);
    const double rolling = spec.rolling_deceleration_mps2 * h;
    if (speed <= rolling) {
      velocity = {};
    } else {
      velocity.x -= rolling * velocity.x / speed;
      velocity.y -= rolling * velocity.y / speed;
    }
    roll = velocity;
  }
  return {velocity, roll};
}

}  // namespace omni::field::detail
