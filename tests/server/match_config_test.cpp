// The match configuration (issue #12): text files read with the place of every field,
// defaults filled in, bad values refused in one line that names file, line, field and
// value, the options it makes — and back, exactly, so that a log's header re-simulates
// the match it records. Every file in configs/ is read here.

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "field/world.hpp"
#include "server/config/match_config.hpp"
#include "server/config/match_flags.hpp"

namespace omni::server {
namespace {

using ::testing::HasSubstr;

std::uint64_t world_hash(const MatchRunOptions& options) {
  Result<field::World> world = field::World::create(match_world(options));
  EXPECT_TRUE(world.ok()) << (world.ok() ? "" : world.error().message);
  return world.ok() ? world.value().state_hash() : 0;
}

MatchRunOptions from_text(const std::string& text) {
  Result<LoadedConfig> loaded = parse_match_config(text, "test.txtpb");
  EXPECT_TRUE(loaded.ok()) << (loaded.ok() ? "" : loaded.error().message);
  Result<MatchRunOptions> options = match_run_options(loaded.value());
  EXPECT_TRUE(options.ok()) << (options.ok() ? "" : options.error().message);
  return options.ok() ? options.value() : MatchRunOptions{};
}

std::vector<double> degrees(std::initializer_list<double> values) {
  std::vector<double> rad;
  for (double d : values) rad.push_back(kinematics::deg_to_rad(d));
  return rad;
}

TEST(MatchConfig, AnEmptyConfigurationIsTheDefaultMatch) {
  const MatchRunOptions defaults;
  const MatchRunOptions o = from_text("");
  EXPECT_EQ(o.match.robots_per_team, defaults.match.robots_per_team);
  EXPECT_EQ(o.match.blue, defaults.match.blue);
  EXPECT_EQ(o.match.yellow, defaults.match.yellow);
  EXPECT_EQ(o.match.seed, defaults.match.seed);
  EXPECT_EQ(o.match.referee.half_s, defaults.match.referee.half_s);
  EXPECT_EQ(o.control_period.seconds(), defaults.control_period.seconds());
  EXPECT_EQ(o.clock.clock, defaults.clock.clock);
  EXPECT_EQ(o.clock.deadline_s, defaults.clock.deadline_s);
  EXPECT_FALSE(o.inproc_agents);
  EXPECT_TRUE(o.log_path.empty());
  EXPECT_EQ(world_hash(o), world_hash(defaults)) << "the same world, robot for robot";
}

TEST(MatchConfig, OptionsSurviveTheRoundTripThroughTheConfigurationExactly) {
  std::vector<MatchRunOptions> cases(4);
  cases[1].match.robots_per_team = 3;
  field::RobotSpec three;
  three.layout.axis_angles_rad = degrees({30, 150, 270});  // 150°: its radians do not survive a plain rad → deg → rad
  three.layout.contact_radius_m = 0.075;
  field::RobotSpec five;
  five.layout.axis_angles_rad = degrees({18, 90, 162, 234, 306});
  five.layout.mass_kg = 2.8;
  cases[1].blue_robots = {three, five, field::RobotSpec{}};
  cases[1].yellow_robots = {five, five, five};
  cases[1].faults = {"blue:1:motor5:open@2s"};
  cases[1].match.vision_noise_m = 0.003;
  cases[1].match.vision_noise_rad = 0.02;
  cases[1].match.vision_latency_frames = 2;
  cases[2].division_a = true;
  cases[2].match.robots_per_team = 11;
  cases[2].control_period = ControlPeriod::from_seconds(0.002).value();
  cases[2].clock.clock = Clock::realtime;
  cases[2].floor_patches = {{{-1.0, -1.0}, {1.0, 0.5}, 0.3}};
  cases[2].ball.rolling_deceleration_mps2 = 0.55;
  field::FieldSpec custom;
  custom.length_m = 7.0;
  custom.width_m = 5.0;
  cases[3].custom_field = custom;
  cases[3].match.referee.half_s = 17.5;
  cases[3].match.monitor.stuck_s = 1.5;
  cases[3].inproc_agents = true;
  cases[3].inproc_threads = 2;
  cases[3].view.enabled = true;
  cases[3].view.listen = {0x7f000001u, 8099};
  cases[3].view.frame_rate_hz = 12;
  cases[3].view.start_paused = true;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const proto::MatchConfig config = match_config_of(cases[k]);
    const Result<MatchRunOptions> back = match_run_options(config);
    ASSERT_TRUE(back.ok()) << "case " << k << ": " << back.error().message;
    EXPECT_EQ(match_config_of(back.value()).SerializeAsString(), config.SerializeAsString()) << "case " << k;
    EXPECT_EQ(world_hash(back.value()), world_hash(cases[k])) << "case " << k << ": the same world";
    for (const TeamColor team : {TeamColor::blue, TeamColor::yellow}) {
      for (int n = 0; n < cases[k].match.robots_per_team; ++n) {
        EXPECT_EQ(match_robot(back.value(), team, n).layout.axis_angles_rad, match_robot(cases[k], team, n).layout.axis_angles_rad)
            << "case " << k << ", " << to_string(team) << " " << n << ": the very same radians";
      }
    }
    EXPECT_EQ(back.value().faults, cases[k].faults);
    EXPECT_EQ(back.value().match.vision_latency_frames, cases[k].match.vision_latency_frames);
    EXPECT_EQ(back.value().control_period.seconds(), cases[k].control_period.seconds());
    EXPECT_EQ(back.value().inproc_threads, cases[k].inproc_threads) << "case " << k;
    EXPECT_EQ(back.value().view.enabled, cases[k].view.enabled) << "case " << k;
    EXPECT_EQ(back.value().view.listen, cases[k].view.listen) << "case " << k;
    EXPECT_EQ(back.value().view.frame_rate_hz, cases[k].view.frame_rate_hz) << "case " << k;
    EXPECT_EQ(back.value().view.start_paused, cases[k].view.start_paused) << "case " << k;
  }
}

TEST(MatchConfig, TheEffectiveConfigurationHasEveryFieldFilledIn) {
  const proto::MatchConfig e = effective_match_config(parse_match_config("blue { robot { wheel_angles_deg: [30, 150, 270] } }", "t")
                                                          .value()
                                                          .config);
  // Every optional field of every message reached (except the per-robot lists, custom
  // field dimensions and patches, which hold only what was written) is set.
  std::vector<std::string> missing;
  std::function<void(const google::protobuf::Message&, const std::string&)> walk = [&](const google::protobuf::Message& m,
                                                                                       const std::string& at) {
    const auto* descriptor = m.GetDescriptor();
    const auto* reflection = m.GetReflection();
    for (int i = 0; i < descriptor->field_count(); ++i) {
      const auto* field = descriptor->field(i);
      const std::string name = at + field->name();
      if (field->is_repeated() || name == "field.custom") continue;
      if (field->type() == google::protobuf::FieldDescriptor::TYPE_MESSAGE) {
        walk(reflection->GetMessage(m, field), name + ".");
      } else if (!reflection->HasField(m, field)) {
        missing.push_back(name);
      }
    }
  };
  walk(e, "");
  EXPECT_THAT(missing, ::testing::ElementsAre("log")) << "only the log path has no default (no log)";
  EXPECT_EQ(e.blue().robot().wheel_angles_deg_size(), 3) << "the file's angles replace the default robot's";
  EXPECT_EQ(e.yellow().robot().wheel_angles_deg_size(), 4);
}

TEST(MatchConfig, AParseErrorNamesTheFileLineAndColumn) {
  const Result<LoadedConfig> loaded = parse_match_config("robots_per_team: 3\nblu { }\n", "team.txtpb");
  ASSERT_FALSE(loaded.ok());
  EXPECT_THAT(loaded.error().message, HasSubstr("team.txtpb:2:"));
  EXPECT_THAT(loaded.error().message, HasSubstr("blu"));
  const Result<LoadedConfig> missing = read_match_config("/nonexistent/match.txtpb");
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.error().message, HasSubstr("/nonexistent/match.txtpb: cannot be read"));
}

