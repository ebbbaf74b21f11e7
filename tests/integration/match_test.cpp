// Whole matches through the real commands: omniteam match, omniteam-server --match with
// agent processes over UDP, and the in-process agents.

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tools/child_process.hpp"
#include "match_processes.hpp"
#include "temp_files.hpp"

namespace omni {
namespace {

using ::testing::HasSubstr;
using tools::ChildProcess;
using testing_support::temp_path;
using testing_support::read_json;
using testing_support::server_summary;

const nlohmann::json* robot(const nlohmann::json& summary, const std::string& team, int number) {
  for (const auto& r : summary["robots"]) {
    if (r["team"] == team && r["number"] == number) return &r;
  }
  return nullptr;
}

TEST(Match, ShortLockstepMatchWithAgentProcessesFinishesAndBasicScoresAgainstIdle) {
  const std::string summary_path = temp_path("basic_vs_idle.json");
  ChildProcess match({OMNITEAM, "match", "--robots-per-team", "3", "--duration-s", "40", "--blue", "basic", "--yellow",
                      "idle", "--summary-json", summary_path, "--quiet"},
                     "match_basic_idle");
  ASSERT_EQ(match.wait(120.0), 0) << match.errors();
  EXPECT_THAT(match.output(), HasSubstr("Final score"));
  const nlohmann::json summary = read_json(summary_path);
  ASSERT_TRUE(summary.is_object());
  EXPECT_TRUE(summary["finished"].get<bool>());
  EXPECT_EQ(summary["agents"], "process");
  EXPECT_NEAR(summary["sim_time_s"].get<double>(), 40.0, 0.1);
  EXPECT_GT(summary["score"]["blue"].get<int>(), 0);
  EXPECT_EQ(summary["score"]["yellow"].get<int>(), 0);
  ASSERT_EQ(summary["goals"].size(), static_cast<std::size_t>(summary["score"]["blue"].get<int>()));
  for (const auto& r : summary["robots"]) EXPECT_EQ(r["missing"].get<int>(), 0);
  std::filesystem::remove(summary_path);
}

TEST(Match, OpenMotorMakesTheRobotDegradedQuicklyAndItsCommandsRespectTheReducedCapability) {
  ChildProcess server({OMNITEAM_SERVER, "--match", "--agents", "inproc", "--robots-per-team", "6", "--half-s", "10",
                       "--fault", "blue:2:motor1:open@5s", "--fault", "yellow:1:motor1:open@4s", "--fault",
                       "yellow:1:motor3:open@4s"},
                      "match_faults");
  ASSERT_EQ(server.wait(60.0), 0) << server.errors();
  const nlohmann::json summary = server_summary(server);
  ASSERT_TRUE(summary.is_object());
  const nlohmann::json* blue2 = robot(summary, "blue", 2);
  ASSERT_NE(blue2, nullptr);
  double degraded_at = -1.0;
  for (const auto& h : (*blue2)["health_events"]) {
    if (h["state"] == "degraded" && degraded_at < 0) degraded_at = h["time_s"].get<double>();
  }
  EXPECT_GE(degraded_at, 5.0);
  EXPECT_LE(degraded_at, 5.5) << "marked degraded within 0.5 s of the fault";
  EXPECT_EQ((*blue2)["state"], "degraded");
  // Its commands never exceed what its remaining motors can deliver (3 m/s × speed scale).
  const double scale = (*blue2)["speed_scale"].get<double>();
  EXPECT_LT(scale, 1.0);
  EXPECT_LE((*blue2)["max_commanded_speed_mps_since_change"].get<double>(), 3.0 * scale + 1e-9);
  // Two motors open: non-omnidirectional.
  const nlohmann::json* yellow1 = robot(summary, "yellow", 1);
  ASSERT_NE(yellow1, nullptr);
  EXPECT_EQ((*yellow1)["state"], "non_omnidirectional");
  EXPECT_FALSE((*yellow1)["omnidirectional"].get<bool>());
}

TEST(Match, KilledAgentIsMarkedUnresponsiveAndTakenOutWhileTheMatchCompletes) {
  const std::vector<std::string> token = {"OMNITEAM_TOKEN=kill-test"};
  // Halves long enough that the first progress line (after 1 s of wall time) comes while
  // the match still runs: 2 v 2 in lockstep can play 16 s in under a second.
  ChildProcess server({OMNITEAM_SERVER, "--match", "--robots-per-team", "2", "--half-s", "30"}, "match_kill_server", token);
  ASSERT_TRUE(server.wait_for_output("listening on", 10.0)) << server.errors();
  std::smatch match;
  const std::string first = server.output();
  ASSERT_TRUE(std::regex_search(first, match, std::regex("127\\.0\\.0\\.1:([0-9]+)")));
  const std::string endpoint = "127.0.0.1:" + match[1].str();
  std::vector<std::unique_ptr<ChildProcess>> agents;
  for (const char* team : {"blue", "yellow"}) {
    for (int n = 0; n < 2; ++n) {
      agents.push_back(std::make_unique<ChildProcess>(
          std::vector<std::string>{OMNITEAM_AGENT, "--server", endpoint, "--team", team, "--robot", std::to_string(n)},
          std::string("kill_agent_") + team + std::to_string(n), token));
    }
  }
  ASSERT_TRUE(server.wait_for_output("progress: t", 20.0));
  agents[3]->signal(SIGKILL);  // yellow 1 crashes
  ASSERT_EQ(server.wait(120.0), 0) << server.errors();
  const nlohmann::json summary = server_summary(server);
  ASSERT_TRUE(summary.is_object());
  EXPECT_TRUE(summary["finished"].get<bool>());
  const nlohmann::json* lost = robot(summary, "yellow", 1);
  ASSERT_NE(lost, nullptr);
  EXPECT_EQ((*lost)["state"], "unresponsive");
  bool taken_out = false;
  for (const auto& e : summary["events"]) {
    taken_out = taken_out || (e["kind"] == "adaptation" && e["team"] == "yellow" && e["robot"] == 1);
  }
  EXPECT_TRUE(taken_out);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(agents[static_cast<std::size_t>(i)]->wait(5.0), 0);
}

TEST(Match, SameSeedTwiceInLockstepGivesTheSameScoreAndFinalStateHash) {
  auto run = [](const std::string& agents, const std::string& name) {
    std::vector<std::string> args = {OMNITEAM, "match", "--robots-per-team", "3", "--duration-s", "20", "--seed", "7",
                                     "--agents", agents, "--summary-json", temp_path(name), "--quiet"};
    ChildProcess match(args, name);
    EXPECT_EQ(match.wait(120.0), 0) << match.errors();
    nlohmann::json summary = read_json(temp_path(name));
    std::filesystem::remove(temp_path(name));
    return summary;
  };
  const nlohmann::json a = run("process", "seed_a");
  const nlohmann::json b = run("process", "seed_b");
  const nlohmann::json c = run("inproc", "seed_c");
  ASSERT_TRUE(a.is_object() && b.is_object() && c.is_object());
  EXPECT_EQ(a["score"], b["score"]);
  EXPECT_EQ(a["state_hash"], b["state_hash"]);
  // The in-process agents run the same code: identical to the agent processes.
  EXPECT_EQ(a["state_hash"], c["state_hash"]);
}

TEST(Match, TheExamplePluginPlaysAndAWrongVersionLibraryIsAClearError) {
  const std::string summary_path = temp_path("plugin.json");
  ChildProcess match({OMNITEAM, "match", "--agents", "inproc", "--robots-per-team", "3", "--duration-s", "20", "--blue",
                      EXAMPLE_STRATEGY, "--yellow", "idle", "--summary-json", summary_path, "--quiet"},
                     "match_plugin");
  ASSERT_EQ(match.wait(60.0), 0) << match.errors();
  const nlohmann::json summary = read_json(summary_path);
  ASSERT_TRUE(summary.is_object());
  for (const auto& e : summary["events"]) EXPECT_NE(e["kind"], "strategy_error") << e.dump();
  std::filesystem::remove(summary_path);
  ChildProcess wrong({OMNITEAM, "match", "--agents", "inproc", "--blue", WRONG_ABI_PLUGIN, "--quiet"}, "match_wrong_abi");
  EXPECT_NE(wrong.wait(30.0), 0);
  EXPECT_THAT(wrong.errors(), HasSubstr("built for ABI version 999"));
}

TEST(Match, VisionNoiseAndLatencyAreSeededAndTakeEffect) {
  auto run = [](std::vector<std::string> extra, const std::string& name) {
    std::vector<std::string> args = {OMNITEAM_SERVER, "--match", "--agents", "inproc", "--robots-per-team", "3",
                                     "--half-s", "15", "--blue", "basic", "--yellow", "idle"};
    args.insert(args.end(), extra.begin(), extra.end());
    ChildProcess server(args, name);
    EXPECT_EQ(server.wait(60.0), 0) << server.errors();
    return server_summary(server);
  };
  const nlohmann::json clean = run({}, "vision_clean");
  const nlohmann::json noisy = run({"--vision-noise-m", "0.01", "--vision-latency-ms", "50"}, "vision_noisy");
  const nlohmann::json again = run({"--vision-noise-m", "0.01", "--vision-latency-ms", "50"}, "vision_again");
  ASSERT_TRUE(clean.is_object() && noisy.is_object() && again.is_object());
  EXPECT_NE(clean["state_hash"], noisy["state_hash"]) << "the noise reached the strategies";
  EXPECT_EQ(noisy["state_hash"], again["state_hash"]) << "and it is seeded";
  EXPECT_GT(noisy["score"]["blue"].get<int>(), 0) << "basic still scores through 1 cm noise and 50 ms latency";
}

TEST(Match, CtrlCStopsTheMatchCleanly) {
  const std::string summary_path = temp_path("interrupted.json");
  ChildProcess match({OMNITEAM, "match", "--robots-per-team", "2", "--duration-s", "600", "--summary-json",
                      summary_path, "--quiet"},
                     "match_interrupted");
  std::this_thread::sleep_for(std::chrono::seconds(3));
  match.signal(SIGINT);
  // Issue #12: the summary is kept and says when; the exit status is an interrupted program's.
  EXPECT_EQ(match.wait(20.0), 130) << match.errors();
  EXPECT_THAT(match.output(), HasSubstr("The match was stopped at"));
  const nlohmann::json summary = read_json(summary_path);
  ASSERT_TRUE(summary.is_object());
  EXPECT_TRUE(summary["stopped"].get<bool>());
  EXPECT_FALSE(summary["finished"].get<bool>());
  EXPECT_LT(summary["sim_time_s"].get<double>(), 300.0);
  EXPECT_GT(summary["stopped_at_s"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(summary["stopped_at_s"].get<double>(), summary["sim_time_s"].get<double>());
  EXPECT_EQ(match.errors().find("the agent of"), std::string::npos) << "every agent ended cleanly: " << match.errors();
  std::filesystem::remove(summary_path);
}

// Issue #12: nothing is played for a result that cannot be kept.
TEST(Match, ASummaryThatCannotBeWrittenIsRefusedBeforeTheMatchStarts) {
  ChildProcess match({OMNITEAM, "match", "--agents", "inproc", "--duration-s", "600", "--summary-json",
                      "/nonexistent-folder/summary.json", "--quiet"},
                     "match_bad_summary");
  EXPECT_EQ(match.wait(10.0), 1) << "refused at once, not after ten minutes of play";
  EXPECT_THAT(match.errors(), HasSubstr("--summary-json: cannot write /nonexistent-folder/summary.json"));
  EXPECT_EQ(match.output(), "");
  ChildProcess server({OMNITEAM_SERVER, "--match", "--agents", "inproc", "--half-s", "300", "--summary-json",
                       "/nonexistent-folder/summary.json"},
                      "server_bad_summary");
  EXPECT_EQ(server.wait(10.0), 1);
  EXPECT_THAT(server.errors(), HasSubstr("cannot write /nonexistent-folder/summary.json"));
}

TEST(Match, EventsAreInTimeOrderAndAFaultThatNeverCameDueIsNotListed) {
  ChildProcess server({OMNITEAM_SERVER, "--match", "--agents", "inproc", "--robots-per-team", "2", "--half-s", "3",
                       "--fault", "blue:1:motor1:open@5s", "--fault", "blue:0:motor2:open@2s", "--fault",
                       "yellow:0:motor1:open@100s"},
                      "match_event_order");
  ASSERT_EQ(server.wait(60.0), 0) << server.errors();
  const nlohmann::json summary = server_summary(server);
  ASSERT_TRUE(summary.is_object());
  double previous = -1.0;
  int faults = 0;
  for (const auto& e : summary["events"]) {
    EXPECT_GE(e["time_s"].get<double>(), previous) << e.dump();
    previous = e["time_s"].get<double>();
    if (e["kind"] == "fault") {
      ++faults;
      EXPECT_NE(e["detail"], "yellow:0:motor1:open@100s") << "the match ended at 6 s";
    }
  }
  EXPECT_EQ(faults, 2);
}

TEST(Match, UnknownStrategyAndBadFaultAreClearErrors) {
  ChildProcess unknown({OMNITEAM, "match", "--blue", "tiki-taka", "--agents", "inproc", "--quiet"}, "match_unknown");
  EXPECT_NE(unknown.wait(30.0), 0);
  EXPECT_THAT(unknown.errors(), HasSubstr("unknown strategy 'tiki-taka'"));
  EXPECT_THAT(unknown.errors(), HasSubstr("idle, formation, basic"));
  ChildProcess fault({OMNITEAM, "match", "--fault", "blue:9:motor1:open@5s", "--agents", "inproc", "--quiet"},
                     "match_bad_fault");
  EXPECT_NE(fault.wait(30.0), 0);
  EXPECT_THAT(fault.errors(), HasSubstr("robot '9' is not 0"));
}

}  // namespace
}  // namespace omni

namespace omni {
namespace {

// Issue #10, defect 6: a plug-in that crashes, aborts, hangs or hoards memory ends only its
// own process; the match plays on with that team stopped, and the error is an event.
void expect_team_stopped_and_match_completed(const std::string& plugin, const std::string& name,
                                             const std::string& reason) {
  const std::string summary_path = temp_path(name + ".json");
  ChildProcess match({OMNITEAM, "match", "--agents", "inproc", "--robots-per-team", "2", "--duration-s", "4", "--blue",
                      plugin, "--yellow", "formation", "--summary-json", summary_path, "--quiet"},
                     name);
  ASSERT_EQ(match.wait(120.0), 0) << match.errors();
  const nlohmann::json summary = read_json(summary_path);
  ASSERT_TRUE(summary.is_object());
  EXPECT_NEAR(summary["sim_time_s"].get<double>(), 4.0, 0.1) << "the match played to its end";
  bool reported = false;
  int errors = 0;
  for (const auto& e : summary["events"]) {
    if (e["kind"] == "strategy_error" && e["team"] == "blue") {
      ++errors;
      reported = reported || e["detail"].get<std::string>().find(reason) != std::string::npos;
    }
  }
  EXPECT_TRUE(reported) << "no strategy_error for blue saying '" << reason << "': " << summary["events"].dump().substr(0, 2000);
  EXPECT_EQ(errors, 1) << "reported once, then the team stays stopped";
  std::filesystem::remove(summary_path);
}

TEST(PluginIsolation, ACrashingPluginStopsOnlyItsTeam) {
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer catches the segfault itself and exits with status 1.
  expect_team_stopped_and_match_completed(CRASH_PLUGIN, "plugin_crash", "its process ended");
#else
  expect_team_stopped_and_match_completed(CRASH_PLUGIN, "plugin_crash", "killed by signal 11");
#endif
}

TEST(PluginIsolation, AnAbortingPluginStopsOnlyItsTeam) {
  expect_team_stopped_and_match_completed(ABORT_PLUGIN, "plugin_abort", "killed by signal 6");
}

TEST(PluginIsolation, AHangingPluginIsStoppedAfterItsDeadline) {
  expect_team_stopped_and_match_completed(HANG_PLUGIN, "plugin_hang", "did not answer within 500 ms");
}

TEST(PluginIsolation, APluginThatHoardsMemoryHitsItsLimitAndStopsOnlyItsTeam) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "sanitizer builds cannot limit a process's address space";
#else
  // Whichever comes first: the 2 GB limit (malloc fails, it aborts) or the tick deadline.
  expect_team_stopped_and_match_completed(HOARD_PLUGIN, "plugin_hoard", "its process");
#endif
}

TEST(PluginIsolation, APluginGetsNoDescriptorOfTheServersButItsOwnChannel) {
  // A descriptor without close-on-exec in the process that starts the match (and so in
  // omniteam match and the server), besides the configuration omniteam match hands the
  // server so: the plug-in host has stdin, stdout, stderr and its channel (3), nothing else.
  const int stray = ::open("/dev/null", O_RDONLY);  // no O_CLOEXEC, on purpose
  ASSERT_GE(stray, 0);
  const int high = ::dup2(stray, 40);
  ::close(stray);
  ASSERT_EQ(high, 40);
  const std::string summary_path = temp_path("plugin_snoop.json");
  ChildProcess match({OMNITEAM, "match", "--agents", "inproc", "--robots-per-team", "2", "--duration-s", "1", "--blue",
                      SNOOP_PLUGIN, "--summary-json", summary_path, "--quiet"},
                     "plugin_snoop");
  ::close(high);
  ASSERT_EQ(match.wait(120.0), 0) << match.errors();
  const nlohmann::json summary = read_json(summary_path);
  ASSERT_TRUE(summary.is_object());
  std::string seen;
  for (const auto& e : summary["events"]) {
    if (e["kind"] == "strategy_error" && e["team"] == "blue") seen = e["detail"].get<std::string>();
  }
  EXPECT_THAT(seen, HasSubstr("descriptors [0 1 2 3]")) << summary["events"].dump().substr(0, 2000);
  std::filesystem::remove(summary_path);
}

TEST(PluginIsolation, CtrlCEndsAMatchWhosePluginHangs) {
  ChildProcess match({OMNITEAM, "match", "--agents", "inproc", "--robots-per-team", "2", "--duration-s", "600", "--blue",
                      HANG_PLUGIN},
                     "plugin_hang_interrupted");
  ASSERT_TRUE(match.started());
  // The first progress line comes after 1 s of wall time: the plug-in (hanging at its 10th
  // tick, 0.17 s of play) has been stopped by then, and the server is running.
  for (int i = 0; i < 1200 && match.errors().find("real time") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_THAT(match.errors(), HasSubstr("real time"));
  match.signal(SIGINT);
  EXPECT_EQ(match.wait(10.0), 130) << "stopped, as a shell reports an interrupted program: " << match.errors();
}

}  // namespace
}  // namespace omni
