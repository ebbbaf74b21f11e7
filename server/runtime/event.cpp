#include "server/runtime/event.hpp"

namespace omni::server {

const char* to_string(EventKind kind) {
  switch (kind) {
    case EventKind::kickoff: return "kickoff";
    case EventKind::goal: return "goal";
    case EventKind::ball_out: return "ball_out";
    case EventKind::free_kick: return "free_kick";
    case EventKind::no_progress: return "no_progress";
    case EventKind::half_time: return "half_time";
    case EventKind::final_whistle: return "final_whistle";
    case EventKind::robot_placed: return "robot_placed";
    case EventKind::health: return "health";
    case EventKind::adaptation: return "adaptation";
    case EventKind::strategy_error: return "strategy_error";
    case EventKind::fault: return "fault";
    case EventKind::link_given_up: return "link_given_up";
    case EventKind::link_restored: return "link_restored";
    case EventKind::lost_packets: return "lost_packets";
    case EventKind::motor_timeout: return "motor_timeout";
    case EventKind::outside_order: return "outside_order";
    case EventKind::outside_placement: return "outside_placement";
    case EventKind::referee_call: return "referee_call";
    case EventKind::outside_fault: return "outside_fault";
    case EventKind::steering: return "steering";
  }
  return "unknown";
}

}  // namespace omni::server
