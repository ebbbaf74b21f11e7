#pragma once
// The field and robots omniteam-server uses for its scripted scenarios, shared with the
// tests that compare an agent-process run against an in-process one.

#include <vector>

#include "field/world.hpp"
#include "server/link/agent_hub.hpp"

namespace omni::server {

/// N default robots: robot 0 (blue 0) at (−1, −0.5) facing 0.3 rad, where the square
/// scenario starts; the others in two rows on the far side of the field. Robots 0 …
/// ⌈N/2⌉ − 1 are blue, the rest yellow, numbered from 0 in each team.
field::WorldSpec scenario_world(int robots, std::uint64_t seed);

/// The slots (team, number, welcome) for the robots of a world spec.
std::vector<RobotSlot> scenario_slots(const field::WorldSpec& spec, double control_period_s);

}  // namespace omni::server
