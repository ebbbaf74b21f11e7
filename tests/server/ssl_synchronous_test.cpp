// The SSL simulation protocol's synchronous mode (issue #14): this test is the client that
// steps a whole match (omniteam, its server and one agent process per robot) request by
// request, with its own schema (tests/server/ssl_wire/sync_wire.proto). The same requests
// on the same seed give the same match, to the state hash and to every byte answered —
// even when the client stops for longer than the agents' silence limit between two
// steps; other requests give another match; a bad step, a chip kick and a stranger's
// request are answered or refused as the protocol wants; a client that goes quiet ends
// the match.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/config/match_config.hpp"
#include "tests/server/ssl_test_peer.hpp"
#include "tests/server/ssl_wire/sync_wire.pb.h"

namespace omni::server {
namespace {

using Clock = std::chrono::steady_clock;
using test::UdpPeer;
using test::finish;
using test::free_udp_port;
using test::start;
using test::wait_until_udp_port_bound;

constexpr double kControlPeriodS = 0.001;  // --control-period-ms 1, as the test starts the match
constexpr double kStepS = 1.0 / 60;        // what the client asks for
constexpr int kBadStep = 5;                // this request's sim_step is not a number
constexpr int kChip = 10;                  // this one asks for a chip kick
constexpr int kTeleport = 20;              // this one puts the ball at (1, 1) m
constexpr int kPauseAfter = 40;            // where the client may stop for a while

struct Session {
  std::vector<ssl_wire::SyncResponse> responses;
  std::string answered_bytes;  // every response, in order
  nlohmann::json summary;
  int exit_code = -1;
  bool stranger_answered = false;
};

struct SessionSpec {
  double forward_mps = 0.5;  // blue 0's local forward velocity, every step
  double pause_s = 0;        // the client stops this long after step kPauseAfter
  int last_step = std::numeric_limits<int>::max();  // the client stops stepping after this one
  std::vector<std::string> extra_args;
};

// Steps a 2 v 2 match (blue external, yellow basic) of 2 s of sim time until it ends.
Session run_session(const SessionSpec& spec) {
  Session session;
  UdpPeer client;
  UdpPeer stranger("127.0.0.2");
  EXPECT_TRUE(client.bound() && stranger.bound());
  const std::uint16_t port = free_udp_port();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("omni_sync_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string summary_path = (dir / "summary.json").string();
  std::filesystem::remove(summary_path);
  std::vector<std::string> args = {OMNITEAM, "match", "--robots-per-team", "2", "--blue", "external", "--yellow", "basic",
                                   "--duration-s", "2", "--seed", "5", "--control-period-ms", "1", "--quiet",
                                   "--summary-json", summary_path, "--synchronous", "127.0.0.1:" + std::to_string(port)};
  args.insert(args.end(), spec.extra_args.begin(), spec.extra_args.end());
  const pid_t match = start(args);
  for (int k = 0; k <= spec.last_step; ++k) {
    ssl_wire::SyncRequest request;
    request.set_sim_step(k == kBadStep ? std::nanf("") : static_cast<float>(kStepS));
    ssl_wire::SimRobotCommand& c = *request.mutable_robot_control()->add_robot_commands();
    c.set_id(0);
    c.mutable_move_command()->mutable_local_velocity()->set_forward(static_cast<float>(spec.forward_mps));
    c.mutable_move_command()->mutable_local_velocity()->set_left(0);
    c.mutable_move_command()->mutable_local_velocity()->set_angular(0);
    if (k == kChip) {
      c.set_kick_speed(3);
      c.set_kick_angle(45);
    }
    if (k == kTeleport) {
      request.mutable_simulator_command()->mutable_control()->mutable_teleport_ball()->set_x(1.0f);
      request.mutable_simulator_command()->mutable_control()->mutable_teleport_ball()->set_y(1.0f);
    }
    if (k == kTeleport) {
      // A stranger's step is refused: not answered, not run.
      stranger.send_to(port, request.SerializeAsString());
      session.stranger_answered = stranger.receive(0.3).has_value();
    }
    // Every request is a step, a repeated one too: so the first is sent once the match
    // listens (a resend after a slow first answer would step the match twice and shift every
    // answer after it by one), and waited for as long as the match may take to start.
    if (k == 0) {
      EXPECT_TRUE(wait_until_udp_port_bound(port, 60.0)) << "the match never listened on " << port;
    }
    client.send_to(port, request.SerializeAsString());
    std::optional<std::string> bytes = client.receive(k == 0 ? 60.0 : 2.0);
    if (!bytes) break;  // the match is over
    ssl_wire::SyncResponse response;
    EXPECT_TRUE(response.ParseFromString(*bytes)) << response.InitializationErrorString();
    session.responses.push_back(response);
    session.answered_bytes += *bytes;
    if (k == kPauseAfter && spec.pause_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(spec.pause_s));
  }
  session.exit_code = finish(match);
  {
    std::ifstream in(summary_path);
    if (in) session.summary = nlohmann::json::parse(in, nullptr, false);
  }
  std::filesystem::remove_all(dir);
  return session;
}

std::optional<ssl_wire::Robot> blue(const ssl_wire::SyncResponse& r, std::uint32_t id) {
  for (const ssl_wire::Frame& f : r.detection()) {
    for (const ssl_wire::Robot& robot : f.robots_blue()) {
      if (robot.robot_id() == id) return robot;
    }
  }
  return std::nullopt;
}

std::vector<std::string> codes(const ssl_wire::SyncResponse& r) {
  std::vector<std::string> out;
  for (const ssl_wire::SimError& e : r.robot_control_response().errors()) out.push_back(e.code());
  return out;
}

TEST(SslSynchronous, TheClientStepsTheMatchAndTheSameRequestsGiveTheSameMatch) {
  const Session a = run_session({});
  ASSERT_EQ(a.exit_code, 0);
  ASSERT_TRUE(a.summary.is_object()) << "no summary";
  ASSERT_GT(a.responses.size(), static_cast<std::size_t>(kPauseAfter + 10)) << "the match answered too few steps";

  // Each step runs sim_step in whole control ticks: the frames' capture times say so.
  const double step_s = std::round(kStepS / kControlPeriodS) * kControlPeriodS;
  for (std::size_t k = 1; k < a.responses.size(); ++k) {
    ASSERT_GT(a.responses[k].detection_size(), 0);
    const double dt = a.responses[k].detection(0).t_capture() - a.responses[k - 1].detection(0).t_capture();
    if (k + 1 == a.responses.size()) {
      EXPECT_LE(dt, step_s + 1e-6) << "the last step ends with the match";
    } else {
      EXPECT_NEAR(dt, static_cast<int>(k) == kBadStep ? 0.0 : step_s, 1e-6) << "step " << k;
    }
  }
  // What the request asked that omniteam cannot do is answered with its code.
  EXPECT_EQ(codes(a.responses[kBadStep]), std::vector<std::string>{"BAD_SIM_STEP"});
  EXPECT_EQ(codes(a.responses[kChip]), std::vector<std::string>{"CHIP_KICK_UNSUPPORTED"});
  EXPECT_TRUE(codes(a.responses[kChip + 1]).empty());
  EXPECT_EQ(a.responses[0].robot_control_response().feedback_size(), 2) << "feedback for each of the team's robots";
  // The teleport: the ball where the client put it, in the frame after its step.
  const ssl_wire::SyncResponse& placed = a.responses[kTeleport];
  ASSERT_GT(placed.detection(0).balls_size(), 0);
  EXPECT_NEAR(placed.detection(0).balls(0).x(), 1000.0, 5.0);
  EXPECT_NEAR(placed.detection(0).balls(0).y(), 1000.0, 5.0);
  // Blue 0 drives forward (along its heading) at the commanded speed, through its agent,
  // whenever the referee lets play run: its fastest 10-step stretch is at that speed.
  double fastest_mps = 0;
  for (std::size_t k = 10; k + 1 < a.responses.size(); ++k) {
    const std::optional<ssl_wire::Robot> from = blue(a.responses[k - 10], 0);
    const std::optional<ssl_wire::Robot> to = blue(a.responses[k], 0);
    if (!from || !to) continue;
    const double dt = a.responses[k].detection(0).t_capture() - a.responses[k - 10].detection(0).t_capture();
    const double along_m = ((to->x() - from->x()) * std::cos(from->orientation()) + (to->y() - from->y()) * std::sin(from->orientation())) / 1000;
    const double across_m = (-(to->x() - from->x()) * std::sin(from->orientation()) + (to->y() - from->y()) * std::cos(from->orientation())) / 1000;
    EXPECT_LT(std::abs(across_m), 0.02) << "blue 0 drifted sideways, step " << k;
    fastest_mps = std::max(fastest_mps, along_m / dt);
  }
  EXPECT_NEAR(fastest_mps, 0.5, 0.5 * 0.08) << "blue 0 did not drive forward at the commanded speed";
  // The stranger was refused and counted; the match ended at its final whistle.
  EXPECT_FALSE(a.stranger_answered);
  const nlohmann::json& sync = a.summary["synchronous"];
  EXPECT_EQ(sync["refused_peers"].get<int>(), 1);
  EXPECT_EQ(sync["requests"].get<std::size_t>(), a.responses.size());
  EXPECT_EQ(sync["teleports"].get<int>(), 1);
  EXPECT_FALSE(sync["went_quiet"].get<bool>());

  // The same requests — with the client stopping for 2.5 s, beyond the agents' 1 s
  // silence limit — give the same match: the agents were kept alive, none missed a tick.
  SessionSpec paused;
  paused.pause_s = 2.5;
  const Session b = run_session(paused);
  ASSERT_EQ(b.exit_code, 0);
  EXPECT_EQ(b.summary["state_hash"], a.summary["state_hash"]);
  EXPECT_EQ(b.answered_bytes, a.answered_bytes) << "every response the same, byte for byte";
  for (const nlohmann::json& robot : b.summary["robots"]) {
    EXPECT_EQ(robot["missing"].get<int>(), 0) << robot.dump();
    EXPECT_EQ(robot["taken_out"].get<std::string>(), "") << robot.dump();
  }
  EXPECT_GT(b.summary["robots"][0]["packets"]["held"].get<int>(), 0) << "the last tick was sent again while the client paused";

  // Other requests, another match.
  SessionSpec slower;
  slower.forward_mps = 0.3;
  const Session c = run_session(slower);
  ASSERT_EQ(c.exit_code, 0);
  EXPECT_NE(c.summary["state_hash"], a.summary["state_hash"]);
}

TEST(SslSynchronous, AClientThatGoesQuietEndsTheMatch) {
  const std::filesystem::path config =
      std::filesystem::temp_directory_path() / ("omni_sync_idle_" + std::to_string(::getpid()) + ".txtpb");
  std::ofstream(config) << "ssl { synchronous_idle_s: 2 }\n";
  SessionSpec quiet;
  quiet.last_step = 10;
  quiet.extra_args = {"--config", config.string()};
  const auto started = Clock::now();
  const Session s = run_session(quiet);
  ASSERT_EQ(s.exit_code, 0);
  EXPECT_EQ(s.responses.size(), 11u);
  EXPECT_TRUE(s.summary["synchronous"]["went_quiet"].get<bool>());
  EXPECT_LT(s.summary["sim_time_s"].get<double>(), 0.5) << "the match ran on without its client";
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - started).count(), 30.0);
  std::filesystem::remove(config);
}

TEST(SslSynchronous, TheConfigurationSaysWhatCannotGoWithIt) {
  Result<MatchRunOptions> on = match_run_options(parse_match_config(
      "ssl { synchronous: \"127.0.0.1:0\" synchronous_controller: \"127.0.0.1:4000\" } blue { strategy: \"external\" }", "m.txtpb")
                                                     .value());
  ASSERT_TRUE(on.ok()) << on.error().message;
  EXPECT_TRUE(on.value().synchronous.enabled);
  EXPECT_EQ(on.value().synchronous.controller->text(), "127.0.0.1:4000");
  Result<MatchRunOptions> again = match_run_options(match_config_of(on.value()));
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again.value().synchronous.enabled) << "the configuration written back keeps it";
  for (const auto& [text, words] : std::vector<std::pair<std::string, std::string>>{
           {"ssl { synchronous: \"127.0.0.1:0\" } clock { clock: \"realtime\" }", "ssl.synchronous: the synchronous client steps the clock"},
           {"ssl { synchronous: \"127.0.0.1:0\" } blue { strategy: \"external\" } yellow { strategy: \"external\" }",
            "ssl.synchronous: a synchronous request commands one team"},
           {"ssl { synchronous: \"127.0.0.1:0\" grsim: \"127.0.0.1:0\" }", "ssl.grsim: in synchronous mode every outside input"},
           {"ssl { synchronous: \"224.5.23.2:10310\" }", "ssl.synchronous: 224.5.23.2:10310 is a multicast address"},
           {"ssl { synchronous: \"127.0.0.1:0\" synchronous_idle_s: 0.5 }", "ssl.synchronous_idle_s: synchronous idle limit"},
           {"blue { strategy: \"external\" }", "or ssl.synchronous"}}) {
    Result<MatchRunOptions> r = match_run_options(parse_match_config(text, "m.txtpb").value());
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_NE(r.error().message.find(words), std::string::npos) << r.error().message;
  }
}

}  // namespace
}  // namespace omni::server
