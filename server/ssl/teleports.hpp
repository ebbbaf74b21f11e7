#pragma once
// What the ports that teleport (the simulation protocol's control, grSim's replacement)
// share: which world robot a team and number name, and where on the floor a thing may be put.

#include <cmath>
#include <span>

#include "field/field_spec.hpp"
#include "server/ssl/vision_packets.hpp"

namespace omni::server::ssl {

/// The world index of the team's robot `number`, or −1 if the match has none.
inline int robot_index(std::span<const RobotIdentity> robots, bool blue, long long number) {
  for (std::size_t i = 0; i < robots.size(); ++i) {
    if (robots[i].blue == blue && robots[i].number == number) return static_cast<int>(i);
  }
  return -1;
}

/// True if (x, y) [m] is finite and strictly inside the field's walls.
inline bool on_floor(const field::FieldSpec& f, double x, double y) {
  return std::isfinite(x) && std::isfinite(y) && std::abs(x) < f.length_m / 2 + f.boundary_width_m &&
         std::abs(y) < f.width_m / 2 + f.boundary_width_m;
}

}  // namespace omni::server::ssl
