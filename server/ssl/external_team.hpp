#pragma once
// A team played by outside software (`--blue external`): its commands arrive as the SSL
// simulation protocol's RobotControl messages on the team's port (10301 blue, 10302
// yellow by default), and each one is answered with a RobotControlResponse — errors for
// what omniteam cannot do, and every robot's feedback (ball in the dribbler, and in
// `custom` omniteam's health: the monitor's state, speed scale, each wheel's health). The
// robots are still driven by their agents: the outside AI is the team's computer, the
// agents the robots' firmware, so slip handling, failure detection and the health monitor
// work as for any team.
//
// It is the team's strategy (the match's strategy host runs it, with its checks), polled
// at each vision tick on the tick thread: no thread of its own. Conversions, explicitly:
//   local velocity (forward, left, angular) → frame R (vx = −left, vy = forward, ω);
//   global velocity (vel_x, vel_y in F) → R through the robot's orientation as vision has it;
//   wheel velocity (4-wheel robots only): front_right, back_right, back_left, front_left are
//     the wheels whose axis angle lies in the first, fourth, third and second quadrant of R;
//     each is the rim speed [m/s], positive along the wheel's drive direction (θᵢ + 90°,
//     i.e. turning the robot counter-clockwise: omniteam's convention, docs/frames.md);
//     the body velocity is D⁺ of those speeds;
//   kick_speed [m/s] with kick_angle 0 arms the kicker; a kick angle ≠ 0 (a chip) is
//     refused with CHIP_KICK_UNSUPPORTED; dribbler_speed > 0 [rpm] turns the dribbler on.
// A robot's command holds for 0.1 s of sim time; after that the robot is told to stop.
//
// Tournament safety: the first peer (address and port) whose RobotControl is read controls
// the port, or the configured one only; datagrams from anyone else are refused and counted.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "field/world.hpp"
#include "kinematics/kinematics.hpp"
#include "proto/agent_link.pb.h"
#include "proto/ssl/ssl_simulation_robot.pb.h"
#include "server/ssl/udp_listener.hpp"
#include "strategy/strategy.hpp"

namespace omni::server::ssl {

/// 127.0.0.1:10301 and :10302, the simulation protocol's robot control ports.
inline constexpr UdpAddress kDefaultBlueControl{0x7f000001u, 10301};
inline constexpr UdpAddress kDefaultYellowControl{0x7f000001u, 10302};

struct ExternalTeamOptions {
  UdpAddress listen = kDefaultBlueControl;
  std::optional<UdpAddress> controller;  ///< only this peer may control the team (else: the first)
};

struct ExternalTeamStats {
  std::uint64_t messages = 0;         ///< RobotControl messages read from the controller
  std::uint64_t robot_commands = 0;   ///< commands applied
  std::uint64_t refused_peers = 0;    ///< datagrams from another peer than the controller
  std::uint64_t malformed = 0;        ///< not a RobotControl, or too large
  std::uint64_t errors = 0;           ///< errors answered (unsupported, unknown robot, bad number)
  std::uint64_t responses = 0;        ///< RobotControlResponse datagrams sent
};

/// One robot's command from outside, already in frame R (grSim's packets, for example).
struct ExternalCommand {
  double vx_robot_mps = 0;
  double vy_robot_mps = 0;
  double omega_radps = 0;
  double kick_speed_mps = 0;
  bool dribbler_on = false;
};

class ExternalTeam final : public strategy::Strategy {
 public:
  /// One entry per robot of the team, by number: its wheel layout (for wheel velocities).
  /// Errors: the port cannot be bound (already in use: say which).
  static Result<std::unique_ptr<ExternalTeam>> open(const ExternalTeamOptions& options, bool blue,
                                                    const std::vector<kinematics::WheelLayout>& robots);
  /// A team commanded through the synchronous simulation (apply()), with no port of its own.
  static std::unique_ptr<ExternalTeam> synchronous(bool blue, const std::vector<kinematics::WheelLayout>& robots);
  ExternalTeam(const ExternalTeam&) = delete;
  ExternalTeam& operator=(const ExternalTeam&) = delete;

  void tick(const strategy::WorldSnapshot& snapshot, std::span<strategy::Command> commands) override;

  /// What the feedback reports, from the world and the team's robots' last answers
  /// (world robot index first_robot + number). Called by the run after each tick.
  void observe(const field::World& world, int first_robot, std::span<const proto::WheelOutput> outputs);

  /// A command from another protocol's port (grSim's), held like a RobotControl's from
  /// now_s. Errors (the command ignored): no such robot, a number not finite or beyond
  /// reason.
  Status command_robot(int number, const ExternalCommand& command, double now_s);
  /// A RobotControl from the synchronous simulation, at sim time now_s: its commands hold
  /// for hold_s (at least the usual 0.1 s); what is refused goes into response.errors.
  void apply(const proto::ssl::RobotControl& control, double now_s, double hold_s, proto::ssl::RobotControlResponse& response);
  /// Every robot's feedback, as a RobotControlResponse carries it.
  void add_feedback(proto::ssl::RobotControlResponse& response) const;
  /// The team's wheel layout for robot `number` if it has one wheel per quadrant of 4 (the
  /// wheel indices front_right, back_right, back_left, front_left), for wheel speeds.
  std::optional<std::array<int, 4>> quadrant_wheels(int number) const;
  const kinematics::Kinematics* kinematics_of(int number) const;

  const ExternalTeamStats& stats() const { return stats_; }
  /// The robot control port (0: a synchronous team has none).
  std::uint16_t port() const { return listener_ ? listener_->port() : 0; }
  /// The peer that controls the team, once one does.
  std::optional<UdpAddress> controller() const { return controller_.owner(); }

 private:
  ExternalTeam(std::optional<UdpListener> listener, bool blue, std::vector<std::optional<kinematics::Kinematics>> robots,
               std::optional<UdpAddress> controller);
  struct Held {
    strategy::Command command;
    bool global = false;           // vx/vy in F still to be turned into R at each tick
    double vx_field = 0, vy_field = 0;
    double until_s = -1;           // sim time the command holds until
  };
  void handle(const proto::ssl::RobotControl& control, double now_s, double hold_s, proto::ssl::RobotControlResponse& response);
  void reply(const UdpAddress& to, proto::ssl::RobotControlResponse& response);
  // Keeps `next` for robot n until now_s + hold_s; false (nothing kept) if beyond reason.
  bool hold(std::size_t n, Held next, double now_s, double hold_s);

  std::optional<UdpListener> listener_;  // none: commanded through apply()
  bool blue_ = true;
  std::vector<std::optional<kinematics::Kinematics>> robots_;  // per number; 4-wheel robots only
  PeerLock controller_;
  std::vector<Held> held_;
  struct Seen {
    bool ball_contact = false;
    std::string health = "healthy";
    double speed_scale = 1.0;
    bool omnidirectional = true;
    std::vector<std::string> wheels;
  };
  std::vector<Seen> seen_;
  ExternalTeamStats stats_;
};

}  // namespace omni::server::ssl
