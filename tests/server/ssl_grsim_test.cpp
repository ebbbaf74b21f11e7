// grSim's command port (issue #14), fed over real UDP with the tests' own encoding of both
// numberings of grSim_Robot_Command (tests/server/ssl_wire/grsim_wire.proto): commands reach
// the external team's robots as the conversions say, chips and teams not played from
// outside are refused, replacements teleport, a second peer is refused.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "kinematics/kinematics.hpp"
#include "server/match/match_setup.hpp"
#include "server/runtime/agent_link.hpp"
#include "server/ssl/grsim_port.hpp"
#include "tests/server/ssl_test_peer.hpp"
#include "tests/server/ssl_wire/grsim_wire.pb.h"

namespace omni::server {
namespace {

class SilentLink final : public AgentLink {
 public:
  void exchange(std::span<const proto::ControlTick>, std::span<proto::WheelOutput>, std::span<bool>) override {}
};

ssl_wire::GrCommandCurrent current(std::uint32_t id, float forward, float left, float w) {
  ssl_wire::GrCommandCurrent c;
  c.set_id(id);
  c.set_kickspeedx(0);
  c.set_kickspeedz(0);
  c.set_veltangent(forward);
  c.set_velnormal(left);
  c.set_velangular(w);
  c.set_spinner(false);
  c.set_wheelsspeed(false);
  return c;
}

// The commands the yellow external team gives at `time_s` (its strategy tick, as the
// match's host would call it).
std::vector<strategy::Command> commands_of(ssl::ExternalTeam& team, int robots, double time_s) {
  strategy::WorldSnapshot snapshot;
  snapshot.time_s = time_s;
  snapshot.ours.resize(static_cast<std::size_t>(robots));
  std::vector<strategy::Command> commands(static_cast<std::size_t>(robots));
  team.tick(snapshot, commands);
  return commands;
}

TEST(SslGrSim, BothNumberingsDriveTheExternalTeamAndReplacementsTeleport) {
  MatchRunOptions options;
  options.match.robots_per_team = 2;
  field::World world = field::World::create(match_world(options)).value();
  SilentLink link;
  Requests requests(world, link);
  const field::RobotSpec robot = match_robot(options, TeamColor::yellow, 0);
  auto yellow = ssl::ExternalTeam::open({{0x7f000001u, 0}, std::nullopt}, false, {robot.layout, robot.layout}).value();
  auto port = ssl::GrSimPort::open({true, {0x7f000001u, 0}}, {{true, 0}, {true, 1}, {false, 0}, {false, 1}}, nullptr,
                                   yellow.get())
                  .value();
  test::UdpPeer peer;

  // The current numbering: yellow 0 forward 1.2, left 0.4, turning 2; a chip refused.
  ssl_wire::GrPacketCurrent packet;
  packet.mutable_commands()->set_timestamp(0);
  packet.mutable_commands()->set_isteamyellow(true);
  *packet.mutable_commands()->add_robot_commands() = current(0, 1.2f, 0.4f, 2.0f);
  ssl_wire::GrCommandCurrent chip = current(1, 0, 0, 0);
  chip.set_kickspeedx(3);
  chip.set_kickspeedz(2);
  *packet.mutable_commands()->add_robot_commands() = chip;
  peer.send_to(port->port(), packet.SerializeAsString());
  // The classic numbering, for blue (not played from outside): refused.
  ssl_wire::GrPacketClassic blue;
  blue.mutable_commands()->set_timestamp(0);
  blue.mutable_commands()->set_isteamyellow(false);
  ssl_wire::GrCommandClassic& b = *blue.mutable_commands()->add_robot_commands();
  b.set_id(0);
  b.set_kickspeedx(0);
  b.set_kickspeedz(0);
  b.set_veltangent(1);
  b.set_velnormal(0);
  b.set_velangular(0);
  b.set_spinner(false);
  b.set_wheelsspeed(false);
  peer.send_to(port->port(), blue.SerializeAsString());
  port->drain(world, requests);
  std::vector<strategy::Command> c = commands_of(*yellow, 2, world.time_s());
  EXPECT_NEAR(c[0].vy_robot_mps, 1.2, 1e-6) << "veltangent is forward: R's y";
  EXPECT_NEAR(c[0].vx_robot_mps, -0.4, 1e-6) << "velnormal is left: −R's x";
  EXPECT_NEAR(c[0].omega_radps, 2.0, 1e-6);
  EXPECT_EQ(c[1].kick_speed_mps, 0.0) << "a chip is not kicked";
  EXPECT_EQ(port->stats().refused_commands, 2u) << "the chip and blue's command";
  // Held 0.1 s of sim time, then stop.
  EXPECT_EQ(commands_of(*yellow, 2, world.time_s() + 0.2)[0].vy_robot_mps, 0.0);

  // The classic numbering with wheel speeds, for yellow 1: the body velocity is D⁺ of the
  // rim speeds, wheel1 … 4 counter-clockwise from the front right one.
  const kinematics::Kinematics k = kinematics::Kinematics::create(robot.layout).value();
  const kinematics::BodyVector wanted = k.body_vector(0.3, -0.5, 1.0);
  const kinematics::WheelVector rim = k.wheel_speeds(wanted);  // omniteam's wheel order
  // The default robot's wheels by axis angle: 31° front right, 149° front left, 225° back
  // left, 315° back right — omniteam's wheels 1 … 4 are grSim's wheel1 … 4 here.
  ssl_wire::GrPacketClassic wheels;
  wheels.mutable_commands()->set_timestamp(0);
  wheels.mutable_commands()->set_isteamyellow(true);
  ssl_wire::GrCommandClassic& w = *wheels.mutable_commands()->add_robot_commands();
  w.set_id(1);
  w.set_kickspeedx(0);
  w.set_kickspeedz(0);
  w.set_veltangent(0);
  w.set_velnormal(0);
  w.set_velangular(0);
  w.set_spinner(true);
  w.set_wheelsspeed(true);
  const double r = robot.layout.wheel_radius_m;
  w.set_wheel1(static_cast<float>(rim(0) / r));
  w.set_wheel2(static_cast<float>(rim(1) / r));
  w.set_wheel3(static_cast<float>(rim(2) / r));
  w.set_wheel4(static_cast<float>(rim(3) / r));
  peer.send_to(port->port(), wheels.SerializeAsString());
  port->drain(world, requests);
  c = commands_of(*yellow, 2, world.time_s());
  EXPECT_NEAR(c[1].vx_robot_mps, 0.3, 1e-5);
  EXPECT_NEAR(c[1].vy_robot_mps, -0.5, 1e-5);
  EXPECT_NEAR(c[1].omega_radps, 1.0, 1e-4);
  EXPECT_TRUE(c[1].dribbler_on) << "spinner";
  EXPECT_EQ(port->stats().classic_commands, 1u);

  // Replacements: the ball with a velocity, yellow 1 at (1, −1) facing 90°, blue 1 off.
  ssl_wire::GrPacketCurrent replace;
  ssl_wire::GrReplacement& rp = *replace.mutable_replacement();
  rp.mutable_ball()->mutable_pos()->set_x(-1.5);
  rp.mutable_ball()->mutable_pos()->set_y(0.5);
  rp.mutable_ball()->mutable_vel()->set_x(1.0);
  rp.mutable_ball()->mutable_vel()->set_y(0.0);
  ssl_wire::GrRobot& y1 = *rp.add_robots();
  y1.set_x(1.0);
  y1.set_y(-1.0);
  y1.set_dir(90);
  y1.set_id(1);
  y1.set_yellowteam(true);
  ssl_wire::GrRobot& b1 = *rp.add_robots();
  b1.set_x(0);
  b1.set_y(0);
  b1.set_dir(0);
  b1.set_id(1);
  b1.set_yellowteam(false);
  b1.set_turnon(false);
  peer.send_to(port->port(), replace.SerializeAsString());
  port->drain(world, requests);
  EXPECT_NEAR(world.ball().position_field.x, -1.5, 1e-9);
  EXPECT_NEAR(world.ball().velocity_field.x, 1.0, 1e-9);
  EXPECT_NEAR(world.robot(3).pose_field.x_m, 1.0, 1e-9);
  EXPECT_NEAR(world.robot(3).pose_field.orientation_rad, std::numbers::pi / 2, 1e-9) << "dir is in degrees";
  EXPECT_FALSE(world.robot(1).present);

  // Another peer: refused for the team and for replacements; garbage counted.
  test::UdpPeer intruder("127.0.0.2");
  intruder.send_to(port->port(), packet.SerializeAsString());
  intruder.send_to(port->port(), replace.SerializeAsString());
  peer.send_to(port->port(), std::string("\xff\xff\xff", 3));
  port->drain(world, requests);
  EXPECT_EQ(port->stats().refused_peers, 2u);
  EXPECT_EQ(port->stats().malformed, 1u);
}

}  // namespace
}  // namespace omni::server

