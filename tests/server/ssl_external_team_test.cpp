// Teams played by outside software (issue #14): this test is both teams' AI. It starts a
// whole realtime match (omniteam, its server and one agent process per robot) with both
// teams external, watches the SSL-Vision packets, drives blue 0 through the SSL simulation
// protocol's robot control, closing the loop on what it sees (a global-velocity go-to, a
// local-velocity run along the heading, wheel velocities), and yellow 0 through grSim's
// packets; it teleports the ball through the simulation control, gets the error codes for
// what omniteam cannot do, sees another peer refused, and hears of a motor fault in blue
// 0's feedback. All messages are read and written with the tests' own schema
// (tests/server/ssl_wire/).

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/server/ssl_test_peer.hpp"
#include "tests/server/ssl_wire/grsim_wire.pb.h"
#include "tests/server/ssl_wire/referee_wire.pb.h"
#include "tests/server/ssl_wire/simulation_wire.pb.h"
#include "tests/server/ssl_wire/vision_wire.pb.h"

namespace {

using Clock = std::chrono::steady_clock;

using Socket = omni::test::UdpPeer;
using omni::test::finish;
using omni::test::free_udp_port;
using omni::test::start;

struct Pose {
  double x_m = 0, y_m = 0, orientation_rad = 0, t_s = -1;
};

std::string control(std::uint32_t id, const std::function<void(ssl_wire::SimRobotCommand&)>& fill) {
  ssl_wire::SimRobotControl c;
  ssl_wire::SimRobotCommand& r = *c.add_robot_commands();
  r.set_id(id);
  fill(r);
  return c.SerializeAsString();
}

// `omniteam replay LOG --verify`: its exit code and what it printed.
std::pair<int, std::string> verify(const std::string& log) {
  const std::string out = log + ".verify.txt";
  const int code = finish(start({OMNITEAM, "replay", log, "--verify"}, out));
  std::ifstream in(out);
  return {code, std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>())};
}

std::string global_velocity(double vx, double vy, double w) {
  return control(0, [&](ssl_wire::SimRobotCommand& r) {
    auto& v = *r.mutable_move_command()->mutable_global_velocity();
    v.set_vel_x(static_cast<float>(vx));
    v.set_vel_y(static_cast<float>(vy));
    v.set_vel_angular(static_cast<float>(w));
  });
}

