// The agent link for real: omniteam-server and omniteam-agent processes over UDP on
// loopback, compared against the same run in-process.

#include <arpa/inet.h>
#include <elf.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <memory>
#include <chrono>
#include <csignal>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "proto/link_auth.hpp"
#include "server/harness/rig.hpp"
#include "server/runtime/robot_description.hpp"
#include "server/runtime/scenario.hpp"
#include "server/run/scenario_setup.hpp"
#include "server/runtime/tick_loop.hpp"
#include "tests/server/ssl_test_peer.hpp"
#include "tools/child_process.hpp"

namespace omni {
namespace {

using ::testing::HasSubstr;
using tools::ChildProcess;

constexpr const char* kToken = "test-token-4711";

std::string hex(std::uint64_t value) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(value));
  return text;
}

// A server in the background; its port is read from its first line.
struct Server {
  std::unique_ptr<ChildProcess> process;
  int port = 0;
};

Server start_server(const std::vector<std::string>& extra, const std::string& name) {
  std::vector<std::string> argv = {OMNITEAM_SERVER};
  argv.insert(argv.end(), extra.begin(), extra.end());
  Server server;
  server.process = std::make_unique<ChildProcess>(argv, name, std::vector<std::string>{std::string("OMNITEAM_TOKEN=") + kToken});
  EXPECT_TRUE(server.process->wait_for_output("listening on", 10.0)) << server.process->errors();
  std::smatch match;
  const std::string out = server.process->output();
  if (std::regex_search(out, match, std::regex("127\\.0\\.0\\.1:([0-9]+)"))) server.port = std::stoi(match[1]);
  return server;
}

std::unique_ptr<ChildProcess> start_agent(int port, const std::string& team, int robot, const std::string& token,
                                     const std::string& name) {
  return std::make_unique<ChildProcess>(std::vector<std::string>{OMNITEAM_AGENT, "--server", "127.0.0.1:" + std::to_string(port),
                                                            "--team", team, "--robot", std::to_string(robot)},
                                   name, std::vector<std::string>{"OMNITEAM_TOKEN=" + token});
}

nlohmann::json summary_of(const ChildProcess& server) {
  const std::string out = server.output();
  const auto brace = out.find('{');
  if (brace == std::string::npos) return {};
  return nlohmann::json::parse(out.substr(brace), nullptr, false);
}

// The same square, in-process, through the same tick loop: the hash the processes must reach.
std::string inproc_square_hash(int robots, double* sim_time_s) {
  server::AgentRig rig = server::make_agent_rig(server::scenario_world(robots, 1)).value();
  auto scenario = server::WaypointScenario::square(rig.world);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, *scenario, {}).value();
  loop.run(20.0);
  *sim_time_s = rig.world.time_s();
  return hex(rig.world.state_hash());
}

TEST(AgentProcesses, LockstepSquareMatchesTheInProcessRunBitForBit) {
  Server server = start_server({"--robots", "4", "--scenario", "square", "--clock", "lockstep"}, "lockstep_server");
  ASSERT_GT(server.port, 0);
  std::vector<std::unique_ptr<ChildProcess>> agents;
  for (const auto& [team, number] : {std::pair{"blue", 0}, std::pair{"blue", 1}, std::pair{"yellow", 0}, std::pair{"yellow", 1}}) {
    agents.push_back(start_agent(server.port, team, number, kToken, std::string("agent_") + team + std::to_string(number)));
  }
  ASSERT_EQ(server.process->wait(60.0), 0) << server.process->errors();
  for (auto& agent : agents) {
    EXPECT_EQ(agent->wait(5.0), 0) << agent->errors();
    EXPECT_THAT(agent->errors(), HasSubstr("match over"));
  }
  const nlohmann::json summary = summary_of(*server.process);
  ASSERT_TRUE(summary.is_object()) << server.process->output();
  EXPECT_TRUE(summary["scenario_finished"].get<bool>());
  for (const auto& robot : summary["robots"]) EXPECT_EQ(robot["missing"].get<int>(), 0);
  for (const auto& arrival : summary["arrivals"]) EXPECT_LT(arrival["position_error_m"].get<double>(), 0.02);

  double sim_time_s = 0.0;
  const std::string expected = inproc_square_hash(4, &sim_time_s);
  EXPECT_DOUBLE_EQ(summary["sim_time_s"].get<double>(), sim_time_s);
  EXPECT_EQ(summary["state_hash"].get<std::string>(), expected)
      << "the agent processes must be deterministic given their inputs";
}

