#pragma once
// The built-in referee as the SSL game controller speaks it: `Referee` messages
// (proto/ssl/ssl_referee.proto) sent at 10 Hz of sim time and at every change of command,
// score or stage. omniteam's referee places the ball and the robots itself, so the
// commands are the ones a game controller sends around its restarts: STOP while play is
// stopped (next_command says what follows), PREPARE_KICKOFF_<team> then NORMAL_START for a
// kick-off, DIRECT_FREE_<team> for a free kick, HALT after the final whistle; the ball in
// play keeps the command that started it (FORCE_START if play resumed without one).

#include <cstdint>
#include <memory>
#include <string>

#include "core/result.hpp"
#include "proto/ssl/ssl_referee.pb.h"
#include "server/ssl/udp_sender.hpp"
#include "server/ssl/vision_options.hpp"

namespace omni::server::ssl {

/// 127.0.0.1:10003 and 224.5.23.1:10003, the game controller's port and group.
inline constexpr UdpAddress kDefaultUnicastReferee{0x7f000001u, 10003};
inline constexpr UdpAddress kDefaultMulticastReferee{0xe0051701u, 10003};

struct RefereeOutputOptions {
  OutputMode mode = OutputMode::off;
  UdpAddress address = kDefaultUnicastReferee;
  std::string multicast_interface;  ///< multicast: the interface's IPv4 address (empty: the route's)
  /// Errors: a unicast mode with a multicast address or the other way round.
  Status check() const;
};

/// The referee's state at one vision tick, as plain values.
struct RefereeSnapshot {
  enum class Play : std::uint8_t { stopped, kickoff, running, free_kick, finished };
  double time_s = 0;
  Play play = Play::stopped;
  Play upcoming = Play::kickoff;   ///< while stopped: what play resumes with
  bool blue_kicks = true;          ///< the team taking the kick-off or free kick (now or next)
  double action_time_left_s = 0;   ///< kick-off or free kick: until it times out
  int blue_goals = 0;
  int yellow_goals = 0;
  int half = 1;
  double half_s = 60;
  std::string blue_name;
  std::string yellow_name;
};

class RefereePublisher {
 public:
  /// epoch_s: the Unix time sim time 0 stands for. Errors: options.check(), the socket.
  static Result<std::unique_ptr<RefereePublisher>> create(const RefereeOutputOptions& options, double epoch_s);

  /// Sends a message if the command, score or stage changed, or 0.1 s of sim time passed.
  void update(const RefereeSnapshot& snapshot);

  std::uint64_t messages() const { return messages_; }
  std::uint32_t command_counter() const { return counter_; }
  const UdpSenderStats& udp() const { return sender_.stats(); }
  std::uint16_t local_port() const { return sender_.local_port(); }

 private:
  RefereePublisher(UdpSender sender, double epoch_s) : sender_(std::move(sender)), epoch_s_(epoch_s) {}
  void issue(proto::ssl::Referee::Command command, double time_s);
  void send(const RefereeSnapshot& s);

  UdpSender sender_;
  double epoch_s_;
  proto::ssl::Referee::Command command_ = proto::ssl::Referee::HALT;
  std::uint32_t counter_ = 0;
  std::uint64_t command_time_us_ = 0;
  std::uint64_t messages_ = 0;
  double last_sent_s_ = -1;
  int last_blue_ = -1;
  int last_yellow_ = -1;
  int last_stage_ = -1;
  proto::ssl::Referee message_;  // reused
  std::string bytes_;
};

}  // namespace omni::server::ssl
