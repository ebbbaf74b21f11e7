// The built-in referee as the game controller's Referee messages (issue #14), decoded with
// the tests' own schema (tests/server/ssl_wire/referee_wire.proto): the command sequence
// around restarts, 10 Hz and every change, and a real match's goals and restarts within
// one vision frame.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sched.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/config/match_config.hpp"
#include "server/harness/inproc_link.hpp"
#include "server/match/match_setup.hpp"
#include "server/run/match_runner.hpp"
#include "server/ssl/referee_input.hpp"
#include "server/ssl/referee_publisher.hpp"
#include "tests/server/ssl_wire/referee_wire.pb.h"

namespace omni::server {
namespace {

using Wire = ssl_wire::RefereeMessage;
using Play = ssl::RefereeSnapshot::Play;

class Listener {
 public:
  Listener() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    const int big = 8 << 20;
    (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    socklen_t size = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &size);
    port_ = ntohs(a.sin_port);
  }
  ~Listener() { ::close(fd_); }
  std::uint16_t port() const { return port_; }
  std::vector<Wire> drain() {
    std::vector<Wire> got;
    char buffer[65536];
    for (;;) {
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n < 0) break;
      Wire m;
      EXPECT_TRUE(m.ParseFromArray(buffer, static_cast<int>(n))) << "not a complete Referee message: " << m.InitializationErrorString();
      got.push_back(m);
    }
    return got;
  }

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
};

ssl::RefereeOutputOptions referee_unicast_to(std::uint16_t port) {
  return {ssl::OutputMode::unicast, {0x7f000001u, port}, ""};
}

TEST(SslReferee, RestartsAreTheGameControllersCommandSequence) {
  Listener listener;
  const double epoch_s = 1.7e9;
  auto publisher = ssl::RefereePublisher::create(referee_unicast_to(listener.port()), epoch_s).value();
  ssl::RefereeSnapshot s;
  s.blue_name = "basic";
  s.yellow_name = "external";
  s.half_s = 60;
  // Stopped before the kick-off: STOP, with the blue kick-off next.
  s.play = Play::stopped;
  s.upcoming = Play::kickoff;
  s.blue_kicks = true;
  publisher->update(s);
  std::vector<Wire> got = listener.drain();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].command(), Wire::STOP);
  EXPECT_EQ(got[0].next_command(), Wire::PREPARE_KICKOFF_BLUE);
  EXPECT_EQ(got[0].stage(), Wire::NORMAL_FIRST_HALF);
  EXPECT_EQ(got[0].blue().name(), "basic");
  EXPECT_FALSE(got[0].blue_team_on_positive_half());
  EXPECT_EQ(got[0].packet_timestamp(), static_cast<std::uint64_t>(epoch_s * 1e6));
  const std::uint32_t first = got[0].command_counter();
  // The kick-off: PREPARE_KICKOFF_BLUE, then NORMAL_START, in that order, at once.
  s.time_s = 0.5;
  s.play = Play::kickoff;
  s.action_time_left_s = 3.0;
  publisher->update(s);
  got = listener.drain();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].command(), Wire::PREPARE_KICKOFF_BLUE);
  EXPECT_EQ(got[1].command(), Wire::NORMAL_START);
  EXPECT_EQ(got[1].command_counter(), first + 2);
  EXPECT_EQ(got[1].command_timestamp(), static_cast<std::uint64_t>(std::llround((epoch_s + 0.5) * 1e6)));
  EXPECT_EQ(got[1].current_action_time_remaining(), 3'000'000);
  // Play on: the command stays; a message every 0.1 s of sim time (10 Hz), none between.
  s.play = Play::running;
  int sent = 0;
  for (int k = 1; k <= 60; ++k) {
    s.time_s = 0.5 + k / 60.0;
    publisher->update(s);
    for (const Wire& m : listener.drain()) {
      EXPECT_EQ(m.command(), Wire::NORMAL_START);
      EXPECT_EQ(m.command_counter(), first + 2) << "no new command while the ball is in play";
      ++sent;
    }
  }
  EXPECT_EQ(sent, 10);
  // A goal for blue: the score and STOP at once, the yellow kick-off next.
  s.time_s = 1.55;
  s.blue_goals = 1;
  s.play = Play::stopped;
  s.blue_kicks = false;
  publisher->update(s);
  got = listener.drain();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].blue().score(), 1u);
  EXPECT_EQ(got[0].command(), Wire::STOP);
  EXPECT_EQ(got[0].next_command(), Wire::PREPARE_KICKOFF_YELLOW);
  // A free kick for yellow, then the final whistle.
  s.time_s = 2.0;
  s.play = Play::free_kick;
  publisher->update(s);
  got = listener.drain();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].command(), Wire::DIRECT_FREE_YELLOW);
  s.time_s = 120.0;
  s.play = Play::finished;
  publisher->update(s);
  got = listener.drain();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].command(), Wire::HALT);
  EXPECT_EQ(got[0].stage(), Wire::POST_GAME);
  // Second half: the stage says so, and how long is left.
  ssl::RefereeSnapshot second = s;
  second.play = Play::running;
  second.half = 2;
  second.time_s = 70.0;
  publisher->update(second);
  got = listener.drain();
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.back().stage(), Wire::NORMAL_SECOND_HALF);
  EXPECT_EQ(got.back().stage_time_left(), 50'000'000);
  EXPECT_FALSE(ssl::RefereePublisher::create({ssl::OutputMode::unicast, ssl::kDefaultMulticastReferee, ""}, 0).ok());
}

