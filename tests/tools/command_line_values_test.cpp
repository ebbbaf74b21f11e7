// Numbers from the command line (issue #10, defect 11): a bad one is one line naming the
// option (or the fault) and the value, exit status 1 — never a silent default, a wrapped
// value or CLI11's bare exit codes 104–109.

#include <sys/wait.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tools/child_process.hpp"
#include "tools/cli_checks.hpp"

namespace omni::tools {
namespace {

using ::testing::HasSubstr;

struct Outcome {
  int code = -1;
  std::string errors;
};

Outcome run(std::vector<std::string> argv) {
  ChildProcess child(std::move(argv), "values");
  Outcome outcome;
  outcome.code = child.wait(60.0);
  outcome.errors = child.errors();
  return outcome;
}

int lines(const std::string& text) {
  int count = 0;
  for (char c : text) count += c == '\n';
  return count;
}

struct Case {
  std::vector<std::string> arguments;
  std::string expected;  // in the one line of the error
};

// The parser itself (omni::cli::App, CLI11 compiled once), in process: what a program's
// options do when given, refused, asked for help or taken from the environment.
struct Parse {
  bool go_on = false;
  int code = -1;
  std::string errors;
  std::string output;
};

Parse parse(omni::cli::App& app, std::vector<std::string> words) {
  words.insert(words.begin(), "prog");
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  Parse p;
  p.code = 0;
  ::testing::internal::CaptureStderr();
  ::testing::internal::CaptureStdout();
  p.go_on = app.parse(static_cast<int>(argv.size()), argv.data(), "prog", &p.code);
  p.output = ::testing::internal::GetCapturedStdout();
  p.errors = ::testing::internal::GetCapturedStderr();
  return p;
}

TEST(CommandLine, ARangeAndASetTakeWhatIsInThemAndRefuseTheRestInOneLineNamingTheOption) {
  for (const auto& [robots, team, good] : std::vector<std::tuple<std::string, std::string, bool>>{
           {"11", "blue", true}, {"1", "yellow", true}, {"12", "blue", false}, {"0", "blue", false}, {"3", "green", false}}) {
    omni::cli::App app{"test"};
    int n = 0;
    std::string colour;
    app.add_option("--robots", n, "Robots")->check(omni::cli::range(1, 11));
    app.add_option("--team", colour, "Team")->check(omni::cli::is_member({"blue", "yellow"}));
    const Parse p = parse(app, {"--robots", robots, "--team", team});
    EXPECT_EQ(p.go_on, good) << robots << " " << team << ": " << p.errors;
    if (good) {
      EXPECT_EQ(n, std::stoi(robots));
      EXPECT_EQ(colour, team);
      EXPECT_EQ(app.count("--robots"), 1u);
    } else {
      EXPECT_EQ(p.code, 1);
      EXPECT_EQ(lines(p.errors), 1) << p.errors;
      const bool robots_bad = std::stoi(robots) < 1 || std::stoi(robots) > 11;
      EXPECT_THAT(p.errors, HasSubstr(robots_bad ? "--robots" : "--team")) << p.errors;
      EXPECT_THAT(p.errors, HasSubstr(robots_bad ? robots : team)) << p.errors;
    }
  }
}

TEST(CommandLine, HelpListsTheOptionsWithTheirDefaultsAndEndsTheProgramWithStatusZero) {
  omni::cli::App app{"a test program"};
  double period = 2.5;
  std::uint64_t seed = 1;
  app.add_option("--period-ms", period, "Control period")->check(tools::finite_number(1.0, 100.0))->capture_default_str();
  app.add_option("--seed", seed, "Seed")->check(tools::whole_u64());
  std::string hidden;
  app.add_option("--token", hidden)->group("");
  const Parse p = parse(app, {"--help"});
  EXPECT_FALSE(p.go_on);
  EXPECT_EQ(p.code, 0);
  EXPECT_THAT(p.output, HasSubstr("a test program"));
  EXPECT_THAT(p.output, HasSubstr("--period-ms"));
  EXPECT_THAT(p.output, HasSubstr("2.5")) << "the captured default";
  EXPECT_THAT(p.output, HasSubstr("a finite number in [1, 100]")) << "the check's description";
  EXPECT_THAT(p.output, HasSubstr("--seed"));
  EXPECT_THAT(p.output, ::testing::Not(HasSubstr("--token"))) << "group \"\" hides it";
}

TEST(CommandLine, ASubCommandRunsItsCallbackAfterTheParseAndAnOptionCanComeFromTheEnvironment) {
  omni::cli::App app{"test"};
  app.require_subcommand(1);
  omni::cli::App* run = app.add_subcommand("run", "Run it");
  app.add_subcommand("other", "Something else");
  std::vector<double> angles;
  run->add_option("--angles", angles, "Wheel angles")->delimiter(',');
  int robot = -1;
  run->add_option("--robot", robot, "Robot")->envname("OMNI_CLI_TEST_ROBOT")->required();
  bool quiet = false;
  run->add_flag("--quiet", quiet, "Quiet");
  int ran = 0;
  run->callback([&] { ran = robot; });
  EXPECT_EQ(app.subcommand_names(), (std::vector<std::string>{"run", "other"}));
  ::setenv("OMNI_CLI_TEST_ROBOT", "7", 1);
  const Parse p = parse(app, {"run", "--angles", "30,150,270", "--quiet"});
  ::unsetenv("OMNI_CLI_TEST_ROBOT");
  EXPECT_TRUE(p.go_on) << p.errors;
  EXPECT_EQ(ran, 7) << "the callback ran, with the environment's value";
  EXPECT_EQ(angles, (std::vector<double>{30, 150, 270}));
  EXPECT_TRUE(quiet);

  omni::cli::App missing{"test"};
  int r = -1;
  missing.add_option("--robot", r, "Robot")->required();
  const Parse q = parse(missing, {});
  EXPECT_FALSE(q.go_on);
  EXPECT_EQ(q.code, 1);
  EXPECT_THAT(q.errors, HasSubstr("--robot")) << q.errors;
}

TEST(CommandLineValues, EachBadValueIsOneLineNamingItAndExitStatusOne) {
  const std::vector<Case> cases = {
      {{"--fault", "yellow:4294967295:motor1:open@0.5s"}, "robot '4294967295' is not 0"},
      {{"--fault", "blue:1:motor1x:open@1s"}, "'motor1x' is not motorN"},
      {{"--fault", "blue:1:motor1:weak=abc@1s"}, "'abc' is not a torque scale"},
      {{"--fault", "blue:1:motor1:open=0.5@1s"}, "only weak takes a value"},
      {{"--fault", "blue:1:motor1:open@nans"}, "is not a time"},
      {{"--fault", "blue:1:motor1:open@infs"}, "is not a time"},
      {{"--seed", "-1"}, "--seed: '-1' is not a whole number"},
      {{"--seed", "18446744073709551616"}, "--seed: '18446744073709551616' is not a whole number"},
      {{"--duration-s", "nan"}, "--duration-s: 'nan' is not a finite number"},
      {{"--duration-s", "1e400"}, "--duration-s: '1e400' is not a finite number"},
      {{"--vision-noise-m", "nan"}, "--vision-noise-m: 'nan' is not a finite number"},
      {{"--control-period-ms", "1ms"}, "--control-period-ms: '1ms' is not a finite number"},
      {{"--robots-per-team", "40"}, "--robots-per-team"},
      {{"--no-such-option"}, "--no-such-option"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> argv = {OMNITEAM_BINARY, "match", "--agents", "inproc", "--quiet", "--duration-s", "2"};
    argv.insert(argv.end(), c.arguments.begin(), c.arguments.end());
    const Outcome outcome = run(argv);
    EXPECT_EQ(outcome.code, 1) << c.arguments[0] << ": " << outcome.errors;
    EXPECT_THAT(outcome.errors, HasSubstr(c.expected)) << c.arguments[0];
    EXPECT_EQ(lines(outcome.errors), 1) << outcome.errors;
  }
}

// A mistyped sub-command is named, with the ones there are; a missing one, or an unknown
// option, is CLI11's own line. Each exits 1 with one line.
TEST(CommandLineValues, AWordThatIsNoSubCommandIsNamedWithTheSubCommandsThereAre) {
  const Outcome typo = run({OMNITEAM_BINARY, "replya", "match.omlog"});
  EXPECT_EQ(typo.code, 1) << typo.errors;
  EXPECT_THAT(typo.errors, HasSubstr("'replya' is not a sub-command (config, layout, match, replay;"));
  EXPECT_EQ(lines(typo.errors), 1) << typo.errors;
  const Outcome none = run(std::vector<std::string>{OMNITEAM_BINARY});
  EXPECT_EQ(none.code, 1) << none.errors;
  EXPECT_THAT(none.errors, HasSubstr("subcommand is required"));
  EXPECT_EQ(lines(none.errors), 1) << none.errors;
  const Outcome option = run(std::vector<std::string>{OMNITEAM_BINARY, "--no-such-option"});
  EXPECT_EQ(option.code, 1) << option.errors;
  EXPECT_EQ(lines(option.errors), 1) << option.errors;
}

TEST(CommandLineValues, ReplayTimesAreFiniteAndWithinAnyLog) {
  for (const std::string at : {"1e300", "nan", "-1s", "5x"}) {
    const Outcome outcome = run({OMNITEAM_BINARY, "replay", "/nonexistent.omlog", "--at", at});
    EXPECT_EQ(outcome.code, 2) << at;
    EXPECT_THAT(outcome.errors, HasSubstr("--at: '" + at + "'")) << outcome.errors;
  }
}

}  // namespace
}  // namespace omni::tools
