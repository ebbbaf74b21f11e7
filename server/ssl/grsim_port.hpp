#pragma once
// grSim's command port (opt-in, `ssl.grsim`, conventionally 127.0.0.1:20011): grSim_Packet
// datagrams, for software written against grSim. Commands drive an external team's robots
// (a team whose strategy is "external"), the same as the simulation protocol's:
//   veltangent (forward) and velnormal (left) [m/s] → frame R: vx = −velnormal,
//   vy = veltangent; velangular [rad/s]; kickspeedx [m/s] arms the straight kicker;
//   kickspeedz > 0 (a chip) is refused, not kicked; spinner turns the dribbler on;
//   wheelsspeed with wheel1 … wheel4 [rad/s of the wheel]: 4-wheel robots with one wheel
//   per quadrant of R only, wheel1 … 4 counter-clockwise from the front right one (front
//   right, front left, back left, back right), positive along each wheel's drive
//   direction; the body velocity is D⁺ of the rim speeds.
// Both numberings of grSim_Robot_Command in use are read (by field 4's wire type: a float
// in the classic one, an enum in the current one). Replacements teleport through the tick's
// requests: a robot to x, y [m], dir [degree] (turnon false: off the field), the ball to
// pos [m] with vel [m/s].
// grSim sends no reply: what is refused is counted. Each team is commanded only from the
// first peer that commands it, replacements only from the first peer that sends one.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "server/runtime/tick_record.hpp"
#include "server/ssl/external_team.hpp"
#include "server/ssl/udp_listener.hpp"
#include "server/ssl/vision_packets.hpp"

namespace omni::server::ssl {

inline constexpr UdpAddress kDefaultGrSim{0x7f000001u, 20011};

struct GrSimOptions {
  bool enabled = false;
  UdpAddress listen = kDefaultGrSim;
};

struct GrSimStats {
  std::uint64_t packets = 0;          ///< grSim_Packet datagrams read
  std::uint64_t robot_commands = 0;   ///< applied
  std::uint64_t classic_commands = 0; ///< of those, in the classic numbering
  std::uint64_t replacements = 0;     ///< teleports requested
  std::uint64_t refused_peers = 0;
  std::uint64_t malformed = 0;
  std::uint64_t refused_commands = 0; ///< a team that is not external, no such robot, a chip, a bad number
};

class GrSimPort final : public RequestSource {
 public:
  /// robots: who each world robot is; blue, yellow: the external teams (null: not external).
  static Result<std::unique_ptr<GrSimPort>> open(const GrSimOptions& options, std::vector<RobotIdentity> robots,
                                                 ExternalTeam* blue, ExternalTeam* yellow);
  GrSimPort(const GrSimPort&) = delete;
  GrSimPort& operator=(const GrSimPort&) = delete;

  void drain(const field::World& world, Requests& requests) override;

  const GrSimStats& stats() const { return stats_; }
  std::uint16_t port() const { return listener_.port(); }

 private:
  GrSimPort(UdpListener listener, std::vector<RobotIdentity> robots, ExternalTeam* blue, ExternalTeam* yellow)
      : listener_(std::move(listener)), robots_(std::move(robots)), blue_(blue), yellow_(yellow) {}
  void command(const std::string& bytes, bool yellow, double now_s);

  UdpListener listener_;
  std::vector<RobotIdentity> robots_;
  ExternalTeam* blue_ = nullptr;
  ExternalTeam* yellow_ = nullptr;
  PeerLock blue_peer_, yellow_peer_, replacement_peer_;
  GrSimStats stats_;
};

}  // namespace omni::server::ssl