TEST(SslReferee, AMatchsGoalsAndRestartsGoOutInTheVisionFrameTheyHappen) {
  Listener listener;
  MatchRunOptions options;
  options.match.robots_per_team = 3;
  options.match.blue = "basic";
  options.match.yellow = "idle";
  options.match.referee.half_s = 15.0;
  options.match.seed = 2;
  options.inproc_agents = true;
  options.progress_interval_s = 0;
  options.referee_output = referee_unicast_to(listener.port());
  Result<nlohmann::json> summary = run_match(options, MatchRunHooks::in_process(inproc_agents()));
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  const std::vector<Wire> got = listener.drain();
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(summary.value()["referee_output"]["messages"].get<std::uint64_t>(), got.size());
  const std::uint64_t t0 = got.front().packet_timestamp();  // sim time 0
  const auto sim_s = [&](const Wire& m) { return static_cast<double>(m.packet_timestamp() - t0) / 1e6; };
  const nlohmann::json& goals = summary.value()["goals"];
  ASSERT_GE(goals.size(), 1u) << "basic against idle scores in 30 s";
  int blue_seen = 0;
  for (const nlohmann::json& goal : goals) {
    const double at = goal["time_s"].get<double>();
    const bool blue = goal["team"] == "blue";
    blue_seen += blue;
    // The first message with the new score, within one vision frame of the goal.
    std::size_t k = 0;
    while (k < got.size() && static_cast<int>(got[k].blue().score()) < blue_seen) ++k;
    ASSERT_LT(k, got.size()) << "no message with the goal at " << at << " s";
    EXPECT_NEAR(sim_s(got[k]), at, 1.0 / 60 + 1e-6);
    EXPECT_EQ(got[k].command(), Wire::STOP);
    EXPECT_EQ(got[k].next_command(), blue ? Wire::PREPARE_KICKOFF_YELLOW : Wire::PREPARE_KICKOFF_BLUE);
    // The restart: the conceding team's kick-off, then NORMAL_START, after the pause.
    while (k < got.size() && got[k].command() == Wire::STOP) ++k;
    ASSERT_LT(k + 1, got.size());
    EXPECT_EQ(got[k].command(), blue ? Wire::PREPARE_KICKOFF_YELLOW : Wire::PREPARE_KICKOFF_BLUE);
    EXPECT_EQ(got[k + 1].command(), Wire::NORMAL_START);
    EXPECT_NEAR(sim_s(got[k]) - at, options.match.referee.restart_pause_s, 1.0 / 60 + 1e-6);
  }
  EXPECT_EQ(got.back().command(), Wire::HALT);
  EXPECT_EQ(got.back().stage(), Wire::POST_GAME);
  EXPECT_EQ(static_cast<int>(got.back().blue().score()), summary.value()["score"]["blue"].get<int>());
  // 10 Hz in between: no gap longer than 0.1 s of sim time (+ a frame).
  for (std::size_t k = 1; k < got.size(); ++k) EXPECT_LE(sim_s(got[k]) - sim_s(got[k - 1]), 0.1 + 1.0 / 60 + 1e-6);
}

