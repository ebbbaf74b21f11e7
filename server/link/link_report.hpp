#pragma once
// The agent hub's counters as the summaries of omniteam-server report them, the same in
// scenario and match mode: per robot every datagram accounted for, and what belonged to
// no robot.

#include <nlohmann/json.hpp>

#include "server/link/agent_hub.hpp"

namespace omni::server {

/// One robot's link: answers (answered, missing, late, duplicate, stale, malformed),
/// authentication (authentic, replayed, sequence_high), the ticks sent and retransmitted,
/// and what LinkChaos injected.
nlohmann::json robot_link_report(const RobotLinkCounters& counters);

/// Datagrams of no robot (unregistered, malformed, forged, oversized, refused Hellos) and
/// libprotobuf's suppressed log messages.
nlohmann::json dropped_report(const HubCounters& counters);

}  // namespace omni::server
