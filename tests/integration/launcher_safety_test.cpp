// omniteam match as a launcher, tried as an attacker and a careless user would (issue #10):
// the match token is on no command line, the children die with the launcher whatever
// ends it, and an agent the server refuses makes the match fail with the reason.

#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tools/child_process.hpp"

namespace omni {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using tools::ChildProcess;

std::string read_file(const std::string& path) {
  std::ifstream file(path);
  std::stringstream content;
  content << file.rdbuf();
  return content.str();
}

// Pids whose parent is `parent`, from /proc.
std::vector<pid_t> children_of(pid_t parent) {
  std::vector<pid_t> children;
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string stat = read_file(entry.path().string() + "/stat");
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 2));
    char state = 0;
    pid_t ppid = 0;
    rest >> state >> ppid;
    if (ppid == parent && state != 'Z') children.push_back(static_cast<pid_t>(std::stoi(name)));
  }
  return children;
}

bool reaped_within(pid_t pid, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, nullptr, WNOHANG) == pid) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

// Whether `pid` holds a descriptor of omniteam match's configuration (its memory file).
bool holds_match_config(pid_t pid) {
  std::error_code error;
  for (const auto& fd : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd", error)) {
    const std::filesystem::path target = std::filesystem::read_symlink(fd.path(), error);
    if (!error && target.string().find("memfd:omniteam-match-config") != std::string::npos) return true;
  }
  return false;
}

TEST(LauncherSafety, MatchTokenIsOnNoCommandLineAndTheChildrenDieWhenTheLauncherIsKilled) {
  // Its own temp directory, to see that a killed launcher leaves nothing in it.
  const std::filesystem::path temp = std::filesystem::temp_directory_path() / ("omniteam_safety_tmp_" + std::to_string(::getpid()));
  std::filesystem::remove_all(temp);
  ASSERT_TRUE(std::filesystem::create_directories(temp));
  ChildProcess match({OMNITEAM, "match", "--robots-per-team", "2", "--duration-s", "600", "--quiet"}, "safety_match",
                     {"TMPDIR=" + temp.string()});
  ASSERT_TRUE(match.started()) << match.start_error();
  // The server and 4 agents, each with its command line read while it runs.
  std::vector<pid_t> children;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  auto started_binaries = [&] {
    // Children that have exec'd their binary (between fork and exec they are still omniteam).
    std::size_t count = 0;
    for (pid_t child : children) {
      const std::string line = read_file("/proc/" + std::to_string(child) + "/cmdline");
      count += line.rfind(OMNITEAM_SERVER, 0) == 0 || line.rfind(OMNITEAM_AGENT, 0) == 0;
    }
    return count;
  };
  while ((children.size() < 5 || started_binaries() < 5) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    children = children_of(match.pid());
  }
  ASSERT_EQ(children.size(), 5u) << match.errors();
  std::string token;
  std::vector<std::string> command_lines;
  for (pid_t child : children) {
    command_lines.push_back(read_file("/proc/" + std::to_string(child) + "/cmdline"));
    std::string environment = read_file("/proc/" + std::to_string(child) + "/environ");
    std::replace(environment.begin(), environment.end(), '\0', '\n');
    const auto at = environment.find("OMNITEAM_TOKEN=");
    ASSERT_NE(at, std::string::npos) << "every child gets the token in its environment";
    const std::string value = environment.substr(at + 15, environment.find('\n', at) - at - 15);
    if (token.empty()) token = value;
    EXPECT_EQ(value, token);
  }
  ASSERT_GE(token.size(), 32u) << "a 128-bit random token";
  for (const std::string& line : command_lines) {
    EXPECT_THAT(line, Not(HasSubstr(token)));
    EXPECT_THAT(line, Not(HasSubstr("--token")));
  }

  // The configuration reached the server alone, as a descriptor: no agent holds it.
  int holders = 0;
  for (pid_t child : children) {
    const bool server = read_file("/proc/" + std::to_string(child) + "/cmdline").rfind(OMNITEAM_SERVER, 0) == 0;
    const bool holds = holds_match_config(child);
    EXPECT_EQ(holds, server) << "pid " << child << (server ? " (the server)" : " (an agent)");
    holders += holds;
  }
  EXPECT_EQ(holders, 1);

  // SIGKILL the launcher: it can do nothing about it, so its children must end by themselves.
  ASSERT_EQ(::prctl(PR_SET_CHILD_SUBREAPER, 1), 0);  // orphans come to this process, to be reaped here
  match.signal(SIGKILL);
  EXPECT_EQ(match.wait(5.0), 128 + SIGKILL);
  for (pid_t child : children) {
    const bool ended = reaped_within(child, 3.0);
    EXPECT_TRUE(ended) << "pid " << child << " outlived omniteam match";
    if (!ended) {
      ::kill(child, SIGKILL);
      reaped_within(child, 1.0);
    }
  }
  ::prctl(PR_SET_CHILD_SUBREAPER, 0);
  // … and nothing of the match is left in the temp directory.
  std::vector<std::string> left;
  for (const auto& entry : std::filesystem::directory_iterator(temp)) left.push_back(entry.path().filename().string());
  EXPECT_TRUE(left.empty()) << "left behind: " << (left.empty() ? "" : left.front());
  std::filesystem::remove_all(temp);
}

