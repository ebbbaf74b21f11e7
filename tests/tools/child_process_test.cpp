// ChildProcess, the launcher helper every omniteam launcher and integration test uses:
// it signals only what it started, keeps secrets off command lines, writes its output
// files privately, and its children die with it (issue #10, defects 1, 4 and 12).

#include "tools/child_process.hpp"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace omni::tools {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// A process of our own that must survive whatever the code under test does.
class Sentinel {
 public:
  Sentinel() {
    pid_ = ::fork();
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      for (;;) ::pause();
    }
  }
  ~Sentinel() {
    if (pid_ > 1) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  /// Still running (not ended, not a zombie).
  bool alive() const {
    int status = 0;
    return pid_ > 1 && ::waitpid(pid_, &status, WNOHANG) == 0;
  }

 private:
  pid_t pid_ = -1;
};

std::string read_file(const std::string& path) {
  std::ifstream file(path);
  std::stringstream content;
  content << file.rdbuf();
  return content.str();
}

// Waits (bounded) for `pid`, a child of this process, to end; true if it did.
bool reaped_within(pid_t pid, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

TEST(ChildProcess, NeverStartedChildIsNeverSignalledAndOtherProcessesSurvive) {
  Sentinel sentinel;
  ASSERT_TRUE(sentinel.alive());
  {
    ChildProcess missing({"/nonexistent/omniteam-binary", "--flag"}, "missing");
    EXPECT_FALSE(missing.started());
    EXPECT_EQ(missing.pid(), -1);
    EXPECT_THAT(missing.start_error(), HasSubstr("/nonexistent/omniteam-binary"));
    EXPECT_THAT(missing.errors(), HasSubstr("No such file"));
    missing.signal(SIGKILL);
    EXPECT_EQ(missing.wait(0.05), -1);
    int code = 0;
    EXPECT_TRUE(missing.poll(&code));
    EXPECT_EQ(code, -1);
  }  // the destructor too
  ChildProcess empty({}, "empty");
  EXPECT_FALSE(empty.started());
  EXPECT_EQ(empty.wait(0.05), -1);
  EXPECT_TRUE(sentinel.alive());
}

TEST(ChildProcess, WaitKillsOnlyItsOwnChildAfterTheTimeout) {
  Sentinel sentinel;
  ChildProcess sleeper({"/bin/sleep", "30"}, "sleeper");
  ASSERT_TRUE(sleeper.started()) << sleeper.start_error();
  EXPECT_EQ(sleeper.wait(0.1), -1);  // still running: killed and reaped
  EXPECT_EQ(::kill(sleeper.pid(), 0), -1);
  EXPECT_TRUE(sentinel.alive());
  sleeper.signal(SIGKILL);  // reaped: nothing is signalled any more
  EXPECT_TRUE(sentinel.alive());
}

TEST(ChildProcess, ReportsExitCodesAndSignals) {
  ChildProcess ok({"/bin/sh", "-c", "echo out; echo err >&2; exit 3"}, "codes");
  EXPECT_EQ(ok.wait(10.0), 3);
  EXPECT_EQ(ok.output(), "out\n");
  EXPECT_EQ(ok.errors(), "err\n");
  ChildProcess killed({"/bin/sleep", "30"}, "killed");
  killed.signal(SIGTERM);
  EXPECT_EQ(killed.wait(10.0), 128 + SIGTERM);
}

// The scheduling policy the kernel reports for a process: the 41st field of
// /proc/PID/stat (after the command name, which is in parentheses and may hold spaces).
int scheduling_policy(pid_t pid) {
  const std::string stat = read_file("/proc/" + std::to_string(pid) + "/stat");
  const auto name_end = stat.rfind(')');
  if (name_end == std::string::npos) return -1;
  std::istringstream fields(stat.substr(name_end + 1));
  std::string field;
  for (int k = 3; fields >> field; ++k) {
    if (k == 41) return std::stoi(field);
  }
  return -1;
}

TEST(ChildProcess, AChildRunsUnderTheSchedulingPolicyItWasStartedWith) {
  ChildProcess batch({"/bin/sleep", "30"}, "batch", {}, Scheduling::batch);
  ChildProcess normal({"/bin/sleep", "30"}, "normal", {}, Scheduling::normal);
  ChildProcess inherited({"/bin/sleep", "30"}, "inherited");
  ASSERT_TRUE(batch.started()) << batch.start_error();
  ASSERT_TRUE(normal.started()) << normal.start_error();
  ASSERT_TRUE(inherited.started()) << inherited.start_error();
  EXPECT_EQ(scheduling_policy(batch.pid()), SCHED_BATCH);
  EXPECT_EQ(scheduling_policy(normal.pid()), SCHED_OTHER);
  EXPECT_EQ(scheduling_policy(inherited.pid()), ::sched_getscheduler(0));
}

TEST(ChildProcess, SecretsTravelInTheEnvironmentNotOnTheCommandLine) {
  ChildProcess child({"/bin/sh", "-c", "echo \"token=$OMNITEAM_TOKEN\"; sleep 30"}, "secret",
                     {"OMNITEAM_TOKEN=s3cret-4711"});
  ASSERT_TRUE(child.wait_for_output("token=", 10.0));
  EXPECT_EQ(child.output(), "token=s3cret-4711\n");
  const std::string cmdline = read_file("/proc/" + std::to_string(child.pid()) + "/cmdline");
  EXPECT_FALSE(cmdline.empty());
  EXPECT_THAT(cmdline, Not(HasSubstr("s3cret")));
}

TEST(ChildProcess, OutputFilesArePrivateAndAPlantedSymlinkIsNotFollowed) {
  // The old launcher wrote /tmp/omniteam_<pid>_<name>.out with O_TRUNC: a symlink planted
  // there overwrote its target. Plant one and check the victim is untouched.
  const std::filesystem::path victim = std::filesystem::temp_directory_path() / ("omniteam_victim_" + std::to_string(::getpid()));
  { std::ofstream(victim) << "precious\n"; }
  const std::string planted = "/tmp/omniteam_" + std::to_string(::getpid()) + "_planted.out";
  std::filesystem::remove(planted);
  std::filesystem::create_symlink(victim, planted);
  {
    ChildProcess child({"/bin/sh", "-c", "echo hello; sleep 30"}, "planted");
    ASSERT_TRUE(child.wait_for_output("hello", 10.0));
    // Find the child's stdout through /proc: a private file that no longer has a name.
    const std::string fd_link = "/proc/" + std::to_string(child.pid()) + "/fd/1";
    const std::string out = std::filesystem::read_symlink(fd_link).string();
    EXPECT_THAT(out, HasSubstr("/omniteam-"));
    EXPECT_THAT(out, HasSubstr("(deleted)"));
    EXPECT_THAT(out, Not(HasSubstr(planted)));
    struct stat file_info {};
    ASSERT_EQ(::stat(fd_link.c_str(), &file_info), 0);  // follows the descriptor, name or not
    EXPECT_EQ(file_info.st_mode & 0777, 0600u);
  }
  EXPECT_EQ(read_file(victim), "precious\n");
  std::filesystem::remove(planted);
  std::filesystem::remove(victim);
}

// A temp directory of the test's own, made the launcher's TMPDIR for the test's duration.
class PrivateTmpdir {
 public:
  PrivateTmpdir() {
    std::string pattern = std::filesystem::temp_directory_path().string() + "/child_process_test-XXXXXX";
    path_ = ::mkdtemp(pattern.data()) != nullptr ? pattern : std::string();
    const char* old = std::getenv("TMPDIR");
    had_old_ = old != nullptr;
    if (had_old_) old_ = old;
    ::setenv("TMPDIR", path_.c_str(), 1);
  }
  ~PrivateTmpdir() {
    if (had_old_) {
      ::setenv("TMPDIR", old_.c_str(), 1);
    } else {
      ::unsetenv("TMPDIR");
    }
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  const std::string& path() const { return path_; }
  bool empty() const { return std::filesystem::is_empty(path_); }

 private:
  std::string path_;
  std::string old_;
  bool had_old_ = false;
};

TEST(ChildProcess, OutputStaysReadableWithNothingLeftInTheTempDirectory) {
  PrivateTmpdir tmp;
  ASSERT_FALSE(tmp.path().empty());
  ChildProcess child({"/bin/sh", "-c", "echo oops >&2; echo first; sleep 30"}, "unnamed");
  ASSERT_TRUE(child.started()) << child.start_error();
  ASSERT_TRUE(child.wait_for_output("first", 10.0));
  EXPECT_TRUE(tmp.empty()) << "the running child's output files have names in " << tmp.path();
  EXPECT_EQ(child.output(), "first\n");
  EXPECT_EQ(child.output(), "first\n");  // reading does not consume
  EXPECT_EQ(child.errors(), "oops\n");
  EXPECT_EQ(child.wait(0.05), -1);
  EXPECT_EQ(child.output(), "first\n");  // still there after the child is gone
}

TEST(ChildProcess, ChildrenDieWithTheirLauncherWhateverEndsIt) {
  PrivateTmpdir tmp;
  // This process adopts orphans, so the grandchild can be waited for here.
  ASSERT_EQ(::prctl(PR_SET_CHILD_SUBREAPER, 1), 0);
  for (int signal_number : {SIGKILL, SIGHUP}) {
    int pipe_fds[2];
    ASSERT_EQ(::pipe(pipe_fds), 0);
    const pid_t launcher = ::fork();
    if (launcher == 0) {
      // A launcher: starts a long child, says its pid, waits to be ended.
      ::close(pipe_fds[0]);
      ChildProcess child({"/bin/sleep", "30"}, "orphan");
      const pid_t pid = child.pid();
      if (::write(pipe_fds[1], &pid, sizeof pid) != static_cast<ssize_t>(sizeof pid)) ::_exit(1);
      for (;;) ::pause();
    }
    ::close(pipe_fds[1]);
    pid_t grandchild = -1;
    ASSERT_EQ(::read(pipe_fds[0], &grandchild, sizeof grandchild), static_cast<ssize_t>(sizeof grandchild));
    ::close(pipe_fds[0]);
    ASSERT_GT(grandchild, 1);
    ::kill(launcher, signal_number);
    ASSERT_TRUE(reaped_within(launcher, 5.0));
    const bool ended = reaped_within(grandchild, 2.0);
    EXPECT_TRUE(ended) << "the child outlived its launcher (signal " << signal_number << ")";
    EXPECT_TRUE(tmp.empty()) << "the killed launcher left files in " << tmp.path();
    if (!ended) {  // never leave it behind
      ::kill(grandchild, SIGKILL);
      reaped_within(grandchild, 1.0);
    }
  }
  ::prctl(PR_SET_CHILD_SUBREAPER, 0);
}

}  // namespace
}  // namespace omni::tools
