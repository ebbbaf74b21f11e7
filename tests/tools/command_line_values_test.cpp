// Numbers from the command line (issue #10, defect 11): a bad one is one line naming the
// option (or the fault) and the value, exit status 1 — never a silent default, a wrapped
// value or CLI11's bare exit codes 104–109.

#include <sys/wait.h>

#include <cstdio>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tools/child_process.hpp"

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