TEST(MatchConfig, EachConfigurationThatCannotBeMetIsOneLineNamingFileLineFieldAndValue) {
  struct Case {
    const char* text;
    const char* where;  // file:line
    const char* path;
    const char* value;
  };
  const Case cases[] = {
      {"robots_per_team: 3\nblue {\n  robot { wheel_angles_deg: [0, 40, 80, 120, 160, 200, 240, 280, 320] }\n}\n", "bad.txtpb:3:",
       "blue.robot.wheel_angles_deg", "9 wheels"},
      {"yellow {\n robot {\n  wheel_angles_deg: [10, 10, 190, 190]\n }\n}\n", "bad.txtpb:3:", "yellow.robot.wheel_angles_deg",
       "rank D = 2"},
      {"blue {\n  robots { }\n  robots { chassis_radius_m: 0.1 }\n}\n", "bad.txtpb:3:", "blue.robots[1].chassis_radius_m", "0.1 m"},
      {"physics {\n  floor_patches { min_x_m: 1 max_x_m: 9 min_y_m: 0 max_y_m: 1 }\n}\n", "bad.txtpb:2:",
       "physics.floor_patches[0].max_x_m", "9 m is off the field"},
      {"\nyellow { strategy: \"clever\" }\n", "bad.txtpb:2:", "yellow.strategy", "'clever'"},
      {"clock {\n  clock: \"fast\"\n}\n", "bad.txtpb:2:", "clock.clock", "'fast'"},
      {"clock { control_period_ms: 1.5 }\n", "bad.txtpb:1:", "clock.control_period_ms", "1.5 ms"},
      {"robots_per_team: 3\nfaults: \"blue:1:motor1:open@2s\"\nfaults: \"blue:5:motor1:open@3s\"\n", "bad.txtpb:3:", "faults[1]",
       "blue:5:motor1"},
      {"robots_per_team: 12\n", "bad.txtpb:1:", "robots_per_team", "12 robots"},
      {"robots_per_team: 4\nfaults: \"yellow:3:motor5:open@2s\"\n", "bad.txtpb:2:", "faults[0]", "yellow 3 has 4 motors (motor1 … motor4)"},
      {"robots_per_team: 2\nblue { robots { wheel_angles_deg: [30, 150, 270] } }\nfaults: \"blue:0:motor4:locked@1s\"\n",
       "bad.txtpb:3:", "faults[0]", "blue 0 has 3 motors"},
      {"robots_per_team: 1\nblue {\n  robots { }\n  robots { }\n}\n", "bad.txtpb:4:", "blue.robots[1]", "2 robots listed"},
      {"physics { floor_friction: -0.1 }\n", "bad.txtpb:1:", "physics.floor_friction", "-0.1"},
      {"physics {\n  motor_timeout_ms: 0\n}\n", "bad.txtpb:2:", "physics.motor_timeout_ms", "0 must be 1"},
      {"field { division: \"c\" }\n", "bad.txtpb:1:", "field.division", "'c'"},
      {"agents: \"inproc\"\nclock { clock: \"realtime\" }\n", "bad.txtpb:1:", "agents", "lockstep only"},
      {"agents: \"inproc\"\ninproc_threads: 3\n", "bad.txtpb:2:", "inproc_threads", "3 is not 1 or 2"},
      {"inproc_threads: 2\n", "bad.txtpb:1:", "inproc_threads", "for in-process agents (agents is process)"},
      {"view {\n  listen: \"127.0.0.1:8090\"\n  frame_rate_hz: 100\n}\n", "bad.txtpb:3:", "view.frame_rate_hz", "1 … 60"},
      {"view { listen: \"localhost:8090\" }\n", "bad.txtpb:1:", "view.listen", "localhost"},
      {"view {\n  listen: \"127.0.0.1:0\"\n}\nssl { synchronous: \"127.0.0.1:0\" }\n", "bad.txtpb:2:", "view.listen",
       "would race it"},
  };
  for (const Case& c : cases) {
    const Result<LoadedConfig> loaded = parse_match_config(c.text, "bad.txtpb");
    ASSERT_TRUE(loaded.ok()) << c.text;
    const Result<MatchRunOptions> options = match_run_options(loaded.value());
    ASSERT_FALSE(options.ok()) << c.text;
    const std::string& message = options.error().message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
    EXPECT_EQ(message.rfind(c.where, 0), 0u) << message;
    EXPECT_THAT(message, HasSubstr(std::string(": ") + c.path + ": ")) << message;
    EXPECT_THAT(message, HasSubstr(c.value)) << message;
  }
}

