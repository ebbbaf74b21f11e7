#pragma once
// Following an outside game controller (`--referee external`): its Referee messages
// (proto/ssl/ssl_referee.proto) read from 127.0.0.1:10003 or, multicast, from its group
// (224.5.23.1:10003, joined on the configured interface), polled on the tick thread at
// each command phase. The call they make, as omniteam plays it:
//   HALT, STOP, TIMEOUT_*, BALL_PLACEMENT_*, PREPARE_KICKOFF_*, PREPARE_PENALTY_* → stopped;
//   NORMAL_START after PREPARE_KICKOFF_<team> → that team's kick-off; NORMAL_START
//   otherwise and FORCE_START → running; DIRECT_FREE_<team>, INDIRECT_FREE_<team> → that
//   team's free kick; the scores as the team infos say; stage POST_GAME → the end.
// Only the first peer heard is followed; the others are refused and counted.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "core/result.hpp"
#include "proto/ssl/ssl_referee.pb.h"
#include "server/ssl/referee_publisher.hpp"
#include "server/ssl/udp_listener.hpp"

namespace omni::server::ssl {

struct RefereeInputOptions {
  UdpAddress listen = kDefaultUnicastReferee;  ///< a multicast address: that group is joined
  std::string multicast_interface;             ///< the interface to join it on (empty: the kernel's choice)
};

/// The call, in the terms of the publisher's snapshot (Play and the kicking team).
struct ExternalCall {
  RefereeSnapshot::Play play = RefereeSnapshot::Play::stopped;
  bool blue_kicks = true;
  int blue_goals = 0;
  int yellow_goals = 0;
  std::uint32_t command_counter = 0;
};

struct RefereeInputStats {
  std::uint64_t messages = 0;
  std::uint64_t refused_peers = 0;
  std::uint64_t malformed = 0;
};

class RefereeInput {
 public:
  /// Errors: the socket cannot be bound, or the group joined.
  static Result<std::unique_ptr<RefereeInput>> open(const RefereeInputOptions& options);
  RefereeInput(const RefereeInput&) = delete;
  RefereeInput& operator=(const RefereeInput&) = delete;

  /// Reads what has arrived; the call of the newest valid message, if any arrived.
  std::optional<ExternalCall> poll();

  const RefereeInputStats& stats() const { return stats_; }
  std::uint16_t port() const { return listener_.port(); }

 private:
  explicit RefereeInput(UdpListener listener) : listener_(std::move(listener)) {}

  UdpListener listener_;
  PeerLock source_;
  proto::ssl::Referee::Command previous_ = proto::ssl::Referee::HALT;  // the command before the current one
  proto::ssl::Referee::Command current_ = proto::ssl::Referee::HALT;
  std::uint32_t counter_ = 0;
  bool have_ = false;
  RefereeInputStats stats_;
};

/// The call a command makes, given the command before it (for NORMAL_START).
RefereeSnapshot::Play play_of(proto::ssl::Referee::Command command, proto::ssl::Referee::Command previous, bool* blue_kicks);

}  // namespace omni::server::ssl