TEST(AgentProcesses, ADeadAgentInScenarioModeIsTakenOutAfterThreeDeadlinesAndTheOthersPlayOn) {
  // Issue #10, defect 7: one dead agent made the server grind at one tick per deadline
  // and the healthy agents, hearing nothing for 1 s, quit too. Yellow 0 registers from a
  // socket of this test and never answers a tick.
  Server server = start_server({"--robots", "2", "--scenario", "square", "--clock", "lockstep"}, "dead_agent_server");
  ASSERT_GT(server.port, 0);
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(server.port));
  inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  proto::AgentPacket hello;
  hello.mutable_hello()->set_team("yellow");
  hello.mutable_hello()->set_robot_number(0);
  hello.mutable_hello()->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
  hello.mutable_hello()->set_agent_nonce(proto::link_auth::random_nonce());
  proto::link_auth::sign_hello(proto::link_auth::master_key(kToken), hello.mutable_hello());
  const std::string bytes = hello.SerializeAsString();
  ::sendto(fd, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  auto blue = start_agent(server.port, "blue", 0, kToken, "dead_agent_blue0");
  ASSERT_EQ(server.process->wait(60.0), 0) << server.process->errors();
  ::close(fd);
  EXPECT_EQ(blue->wait(5.0), 0) << blue->errors();
  EXPECT_THAT(blue->errors(), HasSubstr("match over")) << "the healthy agent played to the end";
  const nlohmann::json summary = summary_of(*server.process);
  ASSERT_TRUE(summary.is_object()) << server.process->output();
  EXPECT_TRUE(summary["scenario_finished"].get<bool>());
  EXPECT_THAT(summary["robots"][1]["taken_out"].get<std::string>(), HasSubstr("missed 3 lockstep deadlines"));
  EXPECT_EQ(summary["robots"][1]["missing"].get<int>(), 3) << "three deadlines, then no more waiting";
  EXPECT_EQ(summary["robots"][0]["taken_out"].get<std::string>(), "");
  EXPECT_EQ(summary["robots"][0]["missing"].get<int>(), 0);
  for (const auto& arrival : summary["arrivals"]) EXPECT_LT(arrival["position_error_m"].get<double>(), 0.03);
}

TEST(AgentProcesses, RealtimeModeCompletesTheSquare) {
  Server server = start_server({"--robots", "2", "--scenario", "square", "--clock", "realtime"}, "realtime_server");
  ASSERT_GT(server.port, 0);
  auto a = start_agent(server.port, "blue", 0, kToken, "rt_blue0");
  auto b = start_agent(server.port, "yellow", 0, kToken, "rt_yellow0");
  ASSERT_EQ(server.process->wait(40.0), 0) << server.process->errors();
  const nlohmann::json summary = summary_of(*server.process);
  ASSERT_TRUE(summary.is_object());
  EXPECT_TRUE(summary["scenario_finished"].get<bool>());
  // Paced by the wall clock: about real time (beside what a loaded machine made it give up
  // catching up, which it reports).
  EXPECT_NEAR(summary["pace"]["paced_real_time_factor"].get<double>(), 1.0, 0.1) << summary["pace"].dump();
  EXPECT_LE(summary["real_time_factor"].get<double>(), 1.05) << "never faster than the wall clock";
  ASSERT_EQ(summary["arrivals"].size(), 4u);
  for (const auto& arrival : summary["arrivals"]) EXPECT_LT(arrival["position_error_m"].get<double>(), 0.03);
  EXPECT_EQ(a->wait(5.0), 0);
  EXPECT_EQ(b->wait(5.0), 0);
}