// The referee's messages by multicast, and an outside game controller followed from its
// group: only inside a network namespace of the test's own, with multicast enabled on its
// loopback (never from the machine's namespace). The child exits 0 (sent, heard, read as
// the calls they are), 1 (failed) or 77 (no namespace here: skipped).
TEST(SslReferee, MulticastOutAndInInsideANetworkNamespace) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (::unshare(CLONE_NEWNET) != 0 && ::unshare(CLONE_NEWUSER | CLONE_NEWNET) != 0) ::_exit(77);
    if (std::system("ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo") != 0) ::_exit(77);
    auto input = ssl::RefereeInput::open({ssl::kDefaultMulticastReferee, "127.0.0.1"});
    auto output = ssl::RefereePublisher::create({ssl::OutputMode::multicast, ssl::kDefaultMulticastReferee, "127.0.0.1"}, 0);
    if (!input.ok() || !output.ok()) ::_exit(1);
    ssl::RefereeSnapshot s;
    s.play = Play::stopped;
    s.upcoming = Play::kickoff;
    s.blue_kicks = false;
    output.value()->update(s);
    s.time_s = 0.5;
    s.play = Play::kickoff;
    output.value()->update(s);  // PREPARE_KICKOFF_YELLOW, then NORMAL_START
    const std::optional<ssl::ExternalCall> call = input.value()->poll();
    if (!call || call->play != Play::kickoff || call->blue_kicks) ::_exit(1);
    if (input.value()->stats().messages != 3) ::_exit(1);
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  if (WEXITSTATUS(status) == 77) GTEST_SKIP() << "no network namespace here (unshare -n needs root or user namespaces)";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the multicast Referee messages were not heard as the calls they are";
}

TEST(SslReferee, AGameControllersCommandsAreTheCallsTheyAre) {
  using C = proto::ssl::Referee;
  bool blue = true;
  EXPECT_EQ(ssl::play_of(C::NORMAL_START, C::PREPARE_KICKOFF_YELLOW, &blue), Play::kickoff);
  EXPECT_FALSE(blue);
  EXPECT_EQ(ssl::play_of(C::NORMAL_START, C::PREPARE_KICKOFF_BLUE, &blue), Play::kickoff);
  EXPECT_TRUE(blue);
  EXPECT_EQ(ssl::play_of(C::NORMAL_START, C::PREPARE_PENALTY_BLUE, &blue), Play::running) << "no penalties: play on";
  EXPECT_EQ(ssl::play_of(C::FORCE_START, C::STOP, &blue), Play::running);
  EXPECT_EQ(ssl::play_of(C::INDIRECT_FREE_YELLOW, C::STOP, &blue), Play::free_kick);
  EXPECT_FALSE(blue);
  for (const C::Command c : {C::HALT, C::STOP, C::TIMEOUT_BLUE, C::BALL_PLACEMENT_YELLOW, C::PREPARE_KICKOFF_BLUE}) {
    EXPECT_EQ(ssl::play_of(c, C::NORMAL_START, &blue), Play::stopped) << c;
  }
}

TEST(SslReferee, TheConfigurationTurnsItOnAndNamesWhatIsWrong) {
  Result<LoadedConfig> loaded = parse_match_config("ssl { referee { mode: \"multicast\" } }", "m.txtpb");
  ASSERT_TRUE(loaded.ok());
  Result<MatchRunOptions> o = match_run_options(loaded.value());
  ASSERT_TRUE(o.ok()) << o.error().message;
  EXPECT_EQ(o.value().referee_output.mode, ssl::OutputMode::multicast);
  EXPECT_EQ(o.value().referee_output.address.text(), "224.5.23.1:10003") << "the game controller's group";
  Result<MatchRunOptions> again = match_run_options(match_config_of(o.value()));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.value().referee_output.address.text(), "224.5.23.1:10003");
  EXPECT_EQ(match_run_options(proto::MatchConfig{}).value().referee_output.address.text(), "127.0.0.1:10003");
  for (const auto& [text, words] : std::vector<std::pair<std::string, std::string>>{
           {"ssl { referee { mode: \"loud\" } }", "ssl.referee.mode: 'loud' is not off, unicast or multicast"},
           {"ssl { referee { mode: \"unicast\" address: \"224.5.23.1:10003\" } }", "ssl.referee.address: 224.5.23.1:10003 is a multicast"},
           {"ssl { referee { address: \"10003\" } }", "ssl.referee.address: '10003' is not an IPv4 address"},
           {"referee { source: \"gc\" }", "referee.source: 'gc' is not builtin or external"},
           {"referee { source: \"external\" }", "referee.source: external: a game controller keeps the wall clock's pace"},
           {"referee { source: \"external\" } clock { clock: \"realtime\" } ssl { referee { mode: \"unicast\" } }",
            "ssl.referee.mode: the referee's messages are the outside game controller's"},
           {"referee { source: \"external\" } clock { clock: \"realtime\" } ssl { referee_input: \"x\" }",
            "ssl.referee_input: 'x' is not an IPv4 address"}}) {
    Result<MatchRunOptions> r = match_run_options(parse_match_config(text, "m.txtpb").value());
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_NE(r.error().message.find(words), std::string::npos) << r.error().message;
  }
}

}  // namespace
}  // namespace omni::server
