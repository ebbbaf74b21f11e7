#pragma once
// What the server tells an agent about its robot at registration.

#include "field/robot_spec.hpp"
#include "proto/agent_link.pb.h"

namespace omni::server {

/// The description of a simulated robot, including its critical traction force (§7):
/// μ·N of the wheel with the smallest static load. The firmware keeps its own margin.
proto::RobotDescription describe(const field::RobotSpec& spec);

/// The acceptance an agent gets: its robot's description and the control period.
proto::Welcome make_welcome(const field::RobotSpec& spec, double control_period_s);

}  // namespace omni::server