TEST(AgentProcesses, WrongTokenSecondAgentAndGarbageAreRefusedAndCountedWhileTheMatchGoesOn) {
  // Realtime, so the match is surely still going on while the abuse arrives.
  Server server = start_server({"--robots", "1", "--scenario", "square", "--clock", "realtime"}, "abuse_server");
  ASSERT_GT(server.port, 0);
  auto intruder = start_agent(server.port, "blue", 0, "not-the-token", "intruder");
  EXPECT_EQ(intruder->wait(5.0), 2);
  EXPECT_THAT(intruder->errors(), HasSubstr("wrong match token"));

  auto good = start_agent(server.port, "blue", 0, kToken, "good");
  // Once it has registered, a second agent for the same robot.
  ASSERT_TRUE(server.process->wait_for_output("blue 0 registered (1 of 1)", 10.0)) << server.process->output();
  auto second = start_agent(server.port, "blue", 0, kToken, "second");
  EXPECT_EQ(second->wait(5.0), 2);
  EXPECT_THAT(second->errors(), HasSubstr("already has an agent"));
  auto stranger = start_agent(server.port, "yellow", 7, kToken, "stranger");
  EXPECT_EQ(stranger->wait(5.0), 2);
  EXPECT_THAT(stranger->errors(), HasSubstr("no robot yellow 7"));

  // Garbage from an endpoint that never registered: random bytes, an oversized datagram,
  // and a well-formed WheelOutput.
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(server.port));
  inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  const std::string noise = "\xff\xfe\x01 not a protobuf \x07\x08";
  const std::string oversized(3000, 'x');
  proto::AgentPacket forged;
  forged.mutable_output()->set_tick(5);
  for (int i = 0; i < 4; ++i) forged.mutable_output()->add_voltage_v(24.0);
  const std::string forged_bytes = forged.SerializeAsString();
  // A Hello whose team is invalid UTF-8: libprotobuf refuses it and, unrouted, prints a
  // 213-byte line for each one (10 MB of stderr from a 5 s flood).
  proto::AgentPacket bad_utf8;
  bad_utf8.mutable_hello()->set_team("blue");
  std::string bad_utf8_bytes = bad_utf8.SerializeAsString();
  bad_utf8_bytes.replace(bad_utf8_bytes.find("blue"), 4, "\xc3\x28\xff\xfe");
  for (int i = 0; i < 500; ++i) {
    ::sendto(fd, bad_utf8_bytes.data(), bad_utf8_bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  }
  for (int i = 0; i < 20; ++i) {
    ::sendto(fd, noise.data(), noise.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
    ::sendto(fd, oversized.data(), oversized.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
    ::sendto(fd, forged_bytes.data(), forged_bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::close(fd);

  ASSERT_EQ(server.process->wait(60.0), 0) << server.process->errors();
  EXPECT_EQ(good->wait(5.0), 0);
  const nlohmann::json summary = summary_of(*server.process);
  ASSERT_TRUE(summary.is_object());
  EXPECT_TRUE(summary["scenario_finished"].get<bool>());
  EXPECT_GE(summary["dropped"]["refused_hellos"].get<int>(), 3);
  EXPECT_GE(summary["dropped"]["malformed"].get<int>(), 20 + 400) << "the invalid UTF-8 Hellos are counted (a few may be lost on loopback)";
  EXPECT_GE(summary["dropped"]["protobuf_log_messages"].get<int>(), 400) << "and libprotobuf's complaints counted";
  EXPECT_LT(server.process->errors().size(), 1000u) << "nothing printed per datagram: " << server.process->errors().substr(0, 500);
  EXPECT_GE(summary["dropped"]["oversized"].get<int>(), 20);
  EXPECT_GE(summary["dropped"]["unregistered"].get<int>(), 20);
  // Realtime never waits: the ticks without a fresh answer are counted (issue #12), and on
  // a loaded 2-core machine under this flood they are many; what matters is that the robot
  // still drove the square.
  EXPECT_GT(summary["robots"][0]["answered"].get<int>(), 1000);
  for (const auto& arrival : summary["arrivals"]) EXPECT_LT(arrival["position_error_m"].get<double>(), 0.03);
}

TEST(AgentProcesses, AgentRetriesUntilTheServerAnswersAndExitsWhenItFallsSilent) {
  // Pick a free port, start the agent first, then the server on that port.
  const int port = test::free_udp_port();

  auto agent = start_agent(port, "blue", 0, kToken, "early_agent");
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  Server server = start_server({"--robots", "1", "--scenario", "idle", "--duration-s", "0.5", "--port", std::to_string(port)},
                               "late_server");
  ASSERT_EQ(server.process->wait(20.0), 0) << server.process->errors();
  EXPECT_EQ(agent->wait(5.0), 0) << agent->errors();  // registered, ran, told the match is over

  // A server that dies without a word: the agent's probe finds its port closed, and it
  // turns its motors off and exits.
  Server doomed = start_server({"--robots", "1", "--scenario", "idle", "--duration-s", "60", "--clock", "realtime"},
                               "doomed_server");
  auto orphan = start_agent(doomed.port, "blue", 0, kToken, "orphan");
  // Registered, then ticks for a while: the agent watches for its server's death once ticks flow.
  ASSERT_TRUE(doomed.process->wait_for_output("blue 0 registered", 10.0)) << doomed.process->output();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  doomed.process->signal(SIGKILL);
  EXPECT_EQ(orphan->wait(5.0), 3);
  EXPECT_THAT(orphan->errors(), HasSubstr("the server is gone"));

  // A server that is there but silent (frozen): no refusal comes back, so the silence
  // limit ends it.
  Server frozen = start_server({"--robots", "1", "--scenario", "idle", "--duration-s", "60", "--clock", "realtime"},
                               "frozen_server");
  auto waiting = start_agent(frozen.port, "blue", 0, kToken, "waiting");
  ASSERT_TRUE(frozen.process->wait_for_output("blue 0 registered", 10.0)) << frozen.process->output();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  frozen.process->signal(SIGSTOP);
  EXPECT_EQ(waiting->wait(5.0), 3);
  EXPECT_THAT(waiting->errors(), HasSubstr("no word from the server"));
  frozen.process->signal(SIGKILL);
}

TEST(AgentProcesses, AnAgentWhoseServerDiesBeforeTheKickOffNoticesAndExits) {
  // Two robots, one agent: the server waits for the other one, and dies meanwhile. The
  // registered agent keeps saying Hello until the first tick, so the dead server's port
  // refuses it (before, it waited for a tick for ever).
  Server server = start_server({"--robots", "2", "--scenario", "idle", "--duration-s", "5"}, "dies_before_kick_off");
  ASSERT_GT(server.port, 0);
  auto agent = start_agent(server.port, "blue", 0, kToken, "left_waiting");
  ASSERT_TRUE(server.process->wait_for_output("blue 0 registered (1 of 2)", 10.0)) << server.process->output();
  server.process->signal(SIGKILL);
  EXPECT_EQ(agent->wait(5.0), 3) << agent->errors();
  EXPECT_THAT(agent->errors(), HasSubstr("the server is gone"));
}

TEST(AgentProcesses, AgentStopsCleanlyOnSigterm) {
  Server server =
      start_server({"--robots", "1", "--scenario", "idle", "--duration-s", "60", "--clock", "realtime"}, "sigterm_server");
  auto agent = start_agent(server.port, "blue", 0, kToken, "sigterm_agent");
  ASSERT_TRUE(server.process->wait_for_output("blue 0 registered", 10.0)) << server.process->output();
  agent->signal(SIGTERM);
  EXPECT_EQ(agent->wait(5.0), 0);
  EXPECT_THAT(agent->errors(), HasSubstr("stopped by signal"));
  server.process->signal(SIGINT);
  EXPECT_EQ(server.process->wait(10.0), 0) << server.process->errors();
  EXPECT_TRUE(summary_of(*server.process)["stopped_by_signal"].get<bool>());
}

// Issue #16: with OMNI_STATIC_AGENT (the release build's default) omniteam-agent is one
// static position-independent image — no interpreter, no shared object to load, its
// addresses still randomised; otherwise an ordinary dynamically linked program. Every
// other test here runs the binary this one inspects, LockstepSquareMatchesTheInProcessRunBitForBit
// among them: linked either way, it computes the firmware's result bit for bit.
TEST(AgentProcesses, TheAgentIsOneStaticPositionIndependentImageWhenTheBuildSaysSo) {
  std::FILE* file = std::fopen(OMNITEAM_AGENT, "rb");
  ASSERT_NE(file, nullptr) << OMNITEAM_AGENT;
  Elf64_Ehdr header{};
  ASSERT_EQ(std::fread(&header, sizeof header, 1, file), 1u);
  ASSERT_EQ(std::memcmp(header.e_ident, ELFMAG, SELFMAG), 0);
  ASSERT_EQ(header.e_phentsize, sizeof(Elf64_Phdr));
  ASSERT_LT(header.e_phnum, 64);
  bool interpreter = false;
  bool dynamic = false;
  for (int i = 0; i < header.e_phnum; ++i) {
    Elf64_Phdr segment{};
    ASSERT_EQ(std::fseek(file, static_cast<long>(header.e_phoff + i * sizeof segment), SEEK_SET), 0);
    ASSERT_EQ(std::fread(&segment, sizeof segment, 1, file), 1u);
    interpreter = interpreter || segment.p_type == PT_INTERP;
    dynamic = dynamic || segment.p_type == PT_DYNAMIC;
  }
  std::fclose(file);
  EXPECT_EQ(header.e_type, ET_DYN) << "a position-independent executable either way";
  EXPECT_TRUE(dynamic) << "a PIE relocates itself: it keeps its dynamic section either way";
  EXPECT_EQ(interpreter, !OMNI_STATIC_AGENT) << (OMNI_STATIC_AGENT ? "a static image has no program interpreter"
                                                                     : "a dynamic one is loaded by ld.so");
}

}  // namespace
}  // namespace omni

namespace omni {
namespace {

// Issue #12: started before its server (as a user typing in two terminals would), an agent
// says once a second what it waits for; `localhost` names the loopback address.
TEST(AgentProcesses, AnAgentWaitingForItsServerSaysSoOnceASecondAndLocalhostWorks) {
  // A port nobody serves: bind one, note it, let it go.
  int free_port = 0;
  {
    ChildProcess probe({OMNITEAM_SERVER, "--robots", "1"}, "waiting_probe", {std::string("OMNITEAM_TOKEN=") + kToken});
    ASSERT_TRUE(probe.wait_for_output("listening on", 10.0)) << probe.errors();
    std::smatch match;
    const std::string out = probe.output();
    ASSERT_TRUE(std::regex_search(out, match, std::regex("127\\.0\\.0\\.1:([0-9]+)")));
    free_port = std::stoi(match[1]);
    probe.signal(SIGTERM);
    probe.wait(10.0);
  }
  ChildProcess waiting({OMNITEAM_AGENT, "--server", "localhost:" + std::to_string(free_port), "--team", "blue", "--robot", "0"},
                       "waiting_agent", {std::string("OMNITEAM_TOKEN=") + kToken});
  std::this_thread::sleep_for(std::chrono::milliseconds(2600));
  // Now the server comes, on that very port: the agent registers and plays the scenario.
  ChildProcess server({OMNITEAM_SERVER, "--robots", "1", "--port", std::to_string(free_port), "--scenario", "idle",
                       "--duration-s", "0.5"},
                      "waiting_server", {std::string("OMNITEAM_TOKEN=") + kToken});
  // Whichever side fails, both say what they saw (a run in CI once timed out here).
  ASSERT_EQ(server.wait(30.0), 0) << "server: " << server.output() << server.errors() << "\nagent: " << waiting.errors();
  EXPECT_EQ(waiting.wait(10.0), 0) << waiting.errors();
  const std::string said = waiting.errors();
  const std::string notice = "waiting for the server at 127.0.0.1:" + std::to_string(free_port);
  int notices = 0;
  for (auto at = said.find(notice); at != std::string::npos; at = said.find(notice, at + 1)) ++notices;
  EXPECT_GE(notices, 2) << said;
  EXPECT_LE(notices, 3) << "once a second, not once a retry: " << said;
  EXPECT_THAT(said, HasSubstr("match over"));
}

}  // namespace
}  // namespace omni

namespace omni {
namespace {

// A realtime 1 v 1 match of 2 s with agent processes over the hub's seeded lossy link
// (`chaos`, as --link-chaos takes it): its summary, or null if it did not end properly.
nlohmann::json realtime_one_against_one(const std::string& chaos, const std::string& name) {
  Server match = start_server(
      {"--match", "--clock", "realtime", "--robots-per-team", "1", "--half-s", "1", "--link-chaos", chaos}, name + "_server");
  if (match.port <= 0) {
    ADD_FAILURE() << "the server did not start";
    return nullptr;
  }
  auto blue = start_agent(match.port, "blue", 0, kToken, name + "_blue");
  auto yellow = start_agent(match.port, "yellow", 0, kToken, name + "_yellow");
  if (match.process->wait(60.0) != 0) {
    ADD_FAILURE() << match.process->errors();
    return nullptr;
  }
  blue->wait(5.0);
  yellow->wait(5.0);
  const std::string out = match.process->output();
  const auto at = out.rfind("summary: ");
  if (at == std::string::npos) {
    ADD_FAILURE() << "no summary in: " << out;
    return nullptr;
  }
  return nlohmann::json::parse(out.substr(at + 9), nullptr, false);
}

// Issue #12: realtime never waits, so misses went unnoticed on a loaded machine. A lossy
// link (the hub's seeded chaos) makes a third of the answers miss: the scenario counts
// them, and a match warns.
TEST(AgentProcesses, RealtimeMissesAreCountedInScenariosAndAMatchWarnsAboveOnePercent) {
  Server scenario = start_server({"--robots", "1", "--scenario", "idle", "--clock", "realtime", "--duration-s", "1",
                                  "--link-chaos", "loss=0.3,seed=3"},
                                 "realtime_scenario_server");
  ASSERT_GT(scenario.port, 0);
  auto agent = start_agent(scenario.port, "blue", 0, kToken, "realtime_scenario_agent");
  ASSERT_EQ(scenario.process->wait(60.0), 0) << scenario.process->errors();
  agent->wait(5.0);
  const nlohmann::json summary = summary_of(*scenario.process);
  ASSERT_TRUE(summary.is_object()) << scenario.process->output();
  EXPECT_GT(summary["robots"][0]["missing"].get<int>(), 100) << "about a third of 1000 ticks: " << summary["robots"][0].dump();

  const nlohmann::json match_summary = realtime_one_against_one("loss=0.3,seed=3", "realtime_match");
  ASSERT_TRUE(match_summary.is_object());
  // The misses, robot by robot (a loaded machine may add that the clock fell behind).
  std::vector<std::string> missed;
  for (const auto& warning : match_summary["warnings"]) {
    if (warning.get<std::string>().find(" missed ") != std::string::npos) missed.push_back(warning.get<std::string>());
  }
  ASSERT_EQ(missed.size(), 2u) << match_summary["warnings"].dump();
  EXPECT_THAT(missed[0], HasSubstr("blue 0 missed"));
  EXPECT_THAT(missed[1], HasSubstr("yellow 0 missed"));
}

// A robot's motor drivers cut its motors when no fresh command comes within their timeout
// (50 ms of sim time): with nine answers in ten lost, runs of 50 misses happen, but not the
// 250 that would make the robot unresponsive. Each cut is counted for the robot and listed
// in the summary's events, as the log lists it.
TEST(AgentProcesses, MotorTimeoutsAreCountedAndListedInTheMatchSummary) {
  const nlohmann::json summary = realtime_one_against_one("loss=0.9,seed=5", "motor_timeout");
  ASSERT_TRUE(summary.is_object());
  int counted = 0;
  for (const auto& robot : summary["robots"]) counted += robot["motor_timeouts"].get<int>();
  int listed = 0;
  for (const auto& e : summary["events"]) {
    if (e["kind"] != "motor_timeout") continue;
    ++listed;
    EXPECT_THAT(e["detail"].get<std::string>(), HasSubstr("motors cut to 0 V"));
    EXPECT_GE(e["robot"].get<int>(), 0);
  }
  EXPECT_GT(counted, 0) << "runs of 50 lost answers in 2 s at 90 % loss";
  EXPECT_EQ(listed, counted);
}

}  // namespace
}  // namespace omni
