#pragma once
// What happened in a run, as typed events: the referee's decisions, the health monitor's
// classifications and adaptations, strategy errors, injected faults, the link's give-ups
// and lost answers. The log and the summaries show the kind by its name (to_string).

#include <cstdint>
#include <string>
#include <vector>

#include "strategy/strategy.hpp"

namespace omni::server {

enum class EventKind : std::uint8_t {
  kickoff,
  goal,
  ball_out,
  free_kick,
  no_progress,
  half_time,
  final_whistle,
  robot_placed,    ///< a robot that left the field put back at its edge
  health,          ///< a robot's health changed (MatchEvent::health says to what)
  adaptation,      ///< the monitor changed what a robot is asked to do (taken out, back in play)
  strategy_error,  ///< a team's strategy failed (threw, timed out, crashed)
  fault,           ///< an injected fault took effect
  link_given_up,   ///< the link stopped waiting for an agent (detail: why)
  link_restored,   ///< a fresh agent registered for a robot the link had given up on
  lost_packets,    ///< a run of control ticks without an answer
  motor_timeout,   ///< the robot's motor drivers cut its motors: no fresh command within their timeout
  // Outside inputs, recorded so that a match played with outside software re-simulates
  // (values, exactly as used):
  outside_order,      ///< an external team's order for a robot changed: vx, vy [m/s], ω [rad/s], kick [m/s], dribbler (0/1)
  outside_placement,  ///< a teleport by outside software (detail: robot, ball, take_out, put_back): see Placement's values
  referee_call,       ///< an outside game controller's call: game state, kicking team (0 blue), blue goals, yellow goals, finished (0/1)
  outside_fault,      ///< a fault injected from outside (the live view): world index, wheel (0-based), field::FaultKind, torque scale
  // Not an input (the world does not change): what a live view did to the clock.
  steering,           ///< the live view paused, resumed, stepped or changed the speed (detail: which)
};

/// The detail a motor_timeout event carries, in the log and the summaries alike.
inline constexpr const char* kMotorTimeoutDetail = "no fresh command within the motor drivers' timeout: motors cut to 0 V";

/// The kind's name as the log and the summaries write it ("kickoff", "ball_out", …).
const char* to_string(EventKind kind);

struct MatchEvent {
  double time_s = 0.0;
  EventKind kind = EventKind::kickoff;
  std::string team;  ///< "blue" / "yellow" / ""
  int robot = -1;    ///< robot number in its team, or −1
  std::string detail;
  strategy::RobotHealth health = strategy::RobotHealth::healthy;  ///< for EventKind::health: the new state
  std::vector<double> values = {};  ///< an outside input's numbers

  /// A slip episode or the return to healthy after one: counted, not listed, in summaries.
  bool routine() const {
    return kind == EventKind::health &&
           (health == strategy::RobotHealth::slipping || health == strategy::RobotHealth::healthy);
  }
  /// An outside input (outside_order, outside_placement, referee_call, outside_fault).
  bool outside_input() const {
    return kind == EventKind::outside_order || kind == EventKind::outside_placement || kind == EventKind::referee_call ||
           kind == EventKind::outside_fault;
  }
};

}  // namespace omni::server
