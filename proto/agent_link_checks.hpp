#pragma once
// What a received agent-link message may hold, checked in one place per message type at
// the decode boundary (issue #10): every repeated field against what the receiver holds,
// every number finite. The agent hub, the agent, and the match log's decoder call these
// before anything reads the message. Tick-safe: no allocation; the problem is a static
// string.

#include "proto/agent_link.pb.h"

namespace omni::proto {

/// A robot moves in 3 degrees of freedom (vx, vy, R·ω): at most 3 achievable-motion
/// vectors of 3 numbers each.
inline constexpr int kMaxAchievableMotions = 3;
/// The most wheels a robot can have (wheel layouts allow 3 to 8).
inline constexpr int kMaxWheels = 8;

/// nullptr if `capability` is well formed; otherwise what is wrong with it.
const char* capability_problem(const Capability& capability);
/// nullptr if `status` fits a robot with `wheels` wheels (wheel_health empty or one per
/// wheel, each a known value; finite estimates; a well-formed capability).
const char* agent_status_problem(const AgentStatus& status, int wheels);
/// nullptr if `output` fits a robot with `wheels` wheels: one finite voltage per wheel, a
/// finite kick speed ≥ 0, and a well-formed status.
const char* wheel_output_problem(const WheelOutput& output, int wheels);
/// nullptr if `tick` fits a robot with `wheels` wheels: one encoder count and one current
/// per wheel, finite command, currents and gyro.
const char* control_tick_problem(const ControlTick& tick, int wheels);

}  // namespace omni::proto
