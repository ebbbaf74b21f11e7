#include "server/link/link_report.hpp"

#include "proto/protobuf_log.hpp"

namespace omni::server {

nlohmann::json robot_link_report(const RobotLinkCounters& c) {
  return {{"registrations", c.registrations},
          {"answered", c.answered},
          {"missing", c.missing},
          {"late", c.late},
          {"duplicate", c.duplicate},
          {"stale", c.stale},
          {"malformed", c.malformed},
          {"replayed", c.replayed},
          {"held", c.held},
          {"authentic", c.authentic},
          {"sequence_high", c.sequence_high},
          {"sent", c.sent},
          {"retransmitted", c.retransmitted},
          {"chaos",
           {{"dropped_out", c.chaos_dropped_out},
            {"duplicated_out", c.chaos_duplicated_out},
            {"dropped_in", c.chaos_dropped_in},
            {"duplicated_in", c.chaos_duplicated_in},
            {"delayed_in", c.chaos_delayed_in}}}};
}

nlohmann::json dropped_report(const HubCounters& c) {
  return {{"unregistered", c.unregistered},
          {"malformed", c.malformed},
          {"forged", c.forged},
          {"oversized", c.oversized},
          {"refused_hellos", c.refused},
          {"protobuf_log_messages", proto::protobuf_log_messages()}};
}

}  // namespace omni::server