// Every configuration in configs/, read as a user's file, and what it promises.
TEST(MatchConfig, EveryFileInConfigsIsPlayableAndIsWhatItSays) {
  const std::filesystem::path dir = std::filesystem::path(OMNI_SOURCE_DIR) / "configs";
  std::set<std::string> seen;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".txtpb") continue;
    const std::string name = entry.path().filename().string();
    Result<LoadedConfig> loaded = read_match_config(entry.path().string());
    ASSERT_TRUE(loaded.ok()) << loaded.error().message;
    Result<MatchRunOptions> options = match_run_options(loaded.value());
    ASSERT_TRUE(options.ok()) << options.error().message;
    seen.insert(name);
    const MatchRunOptions& o = options.value();
    auto wheels = [&](TeamColor team, int n) { return match_robot(o, team, n).layout.wheel_count(); };
    if (name == "default_robot.txtpb") {
      EXPECT_EQ(world_hash(o), world_hash(MatchRunOptions{})) << "the default match, written out";
    } else if (name == "paper_symmetric.txtpb") {
      EXPECT_EQ(match_robot(o, TeamColor::yellow, 3).layout.axis_angles_rad, degrees({30, 150, 210, 330}));
    } else if (name == "three_wheel.txtpb") {
      for (int n = 0; n < o.match.robots_per_team; ++n) EXPECT_EQ(wheels(TeamColor::blue, n), 3);
      EXPECT_EQ(wheels(TeamColor::yellow, 0), 4);
    } else if (name == "five_wheel.txtpb") {
      for (int n = 0; n < o.match.robots_per_team; ++n) EXPECT_EQ(wheels(TeamColor::blue, n), 5);
    } else if (name == "mixed_team.txtpb") {
      EXPECT_EQ(wheels(TeamColor::blue, 0), 3);
      EXPECT_EQ(wheels(TeamColor::blue, 1), 5);
      EXPECT_EQ(wheels(TeamColor::blue, 2), 4);
    } else if (name == "slippery_floor.txtpb") {
      EXPECT_EQ(o.floor_patches.size(), 2u);
      for (const field::RobotSpec& robot : o.blue_robots) EXPECT_EQ(robot.drive_friction, 0.5);
    } else if (name == "division_a_11v11.txtpb") {
      EXPECT_TRUE(o.division_a);
      EXPECT_EQ(o.match.robots_per_team, 11);
      EXPECT_EQ(match_field(o).length_m, field::FieldSpec::division_a().length_m);
    } else {
      ADD_FAILURE() << name << ": a configuration in configs/ that no test knows";
    }
  }
  EXPECT_EQ(seen.size(), 7u) << "configs/ holds the seven configurations the README lists";
}

