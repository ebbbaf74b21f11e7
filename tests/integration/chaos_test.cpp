// Chaos on a match of real processes (issue #10, "proving it"): a lossy, duplicating,
// reordering link, an agent frozen for 2 s, a killed server, a flood from another process.
// Each test asserts what must hold, not only that nothing crashed: the lockstep match is
// the same bit for bit, every datagram is accounted for, the rules take out exactly the
// robot they should, and nothing is left running.

#include <arpa/inet.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <random>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "match_processes.hpp"
#include "proto/agent_link.pb.h"
#include "server/match/referee.hpp"

namespace omni {
namespace {

using ::testing::HasSubstr;
using testing_support::inproc_reference;
using testing_support::robot_entry;
using testing_support::server_summary;
using testing_support::start_match_processes;

struct ChaosCase {
  const char* name;
  int robots_per_team;
  const char* chaos;
};

void PrintTo(const ChaosCase& c, std::ostream* out) { *out << c.name << " (" << c.chaos << ")"; }

class LinkChaosMatch : public ::testing::TestWithParam<ChaosCase> {};

TEST_P(LinkChaosMatch, LeavesALockstepMatchIdenticalWithEveryDatagramAccountedFor) {
  const ChaosCase& c = GetParam();
  const std::vector<std::string> match = {"--half-s", "1", "--seed", "7"};
  std::vector<std::string> extra = match;
  extra.insert(extra.end(), {"--link-chaos", c.chaos, "--retransmit-ms", "1"});
  auto processes = start_match_processes(c.robots_per_team, extra, std::string("chaos_") + c.name);
  ASSERT_GT(processes.port, 0) << processes.server->errors();
  ASSERT_EQ(processes.server->wait(240.0), 0) << processes.server->errors();
  const nlohmann::json summary = server_summary(*processes.server);
  ASSERT_TRUE(summary.is_object()) << processes.server->output();
  EXPECT_TRUE(summary["finished"].get<bool>());

  // Lockstep with retransmission: every tick was answered in the end, so the match is the
  // very match the in-process agents play.
  const nlohmann::json reference = inproc_reference(c.robots_per_team, match);
  ASSERT_TRUE(reference.is_object());
  EXPECT_EQ(summary["state_hash"], reference["state_hash"]);
  EXPECT_EQ(summary["score"], reference["score"]);

  for (const auto& robot : summary["robots"]) {
    const nlohmann::json& p = robot["packets"];
    const nlohmann::json& chaos = p["chaos"];
    SCOPED_TRACE(robot["team"].get<std::string>() + " " + std::to_string(robot["number"].get<int>()));
    EXPECT_EQ(p["missing"].get<int>(), 0);
    EXPECT_EQ(robot["taken_out"], "");
    EXPECT_GT(chaos["dropped_out"].get<int>(), 0) << "the chaos took effect";
    EXPECT_GT(chaos["dropped_in"].get<int>(), 0);
    EXPECT_GT(chaos["duplicated_in"].get<int>(), 0);
    EXPECT_GT(p["retransmitted"].get<int>(), 0);
    // Every datagram the agent numbered is accounted for: taken, or dropped by the chaos.
    EXPECT_EQ(p["sequence_high"].get<std::uint64_t>(),
              p["authentic"].get<std::uint64_t>() + chaos["dropped_in"].get<std::uint64_t>());
    // and every repeat is one the chaos made.
    EXPECT_EQ(p["replayed"].get<std::uint64_t>(), chaos["duplicated_in"].get<std::uint64_t>());
  }
  for (auto& agent : processes.agents) EXPECT_EQ(agent->wait(10.0), 0) << agent->errors();
}

INSTANTIATE_TEST_SUITE_P(Chaos, LinkChaosMatch,
                         ::testing::Values(ChaosCase{"loss10_dup_delay", 2, "loss=0.1,duplicate=0.05,delay-ms=2,seed=11"},
                                           ChaosCase{"loss30_dup", 1, "loss=0.3,duplicate=0.05,seed=12"}),
                         [](const ::testing::TestParamInfo<ChaosCase>& param) { return std::string(param.param.name); });

TEST(Chaos, AnAgentFrozenFor2sIsTakenOutAfterThreeDeadlinesWhileTheOthersPlayOn) {
  constexpr int kPerTeam = 2;
  // Long enough that the match is still on when the agent thaws and a second after (its
  // silence limit): lockstep 2 v 2 runs at 10–20× real time, and with 2 × 20 s a fast run
  // ended the match first (the agent then saw the server's port refuse, not silence): two
  // halves of 300 s, far more than any machine plays in the seconds the test takes. Once
  // the frozen agent has given up, the server is stopped (SIGINT): the rest would show
  // nothing more.
  auto processes = start_match_processes(kPerTeam, {"--half-s", "300"}, "frozen");
  ASSERT_GT(processes.port, 0) << processes.server->errors();
  ASSERT_TRUE(processes.server->wait_for_output("progress: t", 30.0)) << processes.server->errors();
  tools::ChildProcess& frozen = processes.agent("yellow", 1, kPerTeam);
  frozen.signal(SIGSTOP);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  frozen.signal(SIGCONT);
  // Thawed, it hears nothing more (its robot is out, its session released): it gives up
  // on its own after the 1 s silence limit.
  EXPECT_EQ(frozen.wait(10.0), 3);
  EXPECT_THAT(frozen.errors(), HasSubstr("no word from the server"));

  processes.server->signal(SIGINT);
  ASSERT_EQ(processes.server->wait(120.0), 130) << "stopped, as a shell reports an interrupted program: "
                                                << processes.server->errors();
  const nlohmann::json summary = server_summary(*processes.server);
  ASSERT_TRUE(summary.is_object());
  EXPECT_TRUE(summary["stopped"].get<bool>()) << "stopped by the test, while the others played on";
  EXPECT_FALSE(summary["finished"].get<bool>());
  const nlohmann::json* out = robot_entry(summary, "yellow", 1);
  ASSERT_NE(out, nullptr);
  EXPECT_EQ((*out)["state"], "unresponsive");
  EXPECT_THAT((*out)["taken_out"].get<std::string>(), HasSubstr("missed 3 lockstep deadlines"));
  EXPECT_EQ((*out)["packets"]["missing"].get<int>(), 3) << "taken out after exactly 3 missed deadlines";
  for (const auto& robot : summary["robots"]) {
    if (&robot == out) continue;
    EXPECT_NE(robot["state"], "unresponsive");
    EXPECT_EQ(robot["packets"]["missing"].get<int>(), 0);
  }
  for (int i = 0; i < 2 * kPerTeam - 1; ++i) EXPECT_EQ(processes.agents[static_cast<std::size_t>(i)]->wait(10.0), 0);
}

TEST(Chaos, WhenTheServerIsKilledEveryAgentStopsItsMotorsAndExitsWithinOneSecond) {
  constexpr int kPerTeam = 2;
  auto processes = start_match_processes(kPerTeam, {"--half-s", "60"}, "server_killed");
  ASSERT_GT(processes.port, 0) << processes.server->errors();
  ASSERT_TRUE(processes.server->wait_for_output("progress: t", 30.0)) << processes.server->errors();
  processes.server->signal(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  std::vector<double> exit_after_s(processes.agents.size(), -1.0);
  std::vector<int> codes(processes.agents.size(), -1);
  while (std::chrono::steady_clock::now() - killed < std::chrono::seconds(5)) {
    bool all = true;
    for (std::size_t i = 0; i < processes.agents.size(); ++i) {
      if (exit_after_s[i] >= 0) continue;
      if (processes.agents[i]->poll(&codes[i])) {
        exit_after_s[i] = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
      } else {
        all = false;
      }
    }
    if (all) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  for (std::size_t i = 0; i < processes.agents.size(); ++i) {
    SCOPED_TRACE("agent " + std::to_string(i));
    EXPECT_GE(exit_after_s[i], 0.0) << "still running 5 s after the server was killed";
    EXPECT_LE(exit_after_s[i], 1.0);
    EXPECT_EQ(codes[i], 3);
    EXPECT_THAT(processes.agents[i]->errors(), HasSubstr("motors off"));
    std::printf("agent %zu exited %.3f s after the server was killed\n", i, exit_after_s[i]);
  }
}

TEST(Chaos, AFloodFromAnotherProcessLeavesALockstepMatchIdentical) {
  constexpr int kPerTeam = 2;
  const std::vector<std::string> match = {"--half-s", "2", "--seed", "9"};
  auto processes = start_match_processes(kPerTeam, match, "flooded");
  ASSERT_GT(processes.port, 0) << processes.server->errors();

  // From this process, while the match runs: garbage, oversized datagrams, Hellos with a
  // wrong MAC, answers outside any session and datagrams with made-up session trailers.
  std::atomic<bool> done{false};
  std::atomic<long> flooded{0};
  std::thread flood([&] {
    const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(static_cast<std::uint16_t>(processes.port));
    inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
    std::mt19937_64 random(3);
    proto::AgentPacket hello;
    hello.mutable_hello()->set_team("blue");
    hello.mutable_hello()->set_robot_number(0);
    hello.mutable_hello()->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
    hello.mutable_hello()->set_agent_nonce(std::string(16, 'n'));
    hello.mutable_hello()->set_mac(std::string(32, 'm'));
    proto::AgentPacket answer;
    answer.mutable_output()->set_tick(100);
    for (int i = 0; i < 4; ++i) answer.mutable_output()->add_voltage_v(24.0);
    const std::vector<std::string> kinds = {hello.SerializeAsString(), answer.SerializeAsString(), std::string(3000, 'x')};
    for (long k = 0; k < 200000 && !done; ++k) {
      std::string bytes;
      if (k % 4 < 3) {
        bytes = kinds[static_cast<std::size_t>(k % 4)];
      } else {
        bytes.resize(40 + random() % 200);
        for (char& b : bytes) b = static_cast<char>(random());
      }
      ::sendto(fd, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
      ++flooded;
      if (k % 64 == 63) std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    ::close(fd);
  });
  const int code = processes.server->wait(240.0);
  done = true;
  flood.join();
  ASSERT_EQ(code, 0) << processes.server->errors();
  const nlohmann::json summary = server_summary(*processes.server);
  ASSERT_TRUE(summary.is_object());
  std::printf("%ld datagrams flooded during the match\n", flooded.load());
  EXPECT_GT(flooded.load(), 1000);
  const nlohmann::json& dropped = summary["dropped"];
  EXPECT_GT(dropped["refused_hellos"].get<long>() + dropped["unregistered"].get<long>() + dropped["malformed"].get<long>() +
                dropped["oversized"].get<long>() + dropped["forged"].get<long>(),
            0);
  for (const auto& robot : summary["robots"]) EXPECT_EQ(robot["packets"]["missing"].get<int>(), 0);
  const nlohmann::json reference = inproc_reference(kPerTeam, match);
  ASSERT_TRUE(reference.is_object());
  EXPECT_EQ(summary["state_hash"], reference["state_hash"]);
  EXPECT_EQ(summary["score"], reference["score"]);
  for (auto& agent : processes.agents) EXPECT_EQ(agent->wait(10.0), 0);
}

}  // namespace
}  // namespace omni

namespace omni {
namespace {

// Waits (bounded) until the server's stderr (its --print-events lines) holds `text`.
bool wait_for_event(const tools::ChildProcess& server, const std::string& text, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (server.errors().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

TEST(Chaos, AFreshAgentForARobotTakenOutRejoinsAndPlaysAgainFromTheNextStoppage) {
  constexpr int kPerTeam = 2;
  auto processes = start_match_processes(kPerTeam, {"--half-s", "15", "--print-events"}, "rejoin");
  ASSERT_GT(processes.port, 0) << processes.server->errors();
  ASSERT_TRUE(processes.server->wait_for_output("progress: t", 30.0)) << processes.server->errors();
  processes.agent("yellow", 1, kPerTeam).signal(SIGKILL);
  ASSERT_TRUE(wait_for_event(*processes.server, "yellow 1 stopped and taken out of play", 10.0)) << processes.server->errors();
  auto fresh = testing_support::start_agent_process(processes.port, "yellow", 1, "rejoin_fresh");

  ASSERT_EQ(processes.server->wait(120.0), 0) << processes.server->errors();
  EXPECT_EQ(fresh->wait(10.0), 0) << fresh->errors();
  const nlohmann::json summary = server_summary(*processes.server);
  ASSERT_TRUE(summary.is_object());
  EXPECT_TRUE(summary["finished"].get<bool>());
  const nlohmann::json* back = robot_entry(summary, "yellow", 1);
  ASSERT_NE(back, nullptr);
  EXPECT_NE((*back)["state"], "unresponsive");
  EXPECT_EQ((*back)["packets"]["registrations"].get<int>(), 2);
  EXPECT_EQ((*back)["taken_out"], "") << "the fresh agent's link is not given up";
  // Its health history: out, then back.
  double out_at = -1;
  double back_at = -1;
  for (const auto& h : (*back)["health_events"]) {
    if (h["state"] == "unresponsive" && out_at < 0) out_at = h["time_s"].get<double>();
    if (h["state"] == "healthy" && h["reason"] == "its agent rejoined") back_at = h["time_s"].get<double>();
  }
  ASSERT_GE(out_at, 0.0);
  ASSERT_GT(back_at, out_at);
  // It came back at a stoppage: within the pause that follows a restart (kick-off, free
  // kick, …). It may have been taken out in that same stoppage, so the restart need not lie
  // after out_at.
  const double pause_s = server::RefereeConfig{}.restart_pause_s;
  double last_restart = -1;
  for (const auto& e : summary["events"]) {
    const std::string kind = e["kind"];
    const double t = e["time_s"].get<double>();
    const bool restart = kind == "kickoff" || kind == "free_kick";
    if (restart && t <= back_at) last_restart = std::max(last_restart, t);
  }
  ASSERT_GE(last_restart, 0.0) << "a restart before it came back";
  EXPECT_LE(back_at - last_restart, pause_s + 1.0 / 60) << "back during the stoppage after the restart at " << last_restart;
  std::printf("yellow 1 out at %.2f s, back at %.2f s of play\n", out_at, back_at);
}

}  // namespace
}  // namespace omni