// The test is the game controller: FORCE_START lets play run, STOP (with a score) stops
// every robot, another peer's FORCE_START is refused, POST_GAME ends the match.
TEST(SslExternalReferee, AGameControllersStopStopsPlayAndItsScoreAndEndAreTheMatchs) {
  Socket vision;
  Socket controller;
  Socket intruder("127.0.0.2");
  const std::uint16_t input_port = free_udp_port();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("omni_gc_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string summary_path = (dir / "summary.json").string();
  const pid_t match = start({OMNITEAM, "match", "--robots-per-team", "2", "--blue", "basic", "--yellow", "basic", "--clock",
                             "realtime", "--duration-s", "10", "--quiet", "--summary-json", summary_path, "--vision", "unicast",
                             "--vision-address", "127.0.0.1:" + std::to_string(vision.port()), "--referee", "external",
                             "--referee-input", "127.0.0.1:" + std::to_string(input_port), "--log", (dir / "gc.omlog").string()});
  ASSERT_GT(match, 0);
  // Vision: every robot's position per frame, and the sim time.
  std::optional<double> first_capture;
  double now_s = -1;
  std::vector<std::pair<double, std::vector<std::pair<double, double>>>> frames;  // (t, robot positions)
  const auto look = [&] {
    for (const std::string& bytes : vision.drain()) {
      ssl_wire::Wrapper w;
      ASSERT_TRUE(w.ParseFromString(bytes));
      if (!w.has_detection()) continue;
      if (!first_capture) first_capture = w.detection().t_capture();
      now_s = w.detection().t_capture() - *first_capture;
      std::vector<std::pair<double, double>> robots;
      for (const auto* team : {&w.detection().robots_blue(), &w.detection().robots_yellow()}) {
        for (const ssl_wire::Robot& r : *team) robots.emplace_back(r.x() / 1000, r.y() / 1000);
      }
      frames.emplace_back(now_s, robots);
    }
  };
  // The fastest robot's speed over the last 0.1 s of frames.
  const auto fastest = [&] {
    if (frames.size() < 8) return 0.0;
    const auto& a = frames[frames.size() - 7];
    const auto& b = frames.back();
    double top = 0;
    for (std::size_t k = 0; k < a.second.size() && k < b.second.size(); ++k) {
      top = std::max(top, std::hypot(b.second[k].first - a.second[k].first, b.second[k].second - a.second[k].second) /
                              (b.first - a.first));
    }
    return top;
  };
  std::uint32_t counter = 0;
  ssl_wire::RefereeMessage::Command command = ssl_wire::RefereeMessage::STOP;
  int blue_score = 0;
  auto stage = ssl_wire::RefereeMessage::NORMAL_FIRST_HALF;
  const auto message = [&](ssl_wire::RefereeMessage::Command c) {
    ssl_wire::RefereeMessage m;
    m.set_packet_timestamp(0);
    m.set_stage(stage);
    m.set_command(c);
    m.set_command_counter(counter);
    m.set_command_timestamp(0);
    for (auto* team : {m.mutable_blue(), m.mutable_yellow()}) {
      team->set_name("");
      team->set_score(team == m.mutable_blue() ? static_cast<std::uint32_t>(blue_score) : 0);
      team->set_red_cards(0);
      team->set_yellow_cards(0);
      team->set_timeouts(4);
      team->set_timeout_time(0);
      team->set_goalkeeper(0);
    }
    return m.SerializeAsString();
  };
  const auto call = [&](ssl_wire::RefereeMessage::Command c) {
    command = c;
    ++counter;
  };
  const auto run_until = [&](double sim_s, const std::function<void()>& each) {
    const auto give_up = Clock::now() + std::chrono::seconds(30);
    auto next_send = Clock::now();
    while (now_s < sim_s && Clock::now() < give_up) {
      look();
      if (Clock::now() >= next_send) {
        controller.send_to(input_port, message(command));  // 10 Hz, as a game controller
        next_send += std::chrono::milliseconds(100);
      }
      if (each) each();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  };
  call(ssl_wire::RefereeMessage::STOP);
  run_until(1.0, {});
  ASSERT_GE(now_s, 1.0) << "no vision from the match";
  EXPECT_LT(fastest(), 0.05) << "stopped before the game controller starts play";
  call(ssl_wire::RefereeMessage::FORCE_START);
  double top_running = 0;
  run_until(3.0, [&] { top_running = std::max(top_running, fastest()); });
  EXPECT_GT(top_running, 0.5) << "FORCE_START: the robots play";
  call(ssl_wire::RefereeMessage::STOP);
  blue_score = 2;
  const double stopped_at = now_s;
  run_until(stopped_at + 1.2, {});
  EXPECT_LT(fastest(), 0.05) << "STOP: every robot stands within 1.2 s (decelerating at the monitor's limit)";
  // Another peer's FORCE_START is refused: play stays stopped.
  run_until(now_s + 0.6, [&] { intruder.send_to(input_port, message(ssl_wire::RefereeMessage::FORCE_START)); });
  EXPECT_LT(fastest(), 0.05) << "another peer's call was followed";
  stage = ssl_wire::RefereeMessage::POST_GAME;
  call(ssl_wire::RefereeMessage::HALT);
  for (int k = 0; k < 5; ++k) {  // the match ends on it: vision stops, so the wall clock paces these
    controller.send_to(input_port, message(command));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(finish(match), 0);
  std::ifstream in(summary_path);
  const nlohmann::json summary = nlohmann::json::parse(in);
  EXPECT_EQ(summary["score"]["blue"].get<int>(), 2) << "the game controller's score";
  EXPECT_TRUE(summary["finished"].get<bool>()) << "POST_GAME ends the match";
  EXPECT_LT(summary["sim_time_s"].get<double>(), 9.0);
  EXPECT_GT(summary["referee_input"]["refused_peers"].get<int>(), 0);
  EXPECT_GT(summary["referee_input"]["messages"].get<int>(), 20);
  // Its calls are in the log: the match re-simulates, the game controller's score and end included.
  const auto [code, said] = verify((dir / "gc.omlog").string());
  EXPECT_EQ(code, 0) << said;
  EXPECT_NE(said.find("verify: OK"), std::string::npos) << said;
  std::filesystem::remove_all(dir);
}

TEST(SslExternalTeam, OutsideSoftwareDrivesARobotThroughItsAgentAndHearsOfItsFault) {
  Socket vision;
  Socket client;
  Socket intruder("127.0.0.2");
  ASSERT_TRUE(vision.bound() && client.bound());
  const std::uint16_t control_port = free_udp_port();
  const std::uint16_t simulation_port = free_udp_port();
  const std::uint16_t grsim_port = free_udp_port();
  const std::uint16_t yellow_port = free_udp_port();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("omni_external_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string summary_path = (dir / "summary.json").string();
  const double fault_s = 5.0;
  std::vector<std::string> args = {OMNITEAM, "match", "--robots-per-team", "1", "--blue", "external", "--yellow", "external",
                                   "--clock", "realtime", "--duration-s", "13", "--quiet", "--summary-json", summary_path,
                                   "--vision", "unicast", "--vision-address", "127.0.0.1:" + std::to_string(vision.port()),
                                   "--blue-control", "127.0.0.1:" + std::to_string(control_port),
                                   "--simulation-control", "127.0.0.1:" + std::to_string(simulation_port),
                                   "--grsim", "127.0.0.1:" + std::to_string(grsim_port),
                                   "--yellow-control", "127.0.0.1:" + std::to_string(yellow_port),
                                   "--fault", "blue:0:motor1:open@5s", "--log", (dir / "external.omlog").string()};
  const pid_t match = start(args);
  ASSERT_GE(match, 0);
  // What the test sees: blue 0's pose and the ball from vision, sim time from the frames'
  // capture times.
  Pose seen;
  Pose yellow_seen;
  double ball_x = 0, ball_y = 0;
  std::optional<double> first_capture;
  const auto look = [&] {
    for (const std::string& bytes : vision.drain()) {
      ssl_wire::Wrapper w;
      ASSERT_TRUE(w.ParseFromString(bytes));
      if (!w.has_detection()) continue;
      if (!first_capture) first_capture = w.detection().t_capture();
      if (w.detection().balls_size() > 0) {
        ball_x = w.detection().balls(0).x() / 1000;
        ball_y = w.detection().balls(0).y() / 1000;
      }
      for (const ssl_wire::Robot& r : w.detection().robots_yellow()) {
        if (r.robot_id() == 0) yellow_seen = {r.x() / 1000, r.y() / 1000, r.orientation(), w.detection().t_capture() - *first_capture};
      }
      for (const ssl_wire::Robot& r : w.detection().robots_blue()) {
        if (r.robot_id() == 0) seen = {r.x() / 1000, r.y() / 1000, r.orientation(), w.detection().t_capture() - *first_capture};
      }
    }
  };
  std::vector<ssl_wire::SimRobotControlResponse> responses;
  std::vector<double> response_times;
  const auto hear = [&] {
    for (const std::string& bytes : client.drain()) {
      ssl_wire::SimRobotControlResponse r;
      ASSERT_TRUE(r.ParseFromString(bytes)) << r.InitializationErrorString();
      responses.push_back(r);
      response_times.push_back(seen.t_s);
    }
  };
  const auto wait_until = [&](double sim_s, const std::function<void()>& each) {
    const auto give_up = Clock::now() + std::chrono::seconds(30);
    while (seen.t_s < sim_s && Clock::now() < give_up) {
      look();
      hear();
      if (each) each();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  };
  wait_until(1.0, {});
  ASSERT_GE(seen.t_s, 1.0) << "no vision from the match";

  // What omniteam cannot do is answered with an error code; another peer is refused.
  client.send_to(control_port, control(0, [](ssl_wire::SimRobotCommand& r) {
                   r.set_kick_speed(3);
                   r.set_kick_angle(30);
                 }));
  client.send_to(control_port, control(7, [](ssl_wire::SimRobotCommand& r) { r.set_dribbler_speed(100); }));
  for (int k = 0; k < 5; ++k) intruder.send_to(control_port, global_velocity(1.0, 0, 0));

  // The simulation control teleports the ball (metres, as the protocol has it).
  {
    Socket simulation_client;
    std::string teleport;
    {
      // SimulatorCommand{control{teleport_ball{x: 1.0, y: 1.5}}}, encoded by hand from the
      // public field numbers (control = 1, teleport_ball = 1; x = 1, y = 2, floats).
      const auto fixed32 = [](float v) {
        std::string b(4, '\0');
        std::memcpy(b.data(), &v, 4);
        return b;
      };
      const std::string ball = std::string("\x0d") + fixed32(1.0f) + "\x15" + fixed32(1.5f);
      const std::string control = std::string("\x0a") + static_cast<char>(ball.size()) + ball;
      teleport = std::string("\x0a") + static_cast<char>(control.size()) + control;
    }
    simulation_client.send_to(simulation_port, teleport);
    const double sent_at = seen.t_s;
    wait_until(sent_at + 0.1, {});
    EXPECT_NEAR(ball_x, 1.0, 0.01);
    EXPECT_NEAR(ball_y, 1.5, 0.01);
  }

  // A go-to on global velocities, closed on vision: 0.8 m into the field (blue 0 starts as
  // the keeper, at its goal) and 0.6 m towards +y, turning to face +x.
  // Meanwhile yellow is played through grSim's packets: yellow 0 forward at 0.5 m/s.
  Socket grsim_client;
  const auto grsim_forward = [&](float speed) {
    ssl_wire::GrPacketCurrent p;
    p.mutable_commands()->set_timestamp(0);
    p.mutable_commands()->set_isteamyellow(true);
    ssl_wire::GrCommandCurrent& c = *p.mutable_commands()->add_robot_commands();
    c.set_id(0);
    c.set_kickspeedx(0);
    c.set_kickspeedz(0);
    c.set_veltangent(speed);
    c.set_velnormal(0);
    c.set_velangular(0);
    c.set_spinner(false);
    c.set_wheelsspeed(false);
    grsim_client.send_to(grsim_port, p.SerializeAsString());
  };
  const Pose yellow_before = yellow_seen;
  const Pose start = seen;
  const double tx = start.x_m + 0.8;
  const double ty = start.y_m + 0.6;
  wait_until(3.5, [&] {
    const double ex = tx - seen.x_m;
    const double ey = ty - seen.y_m;
    const double d = std::hypot(ex, ey);
    const double speed = std::min(1.0, 2.5 * d);
    grsim_forward(seen.t_s < 2.5 ? 0.5f : 0.0f);
    const double turn = std::clamp(-3.0 * std::remainder(seen.orientation_rad, 2 * M_PI), -3.0, 3.0);
    client.send_to(control_port, d > 1e-6 ? global_velocity(speed * ex / d, speed * ey / d, turn) : global_velocity(0, 0, turn));
  });
  EXPECT_LT(std::abs(std::remainder(seen.orientation_rad, 2 * M_PI)), 0.1) << "it did not turn to face +x";
  const double ydx = yellow_seen.x_m - yellow_before.x_m;
  const double ydy = yellow_seen.y_m - yellow_before.y_m;
  EXPECT_GT(std::hypot(ydx, ydy), 0.4) << "yellow 0 did not drive on grSim's command";
  EXPECT_LT(std::abs(std::remainder(std::atan2(ydy, ydx) - yellow_before.orientation_rad, 2 * M_PI)), 0.35)
      << "yellow 0 did not drive along its heading";
  EXPECT_LT(std::hypot(tx - seen.x_m, ty - seen.y_m), 0.1) << "blue 0 at (" << seen.x_m << ", " << seen.y_m << "), target ("
                                                           << tx << ", " << ty << ")";

  // Local velocity: 0.4 m/s forward for 1 s moves it along its heading.
  const Pose before = seen;
  wait_until(4.5, [&] {
    client.send_to(control_port, control(0, [](ssl_wire::SimRobotCommand& r) {
                     auto& v = *r.mutable_move_command()->mutable_local_velocity();
                     v.set_forward(0.4f);
                     v.set_left(0);
                     v.set_angular(0);
                   }));
  });
  const double dx = seen.x_m - before.x_m;
  const double dy = seen.y_m - before.y_m;
  EXPECT_GT(std::hypot(dx, dy), 0.25) << "it did not drive forward";
  EXPECT_LT(std::abs(std::remainder(std::atan2(dy, dx) - before.orientation_rad, 2 * M_PI)), 0.35)
      << "it did not drive along its heading (" << before.orientation_rad << " rad)";

  // Wheel velocities (zero: stand) are understood; then the motor fault comes, standing.
  const std::size_t before_fault = responses.size();
  wait_until(fault_s + 0.8, [&] {
    client.send_to(control_port, control(0, [](ssl_wire::SimRobotCommand& r) {
                     auto& v = *r.mutable_move_command()->mutable_wheel_velocity();
                     v.set_front_right(0);
                     v.set_back_right(0);
                     v.set_back_left(0);
                     v.set_front_left(0);
                   }));
  });
  std::optional<double> reported_at;
  for (std::size_t k = before_fault; k < responses.size(); ++k) {
    EXPECT_EQ(responses[k].errors_size(), 0) << responses[k].errors(0).code();
    for (const ssl_wire::SimRobotFeedback& f : responses[k].feedback()) {
      if (f.id().id() != 0 || !f.has_custom()) continue;
      EXPECT_EQ(f.id().team(), ssl_wire::TEAM_BLUE);
      EXPECT_NE(f.custom().type_url().find("OmniteamRobotFeedback"), std::string::npos);
      ssl_wire::OmniteamCustom custom;
      ASSERT_TRUE(custom.ParseFromString(f.custom().value()));
      if (!reported_at && custom.wheel_health_size() > 0 && custom.wheel_health(0) == "failed" && custom.health() == "degraded") {
        reported_at = response_times[k];
      }
    }
  }
  ASSERT_TRUE(reported_at.has_value()) << "the open motor was never reported in the feedback";
  EXPECT_GE(*reported_at, fault_s - 0.02);
  EXPECT_LT(*reported_at - fault_s, 0.5);

  // The first probes' errors.
  bool chip = false;
  bool unknown = false;
  for (const ssl_wire::SimRobotControlResponse& r : responses) {
    for (const ssl_wire::SimError& e : r.errors()) {
      chip = chip || e.code() == "CHIP_KICK_UNSUPPORTED";
      unknown = unknown || e.code() == "UNKNOWN_ROBOT";
    }
  }
  EXPECT_TRUE(chip);
  EXPECT_TRUE(unknown);
  EXPECT_TRUE(intruder.drain().empty()) << "the other peer got an answer";

  int status = 0;
  const auto deadline = Clock::now() + std::chrono::seconds(40);
  while (::waitpid(match, &status, WNOHANG) == 0 && Clock::now() < deadline) {
    hear();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (::waitpid(match, &status, WNOHANG) == 0) {
    ::kill(match, SIGTERM);  // the one process this test started
    ::waitpid(match, &status, 0);
    FAIL() << "the match did not end";
  }
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  std::ifstream in(summary_path);
  const nlohmann::json summary = nlohmann::json::parse(in);
  const nlohmann::json& blue = summary["external"]["blue"];
  EXPECT_GE(blue["refused_peers"].get<int>(), 5);
  EXPECT_EQ(blue["controller"].get<std::string>(), "127.0.0.1:" + std::to_string(client.port()));
  EXPECT_GT(blue["robot_commands"].get<int>(), 200);
  EXPECT_GE(blue["errors"].get<int>(), 2);
  EXPECT_GT(summary["grsim"]["robot_commands"].get<int>(), 50);
  EXPECT_EQ(summary["simulation_control"]["teleports"].get<int>(), 1);
  // Played by outside software, it re-simulates from its log: the recorded orders, teleports
  // and grSim's commands as they came.
  const auto [code, said] = verify((dir / "external.omlog").string());
  EXPECT_EQ(code, 0) << said;
  EXPECT_NE(said.find("verify: OK"), std::string::npos) << said;
  std::filesystem::remove_all(dir);
}

}  // namespace