TEST(MatchFlags, AFlagGivenOverridesOneFieldOfTheFileAndTheRestIsTheFiles) {
  const std::string path = (std::filesystem::temp_directory_path() / ("omniteam_flags_" + std::to_string(::getpid()) + ".txtpb")).string();
  {
    std::ofstream file(path);
    file << "robots_per_team: 3\nseed: 4\nfaults: \"blue:0:motor1:open@1s\"\nblue { robot { wheel_angles_deg: [30, 150, 270] } }\n";
  }
  omni::cli::App app;
  MatchFlags flags;
  flags.define(app, MatchFlags::Program::omniteam_match);
  std::vector<std::string> args = {"match_config_test", "--duration-s", "10", "--config", path, "--seed", "9", "--fault", "yellow:2:motor3:weak@2s"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  int exit_code = 0;
  ASSERT_TRUE(app.parse(static_cast<int>(argv.size()), argv.data(), "match_config_test", &exit_code));
  const Result<LoadedConfig> loaded = flags.configuration();
  std::filesystem::remove(path);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  const MatchRunOptions o = match_run_options(loaded.value()).value();
  EXPECT_EQ(o.match.seed, 9u) << "the flag";
  EXPECT_EQ(o.match.robots_per_team, 3) << "the file";
  EXPECT_EQ(match_robot(o, TeamColor::blue, 2).layout.wheel_count(), 3) << "the file";
  EXPECT_EQ(o.match.referee.half_s, 5.0) << "--duration-s is both halves";
  EXPECT_EQ(o.faults, std::vector<std::string>{"yellow:2:motor3:weak@2s"}) << "--fault replaces the file's faults";
  EXPECT_EQ(o.match.blue, "basic") << "neither: the default";
}

}  // namespace
}  // namespace omni::server
