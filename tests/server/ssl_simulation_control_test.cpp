// The SSL simulation protocol's simulation control (issue #14): teleports of the ball and
// the robots, taking robots off and back, the errors for what omniteam does not do, and the
// first peer's lock — driven over real UDP into a real world through the tick's requests
// (the link here is a stand-in that is never exchanged with; the end-to-end match with an
// external team is in ssl_external_team_test.cpp).

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/match/match_setup.hpp"
#include "server/runtime/agent_link.hpp"
#include "server/ssl/simulation_control_port.hpp"
#include "server/ssl/vision_publisher.hpp"
#include "tests/server/ssl_test_peer.hpp"

namespace omni::server {
namespace {

// A simulation-control client: SimulatorCommands out, SimulatorResponses back.
class Peer : public test::UdpPeer {
 public:
  using test::UdpPeer::UdpPeer;
  void send(std::uint16_t port, const proto::ssl::SimulatorCommand& c) const { send_to(port, c.SerializeAsString()); }
  std::vector<proto::ssl::SimulatorResponse> replies() const {
    std::vector<proto::ssl::SimulatorResponse> got;
    for (const std::string& bytes : drain()) {
      got.emplace_back();
      EXPECT_TRUE(got.back().ParseFromString(bytes));
    }
    return got;
  }
};

class IdleLink final : public AgentLink {
 public:
  void exchange(std::span<const proto::ControlTick>, std::span<proto::WheelOutput>, std::span<bool>) override {}
  void release(int robot) override { released.push_back(robot); }
  std::vector<int> released;
};

// A match's world with robots_per_team a side, an idle link, the requests over both, and
// the options of a simulation control port on a free loopback port.
struct ControlRig {
  static MatchRunOptions with(int robots_per_team) {
    MatchRunOptions options;
    options.match.robots_per_team = robots_per_team;
    return options;
  }
  explicit ControlRig(int robots_per_team)
      : world(field::World::create(match_world(with(robots_per_team))).value()), requests(world, link) {
    port_options.enabled = true;
    port_options.listen = {0x7f000001u, 0};
  }
  field::World world;
  IdleLink link;
  Requests requests;
  ssl::SimulationControlOptions port_options;
};

std::set<std::string> codes(const std::vector<proto::ssl::SimulatorResponse>& replies) {
  std::set<std::string> c;
  for (const auto& r : replies) {
    for (const auto& e : r.errors()) c.insert(e.code());
  }
  return c;
}

TEST(SslSimulationControl, TeleportsGoThroughTheRequestsAndWhatIsNotDoneIsAnError) {
  ControlRig rig(2);
  field::World& world = rig.world;
  IdleLink& link = rig.link;
  Requests& requests = rig.requests;
  const ssl::SimulationControlOptions& o = rig.port_options;
  auto port = ssl::SimulationControlPort::open(o, {{true, 0}, {true, 1}, {false, 0}, {false, 1}}).value();
  Peer peer;
  Peer intruder("127.0.0.2");

  proto::ssl::SimulatorCommand c;
  proto::ssl::TeleportBall& ball = *c.mutable_control()->mutable_teleport_ball();
  ball.set_x(1.25f);
  ball.set_y(-0.5f);
  ball.set_vx(2.0f);
  ball.set_roll(true);
  proto::ssl::TeleportRobot& yellow1 = *c.mutable_control()->add_teleport_robot();
  yellow1.mutable_id()->set_team(proto::ssl::YELLOW);
  yellow1.mutable_id()->set_id(1);
  yellow1.set_x(-2.0f);
  yellow1.set_y(1.0f);
  yellow1.set_orientation(1.5f);
  yellow1.set_v_x(1.0f);  // not done: an error, placed at rest
  proto::ssl::TeleportRobot& blue0 = *c.mutable_control()->add_teleport_robot();
  blue0.mutable_id()->set_team(proto::ssl::BLUE);
  blue0.mutable_id()->set_id(0);
  blue0.set_present(false);
  proto::ssl::TeleportRobot& nobody = *c.mutable_control()->add_teleport_robot();
  nobody.mutable_id()->set_team(proto::ssl::BLUE);
  nobody.mutable_id()->set_id(9);
  c.mutable_control()->set_simulation_speed(2.0f);
  peer.send(port->port(), c);
  port->drain(world, requests);

  EXPECT_NEAR(world.ball().position_field.x, 1.25, 1e-6);
  EXPECT_NEAR(world.ball().position_field.y, -0.5, 1e-6);
  EXPECT_NEAR(world.ball().velocity_field.x, 2.0, 1e-6);
  const field::Pose& y1 = world.robot(3).pose_field;
  EXPECT_NEAR(y1.x_m, -2.0, 1e-6);
  EXPECT_NEAR(y1.y_m, 1.0, 1e-6);
  EXPECT_NEAR(y1.orientation_rad, 1.5, 1e-6);
  EXPECT_FALSE(world.robot(0).present) << "present: false takes blue 0 off";
  EXPECT_TRUE(link.released.empty()) << "its agent stays connected";
  ASSERT_EQ(requests.placements().size(), 3u) << "ball, yellow 1, blue 0: listed in the tick's record";
  const std::vector<proto::ssl::SimulatorResponse> replies = peer.replies();
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(codes(replies), (std::set<std::string>{"ROBOT_VELOCITY_UNSUPPORTED", "UNKNOWN_ROBOT", "SIMULATION_SPEED_UNSUPPORTED"}));

  // Put back, a coordinate left out is kept; a ball in the air and by_force are errors.
  proto::ssl::SimulatorCommand back;
  proto::ssl::TeleportRobot& b0 = *back.mutable_control()->add_teleport_robot();
  b0.mutable_id()->set_team(proto::ssl::BLUE);
  b0.mutable_id()->set_id(0);
  b0.set_present(true);
  b0.set_x(0.5f);
  b0.set_y(0.25f);
  proto::ssl::TeleportBall& high = *back.mutable_control()->mutable_teleport_ball();
  high.set_z(0.3f);
  high.set_y(0.75f);
  proto::ssl::TeleportRobot& pushed = *back.mutable_control()->add_teleport_robot();
  pushed.mutable_id()->set_team(proto::ssl::YELLOW);
  pushed.mutable_id()->set_id(0);
  pushed.set_by_force(true);
  const field::Pose yellow0_before = world.robot(2).pose_field;
  requests.clear();
  peer.send(port->port(), back);
  port->drain(world, requests);
  EXPECT_TRUE(world.robot(0).present);
  EXPECT_NEAR(world.robot(0).pose_field.x_m, 0.5, 1e-6);
  EXPECT_NEAR(world.ball().position_field.x, 1.25, 1e-6) << "x left out: kept";
  EXPECT_NEAR(world.ball().position_field.y, 0.75, 1e-6);
  EXPECT_EQ(world.robot(2).pose_field.x_m, yellow0_before.x_m) << "by_force: not teleported";
  EXPECT_EQ(codes(peer.replies()), (std::set<std::string>{"BALL_HEIGHT_UNSUPPORTED", "BY_FORCE_UNSUPPORTED"}));

  // Another peer is refused and not answered; garbage is counted.
  proto::ssl::SimulatorCommand theirs;
  theirs.mutable_control()->mutable_teleport_ball()->set_x(-3.0f);
  intruder.send(port->port(), theirs);
  peer.send(port->port(), theirs);  // the controller's own, to see the intruder's was read first
  const Peer same_host_other_port;
  same_host_other_port.send(port->port(), theirs);  // the controller is address and port: refused too
  port->drain(world, requests);
  EXPECT_EQ(port->stats().refused_peers, 2u);
  EXPECT_TRUE(intruder.replies().empty());
  EXPECT_NEAR(world.ball().position_field.x, -3.0, 1e-6) << "the controller's teleport";
  EXPECT_EQ(port->stats().commands, 3u);
}

TEST(SslSimulationControl, TheSimulationSpeedIsARealtimeMatchsPace) {
  ControlRig rig(1);
  field::World& world = rig.world;
  Requests& requests = rig.requests;
  const ssl::SimulationControlOptions& o = rig.port_options;
  ClockPace pace;
  ssl::SimulatorTargets targets;
  targets.pace = &pace;
  auto port = ssl::SimulationControlPort::open(o, {{true, 0}, {false, 0}}, targets).value();
  Peer peer;
  const auto ask = [&](float speed) {
    proto::ssl::SimulatorCommand c;
    c.mutable_control()->set_simulation_speed(speed);
    peer.send(port->port(), c);
    port->drain(world, requests);
    return codes(peer.replies());
  };
  EXPECT_TRUE(ask(2.5f).empty());
  EXPECT_DOUBLE_EQ(pace.speed, 2.5);
  for (const float bad : {0.0f, -1.0f, 50.0f, std::nanf("")}) {
    EXPECT_EQ(ask(bad), std::set<std::string>{"BAD_VALUE"}) << bad;
    EXPECT_DOUBLE_EQ(pace.speed, 2.5) << "a bad speed leaves the pace as it was";
  }
  EXPECT_TRUE(ask(0.5f).empty());
  EXPECT_DOUBLE_EQ(pace.speed, 0.5);
}

TEST(SslSimulationControl, TheVisionPortIsSetAndTheRestOfTheConfigurationIsTheMatchs) {
  ControlRig rig(1);
  field::World& world = rig.world;
  Requests& requests = rig.requests;
  test::UdpPeer first, second;
  ssl::VisionOutputOptions vo;
  vo.mode = ssl::OutputMode::unicast;
  vo.address = {0x7f000001u, first.port()};
  auto vision = ssl::VisionPublisher::create(vo, {}, world, {{true, 0}, {false, 0}}, 0.0).value();
  const ssl::SimulationControlOptions& o = rig.port_options;
  ssl::SimulatorTargets targets;
  targets.vision = vision.get();
  auto port = ssl::SimulationControlPort::open(o, {{true, 0}, {false, 0}}, targets).value();
  Peer peer;
  vision->after_tick(TickRecord{}, world);
  EXPECT_FALSE(first.drain().empty()) << "vision goes to its configured port first";

  proto::ssl::SimulatorCommand c;
  c.mutable_config()->set_vision_port(second.port());
  c.mutable_config()->set_geometry(std::string("\x0a\x00", 2));
  c.mutable_config()->add_robot_specs(std::string("\x0a\x00", 2));
  c.mutable_config()->set_realism_config(std::string());
  peer.send(port->port(), c);
  port->drain(world, requests);
  EXPECT_EQ(codes(peer.replies()), (std::set<std::string>{"CONFIG_GEOMETRY_UNSUPPORTED", "CONFIG_ROBOT_SPECS_UNSUPPORTED",
                                                          "CONFIG_REALISM_UNSUPPORTED"}));
  EXPECT_EQ(vision->address().port, second.port());
  vision->after_tick(TickRecord{}, world);
  EXPECT_FALSE(second.drain().empty()) << "the geometry, then detections, to the new port";
  EXPECT_TRUE(first.drain().empty()) << "nothing more to the old one";

  proto::ssl::SimulatorCommand zero;
  zero.mutable_config()->set_vision_port(0);
  peer.send(port->port(), zero);
  port->drain(world, requests);
  EXPECT_EQ(codes(peer.replies()), std::set<std::string>{"BAD_VALUE"});
  EXPECT_EQ(vision->address().port, second.port()) << "a bad port leaves the output where it was";

  // With vision off there is no port to set: said so.
  auto without = ssl::SimulationControlPort::open(o, {{true, 0}, {false, 0}}).value();
  peer.send(without->port(), c);
  without->drain(world, requests);
  EXPECT_EQ(codes(peer.replies()).count("VISION_OFF"), 1u);
}

TEST(SslSimulationControl, ARealtimeMatchRunsAtTheSpeedAsked) {
  // A whole realtime match (agent processes), asked through the simulation control to run
  // at 3 times the wall clock: it does (within what pacing allows), and says so.
  const std::uint16_t port = test::free_udp_port();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("omni_speed_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string summary_path = (dir / "summary.json").string();
  const double asked = 3.0;
  const pid_t match = test::start({OMNITEAM, "match", "--robots-per-team", "1", "--blue", "idle", "--yellow", "idle", "--clock",
                                   "realtime", "--duration-s", "6", "--quiet", "--summary-json", summary_path,
                                   "--simulation-control", "127.0.0.1:" + std::to_string(port)});
  ASSERT_GT(match, 0);
  Peer client;
  proto::ssl::SimulatorCommand c;
  c.mutable_control()->set_simulation_speed(static_cast<float>(asked));
  bool answered = false;
  for (int k = 0; k < 200 && !answered; ++k) {  // until the match is up and answers
    client.send(port, c);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const std::vector<proto::ssl::SimulatorResponse> replies = client.replies();
    answered = !replies.empty();
    if (answered) {
      EXPECT_EQ(replies[0].errors_size(), 0);
    }
  }
  ASSERT_TRUE(answered) << "the simulation control did not answer";
  ASSERT_EQ(test::finish(match), 0);
  std::ifstream in(summary_path);
  const nlohmann::json summary = nlohmann::json::parse(in);
  EXPECT_DOUBLE_EQ(summary["simulation_control"]["speed"].get<double>(), asked);
  // 6 s of sim time, the first part at 1× until the request came: faster than 1×, not
  // faster than asked. A loaded machine may not keep a 333 µs period; the wall time the
  // schedule gave up catching up is reported, and the pace is what it kept besides.
  const double paced = summary["pace"]["paced_real_time_factor"].get<double>();
  EXPECT_GT(paced, asked / 2) << summary["pace"].dump();
  EXPECT_LT(paced, asked * 1.05) << summary["pace"].dump();
  EXPECT_LT(summary["real_time_factor"].get<double>(), asked * 1.05) << "never faster than asked";
  EXPECT_NEAR(summary["real_time_factor"].get<double>(),
              summary["sim_time_s"].get<double>() / summary["wall_time_s"].get<double>(), 1e-9);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace omni::server
