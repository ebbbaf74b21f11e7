#pragma once
// The SSL simulation protocol's synchronous mode (`--synchronous ADDRESS`; the protocol
// names no port, omniteam's default is 127.0.0.1:10310): the client steps the match, as a
// learning setup or a lockstep AI wants, as fast as both sides can go. The match's clock
// is lockstep (each tick waits for every agent), so the same requests on the same seed
// give the same match, to the state hash.
//
// One SimulationSyncRequest per UDP datagram; one SimulationSyncResponse back to its
// sender when the step is done:
//   sim_step [s]: the sim time to run, in whole control ticks (rounded to the nearest, at
//     least one; at most 10 s); left out or 0: one tick. Not finite or negative: nothing
//     runs, and the response says why (BAD_SIM_STEP).
//   robot_control: the external team's commands (the match's one team whose strategy is
//     "external"), as on its robot control port; they hold for the step (at least 0.1 s)
//     and take effect at the next command phase (the vision rate, 60 Hz): steps of whole
//     vision periods (1/60 s) see every command act from their first tick.
//   simulator_command: teleports as on the simulation control port, applied at the next
//     command phase too (before the referee and the strategies decide).
//   The response: every camera's detection frame of the world after the step (the
//     match's vision noise and drops, seeded: the same on every run), and a
//     RobotControlResponse with every error of the request (the simulator command's
//     among them, once applied) and the external team's feedback.
// Only the first peer (or the configured one) may step the match; others are refused and
// counted. With no request for idle_limit_s the match ends ("the synchronous client went
// quiet"); meanwhile the agents are kept from hearing silence (AgentLink::keep_alive).

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "proto/ssl/ssl_simulation_synchronous.pb.h"
#include "server/runtime/tick_loop.hpp"
#include "server/ssl/external_team.hpp"
#include "server/ssl/udp_listener.hpp"
#include "server/ssl/vision_capture.hpp"
#include "server/ssl/vision_publisher.hpp"

namespace omni::server::ssl {

inline constexpr UdpAddress kDefaultSynchronous{0x7f000001u, 10310};

struct SynchronousOptions {
  bool enabled = false;
  UdpAddress listen = kDefaultSynchronous;
  std::optional<UdpAddress> controller;  ///< only this peer (else: the first)
  double idle_limit_s = 60.0;            ///< no request this long (wall time): the match ends
  /// Errors: an idle limit not in 1 … 86400 s.
  Status check() const;
};

struct SynchronousStats {
  std::uint64_t requests = 0;       ///< SimulationSyncRequest messages read from the client
  std::uint64_t ticks = 0;          ///< control ticks run for them
  std::uint64_t teleports = 0;
  std::uint64_t refused_peers = 0;
  std::uint64_t malformed = 0;
  std::uint64_t errors = 0;         ///< errors answered
  std::uint64_t responses = 0;      ///< responses sent
  double waiting_s = 0;             ///< wall time spent waiting for requests
  bool went_quiet = false;          ///< the match ended because no request came for the idle limit
};

class SynchronousSimulation final : public RequestSource {
 public:
  /// robots: who each world robot is; team: the external team (null: none, and a
  /// robot_control is answered with an error); vision: the live vision output, if on (a
  /// config's vision_port moves it). Errors: the port cannot be bound.
  static Result<std::unique_ptr<SynchronousSimulation>> open(const SynchronousOptions& options,
                                                             std::vector<RobotIdentity> robots, VisionCapture capture,
                                                             ExternalTeam* team, VisionPublisher* vision = nullptr);
  SynchronousSimulation(const SynchronousSimulation&) = delete;
  SynchronousSimulation& operator=(const SynchronousSimulation&) = delete;

  /// The simulator commands of requests not yet applied.
  void drain(const field::World& world, Requests& requests) override;

  /// Serves requests, running the loop's ticks for each, until max_sim_s of sim time, the
  /// loop finishes, *stop becomes true, or the client goes quiet. Returns the wall time [s].
  double serve(TickLoop& loop, const field::World& world, double max_sim_s, const volatile bool* stop);

  const SynchronousStats& stats() const { return stats_; }
  std::uint16_t port() const { return listener_.port(); }
  std::optional<UdpAddress> controller() const { return controller_.owner(); }

 private:
  SynchronousSimulation(const SynchronousOptions& options, UdpListener listener, std::vector<RobotIdentity> robots,
                        VisionCapture capture, ExternalTeam* team, VisionPublisher* vision)
      : options_(options),
        listener_(std::move(listener)),
        robots_(std::move(robots)),
        capture_(std::move(capture)),
        team_(team),
        vision_(vision),
        controller_(options.controller) {}
  // Runs one request's step and answers it.
  void step(const proto::ssl::SimulationSyncRequest& request, const UdpAddress& from, TickLoop& loop,
            const field::World& world, std::uint64_t last_tick, const volatile bool* stop);

  SynchronousOptions options_;
  UdpListener listener_;
  std::vector<RobotIdentity> robots_;
  VisionCapture capture_;
  ExternalTeam* team_ = nullptr;
  VisionPublisher* vision_ = nullptr;
  PeerLock controller_;
  std::vector<proto::ssl::SimulatorCommand> pending_;  // applied at the next command phase
  proto::ssl::RobotControlResponse errors_;            // of the step in progress
  proto::ssl::SimulationSyncResponse response_;        // reused
  SynchronousStats stats_;
};

}  // namespace omni::server::ssl
