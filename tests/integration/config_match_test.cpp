// Teams of 3-, 5-wheel and mixed robots from the configuration files in configs/, played
// through `omniteam match --config` with one agent process per robot, lockstep (issue
// #12): they play, a motor failed on them is detected and adapted to, the log records
// each robot's own layout, and the log re-simulates bit for bit from the configuration
// its header holds.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "replay/tools/recording.hpp"
#include "tools/child_process.hpp"
#include "temp_files.hpp"

namespace omni {
namespace {

using ::testing::HasSubstr;
using tools::ChildProcess;
using testing_support::temp_path;
using testing_support::read_json;

struct ConfigCase {
  const char* file;
  std::vector<int> blue_wheels;  // per blue robot, as the file says
  const char* fault;             // on blue 1
};

class ConfigMatch : public ::testing::TestWithParam<ConfigCase> {};

TEST_P(ConfigMatch, PlaysWithAgentProcessesAdaptsToAFailedMotorAndReplaysBitForBit) {
  const ConfigCase& c = GetParam();
  const std::string stem = std::filesystem::path(c.file).stem().string();
  const std::string log = temp_path(stem + ".omlog");
  const std::string summary_path = temp_path(stem + ".json");
  const std::string config = std::string(OMNI_SOURCE_DIR) + "/configs/" + c.file;
  ChildProcess match({OMNITEAM, "match", "--config", config, "--duration-s", "8", "--fault", c.fault, "--log", log,
                      "--summary-json", summary_path, "--quiet"},
                     "config_match_" + stem);
  ASSERT_EQ(match.wait(120.0), 0) << match.errors();
  const nlohmann::json summary = read_json(summary_path);
  ASSERT_TRUE(summary.is_object());
  EXPECT_EQ(summary["agents"], "process");
  EXPECT_EQ(summary["clock"], "lockstep");
  EXPECT_NEAR(summary["sim_time_s"].get<double>(), 8.0, 0.1);
  bool adapted = false;
  for (const auto& r : summary["robots"]) {
    EXPECT_EQ(r["missing"].get<int>(), 0) << r.dump();
    if (r["team"] == "blue" && r["number"] == 1) {
      adapted = r["state"] != "healthy";
      EXPECT_NE(r["state"], "healthy") << "the failed motor is found: " << r.dump();
      std::string reasons;
      for (const auto& h : r["health_events"]) reasons += h["reason"].get<std::string>() + "; ";
      EXPECT_THAT(reasons, HasSubstr("failed")) << reasons;
    } else {
      // No motor of another robot is reported failed; a slip (a collision as the match
      // ends) is routine and comes and goes.
      EXPECT_TRUE(r["state"] == "healthy" || r["state"] == "slipping") << r.dump();
    }
  }
  EXPECT_TRUE(adapted);

  // The log: every robot with its own layout, and the configuration that ran.
  const Result<replay::Recording> recording = replay::read_recording(log);
  ASSERT_TRUE(recording.ok()) << recording.error().message;
  const proto::log::LogHeader& header = recording.value().header;
  ASSERT_TRUE(header.has_config());
  const int per_team = static_cast<int>(header.config().robots_per_team());
  ASSERT_EQ(per_team, static_cast<int>(c.blue_wheels.size()));
  for (int i = 0; i < header.robots_size(); ++i) {
    const proto::log::RobotInfo& robot = header.robots(i);
    const int wheels = robot.description().axis_angles_rad_size();
    if (robot.team() == "blue") {
      EXPECT_EQ(wheels, c.blue_wheels[robot.number()]) << "blue " << robot.number();
    } else {
      EXPECT_EQ(wheels, 4) << "yellow " << robot.number() << ": the default robot";
    }
  }
  // One summary schema: what the match said and what its log says agree, key for key.
  ChildProcess replayed({OMNITEAM, "replay", log, "--summary-json", "-"}, "config_summary_" + stem);
  ASSERT_EQ(replayed.wait(60.0), 0) << replayed.errors();
  const nlohmann::json from_log = nlohmann::json::parse(replayed.output(), nullptr, false);
  ASSERT_TRUE(from_log.is_object()) << replayed.output();
  for (const char* key : {"schema", "blue", "yellow", "score", "seed", "clock", "state_hash"}) {
    EXPECT_EQ(from_log[key], summary[key]) << key;
  }
  EXPECT_EQ(summary["schema"], 1);
  EXPECT_NEAR(from_log["sim_time_s"].get<double>(), summary["sim_time_s"].get<double>(), 0.02);
  ASSERT_EQ(from_log["robots"].size(), summary["robots"].size());
  for (std::size_t r = 0; r < summary["robots"].size(); ++r) {
    for (const char* key : {"team", "number", "state", "health_events", "slip_episodes"}) {
      EXPECT_EQ(from_log["robots"][r][key], summary["robots"][r][key]) << "robot " << r << ": " << key;
    }
  }
  ChildProcess verify({OMNITEAM, "replay", log, "--verify"}, "config_verify_" + stem);
  EXPECT_EQ(verify.wait(120.0), 0) << verify.output() << verify.errors();
  EXPECT_THAT(verify.output(), HasSubstr("verify: OK"));
  // The robot table shows the robot's own wheels: one column group per wheel.
  ChildProcess table({OMNITEAM, "replay", log, "--robot", "blue:1", "--from", "3s", "--to", "3.1s"}, "config_table_" + stem);
  ASSERT_EQ(table.wait(30.0), 0) << table.errors();
  const std::string last_wheel = "wheel " + std::to_string(c.blue_wheels[1]) + ":";
  const std::string beyond = "wheel " + std::to_string(c.blue_wheels[1] + 1) + ":";
  EXPECT_THAT(table.output(), HasSubstr(last_wheel));
  EXPECT_THAT(table.output(), ::testing::Not(HasSubstr(beyond)));
  std::filesystem::remove(log);
  std::filesystem::remove(summary_path);
}

INSTANTIATE_TEST_SUITE_P(Configs, ConfigMatch,
                         ::testing::Values(ConfigCase{"three_wheel.txtpb", {3, 3, 3}, "blue:1:motor2:open@3s"},
                                           ConfigCase{"five_wheel.txtpb", {5, 5, 5}, "blue:1:motor4:open@3s"},
                                           ConfigCase{"mixed_team.txtpb", {3, 5, 4}, "blue:1:motor5:open@3s"}),
                         [](const ::testing::TestParamInfo<ConfigCase>& param) {
                           return std::filesystem::path(param.param.file).stem().string();
                         });

TEST(ConfigMatch, ABadConfigurationStopsOmniteamMatchBeforeAnythingStartsWithOneLine) {
  const std::string path = temp_path("bad.txtpb");
  {
    std::ofstream file(path);
    file << "robots_per_team: 2\nblue {\n  robot { wheel_angles_deg: [0, 45, 90, 135, 180, 225, 270, 315, 350] }\n}\n";
  }
  ChildProcess match({OMNITEAM, "match", "--config", path, "--quiet"}, "config_bad");
  EXPECT_EQ(match.wait(30.0), 1);
  EXPECT_EQ(match.errors(), "omniteam match: " + path + ":3:11: blue.robot.wheel_angles_deg: 9 wheels; a robot has 3 … 8\n");
  EXPECT_EQ(match.output(), "") << "nothing started";
  ChildProcess check({OMNITEAM, "config", "check", path}, "config_check_bad");
  EXPECT_EQ(check.wait(30.0), 1);
  EXPECT_THAT(check.errors(), HasSubstr(path + ":3:11: blue.robot.wheel_angles_deg"));
  std::filesystem::remove(path);
}

TEST(ConfigMatch, ConfigPrintShowsTheEffectiveConfigurationWhichReadsBackAsTheSameMatch) {
  ChildProcess print({OMNITEAM, "config", "print", std::string(OMNI_SOURCE_DIR) + "/configs/mixed_team.txtpb"}, "config_print");
  ASSERT_EQ(print.wait(30.0), 0) << print.errors();
  const std::string printed = temp_path("printed.txtpb");
  {
    std::ofstream file(printed);
    file << print.output();
  }
  EXPECT_THAT(print.output(), HasSubstr("wheel_angles_deg: [18, 90, 162, 234, 306]"));
  EXPECT_THAT(print.output(), HasSubstr("supply_voltage_v: 24")) << "defaults filled in";
  ChildProcess again({OMNITEAM, "config", "print", printed}, "config_print_again");
  ASSERT_EQ(again.wait(30.0), 0) << again.errors();
  EXPECT_EQ(again.output(), print.output()) << "the effective configuration is a fixed point";
  std::filesystem::remove(printed);
}

// `--inproc-threads 2` through the real programs: the same match as on one thread (state
// hash, score, every robot's health), said so in the summary and the result line, and its
// log verifies — re-simulated on one thread.
TEST(ConfigMatch, InProcessAgentsOnTwoThreadsPlayTheMatchTheyPlayOnOne) {
  nlohmann::json summaries[2];
  const std::string log = temp_path("two_threads.omlog");
  for (const int threads : {1, 2}) {
    const std::string summary_path = temp_path("threads_" + std::to_string(threads) + ".json");
    std::vector<std::string> args = {OMNITEAM, "match", "--agents", "inproc", "--robots-per-team", "4", "--duration-s", "6",
                                     "--fault", "blue:1:motor2:open@2s", "--inproc-threads", std::to_string(threads),
                                     "--summary-json", summary_path};
    if (threads == 2) args.insert(args.end(), {"--log", log});
    ChildProcess match(args, "threads_match_" + std::to_string(threads));
    ASSERT_EQ(match.wait(120.0), 0) << match.errors();
    EXPECT_THAT(match.output(), HasSubstr(threads == 2 ? "inproc agents on 2 threads, " : "inproc agents)"));
    summaries[threads - 1] = read_json(summary_path);
    ASSERT_TRUE(summaries[threads - 1].is_object());
    EXPECT_EQ(summaries[threads - 1]["inproc_threads"], threads);
    // On two threads the summary says how much of the work the helper shared (whether it
    // pays depends on the machine: HelperThread's trials).
    EXPECT_EQ(summaries[threads - 1].contains("inproc_helper"), threads == 2);
    std::remove(summary_path.c_str());
  }
  for (const char* key : {"state_hash", "score", "sim_time_s", "goals"}) {
    EXPECT_EQ(summaries[0][key], summaries[1][key]) << key;
  }
  ASSERT_EQ(summaries[0]["robots"].size(), 8u);
  ASSERT_EQ(summaries[1]["robots"].size(), 8u);
  for (std::size_t r = 0; r < 8; ++r) {
    for (const char* key : {"state", "health_events", "slip_episodes", "answered", "missing"}) {
      EXPECT_EQ(summaries[0]["robots"][r][key], summaries[1]["robots"][r][key]) << "robot " << r << ": " << key;
    }
  }
  EXPECT_NE(summaries[1]["robots"][1]["state"], "healthy") << "blue 1's open motor is found on two threads too";
  ChildProcess verify({OMNITEAM, "replay", log, "--verify"}, "threads_verify");
  EXPECT_EQ(verify.wait(120.0), 0) << verify.output() << verify.errors();
  EXPECT_THAT(verify.output(), HasSubstr("verify: OK"));
  std::remove(log.c_str());
}

}  // namespace
}  // namespace omni
