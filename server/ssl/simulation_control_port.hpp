#pragma once
// The SSL simulation protocol's simulation control (opt-in, `ssl.simulation_control`,
// conventionally 127.0.0.1:10300): SimulatorCommand datagrams in, a SimulatorResponse
// back to the sender. Its teleports enter the match through the tick's requests, drained
// first in each command phase (the referee and the strategies then see the world as
// placed), and are listed in the tick's record like the referee's.
//   teleport_ball: x, y [m] (a coordinate left out keeps the ball's), vx, vy [m/s], roll
//     (rolling, else sliding); a height (z, vz ≠ 0), teleport_safely or by_force is
//     answered with an error (…_UNSUPPORTED) and the ball placed on the floor as asked.
//   teleport_robot: id (team, number), x, y [m], orientation [rad] (left out: kept);
//     present false takes the robot off the field (its agent stays connected), true puts
//     it back; velocities ≠ 0 and by_force are answered with errors (robots are placed at
//     rest; by_force is not teleported).
//   simulation_speed: a realtime match's pace, 0.05 … 10 sim seconds per wall second (the
//     agents keep up as far as the machine lets them; the summary's link counts say how
//     well); in a lockstep match (as fast as the agents answer) SIMULATION_SPEED_UNSUPPORTED.
//   config: vision_port moves the live vision output to that port of its address; the
//     geometry, robot specs and realism are the match configuration's, fixed when it
//     starts: CONFIG_GEOMETRY_UNSUPPORTED, CONFIG_ROBOT_SPECS_UNSUPPORTED,
//     CONFIG_REALISM_UNSUPPORTED.
// Only the first peer (or the configured one) may use it; anyone else is refused, counted.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "proto/ssl/ssl_simulation_control.pb.h"
#include "server/runtime/clock_driver.hpp"
#include "server/runtime/tick_record.hpp"
#include "server/ssl/udp_listener.hpp"
#include "server/ssl/vision_packets.hpp"
#include "server/ssl/vision_publisher.hpp"

namespace omni::server::ssl {

inline constexpr UdpAddress kDefaultSimulationControl{0x7f000001u, 10300};

struct SimulationControlOptions {
  bool enabled = false;
  UdpAddress listen = kDefaultSimulationControl;
  std::optional<UdpAddress> controller;  ///< only this peer (else: the first)
};

struct SimulationControlStats {
  std::uint64_t commands = 0;       ///< SimulatorCommand messages read from the controller
  std::uint64_t teleports = 0;      ///< ball and robot placements requested
  std::uint64_t refused_peers = 0;
  std::uint64_t malformed = 0;
  std::uint64_t errors = 0;
  std::uint64_t responses = 0;
};

/// More robot teleports than this in one command: refused as malformed.
inline constexpr int kMaxTeleportsPerMessage = 64;

/// Applies a SimulatorCommand's teleports through `requests` (robots: who each world robot
/// is); what omniteam cannot do is added to `errors`. Returns the teleports requested.
/// The simulation control port and the synchronous simulation both use it.
/// What a SimulatorCommand may change besides the world: the realtime clock's pace
/// (simulation_speed, 0.05 … 10 sim seconds per wall second; null: the match's speed
/// cannot be set, and no_pace says why) and the live vision output (config.vision_port;
/// null: vision output is off).
struct SimulatorTargets {
  ClockPace* pace = nullptr;
  const char* no_pace = "a lockstep match runs as fast as its agents answer: the speed is a realtime match's";
  VisionPublisher* vision = nullptr;
};

int apply_simulator_command(const proto::ssl::SimulatorCommand& command, const field::World& world,
                            std::span<const RobotIdentity> robots, Requests& requests,
                            google::protobuf::RepeatedPtrField<proto::ssl::SimulatorError>& errors,
                            const SimulatorTargets& targets);

class SimulationControlPort final : public RequestSource {
 public:
  /// robots: who each world robot is. Errors: the port cannot be bound.
  static Result<std::unique_ptr<SimulationControlPort>> open(const SimulationControlOptions& options,
                                                             std::vector<RobotIdentity> robots, SimulatorTargets targets = {});
  SimulationControlPort(const SimulationControlPort&) = delete;
  SimulationControlPort& operator=(const SimulationControlPort&) = delete;

  void drain(const field::World& world, Requests& requests) override;

  const SimulationControlStats& stats() const { return stats_; }
  std::uint16_t port() const { return listener_.port(); }
  std::optional<UdpAddress> controller() const { return controller_.owner(); }

 private:
  SimulationControlPort(UdpListener listener, std::vector<RobotIdentity> robots, std::optional<UdpAddress> controller,
                        SimulatorTargets targets)
      : listener_(std::move(listener)), robots_(std::move(robots)), controller_(controller), targets_(targets) {}

  UdpListener listener_;
  std::vector<RobotIdentity> robots_;
  PeerLock controller_;
  SimulatorTargets targets_;
  SimulationControlStats stats_;
};

}  // namespace omni::server::ssl