namespace omni::server {
namespace {

// The robot control port takes hostile input without harm: garbage and oversized lists are
// counted and not answered, numbers not finite or beyond reason are refused with BAD_VALUE
// and leave the robot's command as it was, an unknown robot is named.
TEST(SslExternalTeamInput, HostileRobotControlIsRefusedAndCounted) {
  MatchRunOptions options;
  options.match.robots_per_team = 2;
  const field::RobotSpec robot = match_robot(options, TeamColor::blue, 0);
  auto team = ssl::ExternalTeam::open({{0x7f000001u, 0}, std::nullopt}, true, {robot.layout, robot.layout}).value();
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_in self{};
  self.sin_family = AF_INET;
  self.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&self), sizeof self), 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  to.sin_port = htons(team->port());
  const auto send = [&](const std::string& bytes) {
    (void)::sendto(fd, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
  };
  const auto replies = [&] {
    std::vector<proto::ssl::RobotControlResponse> got;
    char buffer[65536];
    for (;;) {
      const ssize_t n = ::recv(fd, buffer, sizeof buffer, MSG_DONTWAIT);
      if (n < 0) break;
      got.emplace_back();
      EXPECT_TRUE(got.back().ParseFromArray(buffer, static_cast<int>(n)));
    }
    return got;
  };
  const auto tick = [&](double t) {
    strategy::WorldSnapshot snapshot;
    snapshot.time_s = t;
    snapshot.ours.resize(2);
    std::vector<strategy::Command> commands(2);
    team->tick(snapshot, commands);
    return commands;
  };
  // A good command first.
  proto::ssl::RobotControl good;
  auto& g = *good.add_robot_commands();
  g.set_id(1);
  g.mutable_move_command()->mutable_local_velocity()->set_forward(0.5f);
  send(good.SerializeAsString());
  EXPECT_NEAR(tick(0.0)[1].vy_robot_mps, 0.5, 1e-6);
  ASSERT_EQ(replies().size(), 1u);
  // Garbage, and a list longer than a team.
  send(std::string("\x0a\xff\xff\xff\xff\x0f", 6));
  proto::ssl::RobotControl many;
  for (int k = 0; k < 200; ++k) many.add_robot_commands()->set_id(0);
  send(many.SerializeAsString());
  // NaN, absurd speed, an unknown robot.
  proto::ssl::RobotControl bad;
  auto& nan = *bad.add_robot_commands();
  nan.set_id(1);
  nan.mutable_move_command()->mutable_local_velocity()->set_forward(std::nanf(""));
  auto& fast = *bad.add_robot_commands();
  fast.set_id(1);
  fast.mutable_move_command()->mutable_global_velocity()->set_vel_x(1e6f);
  auto& who = *bad.add_robot_commands();
  who.set_id(9);
  send(bad.SerializeAsString());
  const std::vector<strategy::Command> after = tick(0.05);
  EXPECT_NEAR(after[1].vy_robot_mps, 0.5, 1e-6) << "the refused commands left the good one in force";
  EXPECT_EQ(team->stats().malformed, 2u);
  const std::vector<proto::ssl::RobotControlResponse> r = replies();
  ASSERT_EQ(r.size(), 1u) << "garbage is not answered";
  std::vector<std::string> codes;
  for (const auto& e : r[0].errors()) codes.push_back(e.code());
  EXPECT_EQ(codes, (std::vector<std::string>{"BAD_VALUE", "BAD_VALUE", "UNKNOWN_ROBOT"}));
  EXPECT_EQ(r[0].feedback_size(), 2) << "every robot's feedback";
  ::close(fd);
}

}  // namespace
}  // namespace omni::server