TEST(LauncherSafety, AnAgentRefusedAtRegistrationMakesTheMatchFailWithTheReason) {
  // Firmware that presents the wrong token: the server refuses it, and the match cannot be
  // the one asked for.
  const std::filesystem::path directory = std::filesystem::temp_directory_path() / ("omniteam_refused_" + std::to_string(::getpid()));
  std::filesystem::create_directories(directory);
  const std::filesystem::path wrapper = directory / "wrong_token_agent.sh";
  {
    std::ofstream script(wrapper);
    script << "#!/bin/sh\nOMNITEAM_TOKEN=not-the-token exec " << OMNITEAM_AGENT << " \"$@\"\n";
  }
  std::filesystem::permissions(wrapper, std::filesystem::perms::owner_all);
  ChildProcess match({OMNITEAM, "match", "--robots-per-team", "1", "--duration-s", "20", "--quiet", "--agent-binary",
                      wrapper.string()},
                     "refused_match");
  EXPECT_EQ(match.wait(60.0), 1) << match.errors();
  EXPECT_THAT(match.errors(), HasSubstr("refused the agent of"));
  EXPECT_THAT(match.errors(), HasSubstr("wrong match token"));
  std::filesystem::remove_all(directory);
}

// Issue #16: omniteam match runs its agents under SCHED_BATCH unless told otherwise (a woken
// agent does not preempt the server mid-tick). Each agent here writes the policy the kernel
// reports for it (the 41st field of /proc/PID/stat; 3 is SCHED_BATCH, 0 SCHED_OTHER), then
// becomes omniteam-agent.
TEST(LauncherSafety, AgentsRunUnderTheSchedulingPolicyTheMatchNames) {
  const std::filesystem::path directory = std::filesystem::temp_directory_path() / ("omniteam_sched_" + std::to_string(::getpid()));
  std::filesystem::create_directories(directory);
  for (const char* policy : {"", "normal", "batch"}) {
    const std::filesystem::path record = directory / (std::string("policy_") + (*policy ? policy : "default"));
    const std::filesystem::path wrapper = directory / (std::string("agent_") + (*policy ? policy : "default") + ".sh");
    {
      std::ofstream script(wrapper);
      script << "#!/bin/sh\ncut -d' ' -f41 /proc/$$/stat >> " << record.string() << "\nexec " << OMNITEAM_AGENT << " \"$@\"\n";
    }
    std::filesystem::permissions(wrapper, std::filesystem::perms::owner_all);
    std::vector<std::string> argv = {OMNITEAM, "match", "--robots-per-team", "1", "--duration-s", "1", "--quiet",
                                     "--agent-binary", wrapper.string()};
    if (*policy) {
      argv.push_back("--agent-scheduling");
      argv.push_back(policy);
    }
    ChildProcess match(argv, std::string("sched_match_") + (*policy ? policy : "default"));
    ASSERT_EQ(match.wait(60.0), 0) << match.errors();
    std::ifstream in(record);
    std::vector<int> seen;
    for (int value = 0; in >> value;) seen.push_back(value);
    const int expected = std::string(policy) == "normal" ? SCHED_OTHER : SCHED_BATCH;
    EXPECT_EQ(seen, (std::vector<int>{expected, expected})) << "--agent-scheduling " << (*policy ? policy : "(default)");
  }
  std::filesystem::remove_all(directory);
}

}  // namespace
}  // namespace omni

namespace omni {
namespace {

// Issue #12: a crashed agent and a killed server are explained, not "ended with 137: ".
TEST(LauncherSafety, ACrashedAgentAndAKilledServerAreExplained) {
  const std::filesystem::path directory = std::filesystem::temp_directory_path() / ("omniteam_crash_" + std::to_string(::getpid()));
  std::filesystem::create_directories(directory);
  const std::filesystem::path wrapper = directory / "agent.sh";
  {
    std::ofstream script(wrapper);
    // Blue 1's firmware dies of a SIGKILL a second into the match; the others run on.
    script << "#!/bin/sh\n" << OMNITEAM_AGENT << " \"$@\" &\nagent=$!\n"
           << "case \"$*\" in *\"--team blue --robot 1\"*) sleep 1; kill -9 $agent; kill -9 $$ ;; esac\n"
           << "wait $agent\n";
  }
  std::filesystem::permissions(wrapper, std::filesystem::perms::owner_all);
  ChildProcess match({OMNITEAM, "match", "--robots-per-team", "2", "--duration-s", "40", "--quiet", "--agent-binary",
                      wrapper.string()},
                     "crashed_agent_match");
  EXPECT_EQ(match.wait(60.0), 0) << "the match plays on without blue 1: " << match.errors();
  EXPECT_THAT(match.errors(), HasSubstr("omniteam match: the agent of blue 1 was killed by signal 9 (Killed)"));
  EXPECT_THAT(match.output(), HasSubstr("unresponsive"));

  ChildProcess doomed({OMNITEAM, "match", "--robots-per-team", "1", "--duration-s", "100000", "--quiet", "--agents", "inproc"},
                      "killed_server_match");
  ASSERT_TRUE(doomed.started());
  // The server is omniteam match's first child; once it plays, it is killed.
  pid_t server = 0;
  for (int i = 0; i < 200 && server == 0; ++i) {
    std::ifstream children("/proc/" + std::to_string(doomed.pid()) + "/task/" + std::to_string(doomed.pid()) + "/children");
    children >> server;
    if (server == 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_GT(server, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ::kill(server, SIGKILL);
  EXPECT_EQ(doomed.wait(30.0), 128 + SIGKILL);
  EXPECT_THAT(doomed.errors(), HasSubstr("omniteam match: the server was killed by signal 9 (Killed)"));
  std::filesystem::remove_all(directory);
}

}  // namespace
}  // namespace omni
