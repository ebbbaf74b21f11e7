#include "server/run/scenario_setup.hpp"

#include "server/runtime/robot_description.hpp"

namespace omni::server {

field::WorldSpec scenario_world(int robots, std::uint64_t seed) {
  field::WorldSpec spec;
  spec.seed = seed;
  spec.ball_position_field = {3.0, -2.5};
  for (int i = 0; i < robots; ++i) {
    field::Pose pose{-1.0, -0.5, 0.3};
    if (i > 0) pose = {-4.0 + 0.6 * ((i - 1) % 13), 2.0 + 0.45 * ((i - 1) / 13), 0.0};
    spec.robots.push_back({field::RobotSpec{}, pose, true});
  }
  return spec;
}

std::vector<RobotSlot> scenario_slots(const field::WorldSpec& spec, double control_period_s) {
  std::vector<RobotSlot> slots;
  const int robots = static_cast<int>(spec.robots.size());
  const int blue = (robots + 1) / 2;
  for (int i = 0; i < robots; ++i) {
    RobotSlot slot;
    slot.team = i < blue ? "blue" : "yellow";
    slot.number = i < blue ? i : i - blue;
    slot.welcome = make_welcome(spec.robots[static_cast<std::size_t>(i)].spec, control_period_s);
    slots.push_back(std::move(slot));
  }
  return slots;
}

}  // namespace omni::server
