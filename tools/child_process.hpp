#pragma once
// A child process for launchers, benchmarks and tests: start a real binary with its output
// in private files, wait with a timeout, signal it, and always reap it.
//
// Safety rules it keeps (issue #10):
// - It signals only the child it started, by pid (> 1) or by the child's own process group
//   (the child leads one), never 0 or −1, and never a child that did not start or was reaped.
// - Children die with their launcher: each gets a parent-death signal (SIGTERM, so a
//   server still closes its log), and it leads its own process group, so the launcher
//   ends it and anything it started.
// - Secrets travel in the environment (`environment`), never on the command line, which
//   every local user can read in /proc/PID/cmdline.
// - Output goes to files in a private directory (mode 0700, made with mkdtemp), opened with
//   O_CREAT|O_EXCL|O_NOFOLLOW and mode 0600, so a planted symlink cannot redirect them; the
//   files and the directory are unlinked at once and live on as descriptors only, so
//   nothing is left behind in the temp directory, whatever ends the launcher.

#include <sys/types.h>

#include <string>
#include <vector>

namespace omni::tools {

/// How the kernel schedules a child: as the launcher is scheduled (`inherited`), SCHED_OTHER
/// (`normal`), or SCHED_BATCH (`batch`; no privilege needed): a batch child counts as
/// CPU-bound, and when it wakes it does not preempt the task running on its core — a
/// server handing out a tick finishes its sends before the agents it woke run.
enum class Scheduling { inherited, normal, batch };

class ChildProcess {
 public:
  /// Starts argv[0] (a path; no PATH search) with stdin from /dev/null and stdout/stderr
  /// in files. `name` labels those files (letters, digits, '_' and '-' are kept).
  /// `environment` holds NAME=VALUE entries added to (or replacing) the inherited ones.
  /// The child runs under `scheduling` from before its first instruction.
  /// If it cannot start, started() is false and start_error() says why.
  ChildProcess(std::vector<std::string> argv, const std::string& name, std::vector<std::string> environment = {},
               Scheduling scheduling = Scheduling::inherited);
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  /// Kills (SIGKILL, the child's group) and reaps a child still running; closes the output.
  ~ChildProcess();

  bool started() const { return pid_ > 1; }
  /// Why the child did not start ("" if it did).
  const std::string& start_error() const { return start_error_; }
  /// The child's pid, or −1 if it never started.
  pid_t pid() const { return pid_; }
  /// Sends `number` to the child if it started and has not been reaped; otherwise nothing.
  void signal(int number) const;

  /// Without waiting: true (and *exit_code set) if the child has ended. A child that never
  /// started counts as ended with exit code −1.
  bool poll(int* exit_code);

  /// Waits up to timeout_s; returns the exit code, 128 + signal if a signal ended it, or −1
  /// if it was still running (it is then killed and reaped) or never started.
  int wait(double timeout_s);

  /// Peak resident memory of the child [KiB] (ru_maxrss), known once it has been reaped; 0 before.
  long peak_rss_kib() const { return peak_rss_kib_; }

  std::string output() const;
  std::string errors() const;

  /// Waits until stdout contains `text` (up to timeout_s, or until the child ends); true if it did.
  bool wait_for_output(const std::string& text, double timeout_s);

 private:
  void kill_and_reap();

  pid_t pid_ = -1;
  bool exited_ = false;
  int exit_code_ = -1;
  long peak_rss_kib_ = 0;
  std::string start_error_;
  int out_fd_ = -1;  // the child's stdout and stderr, already unlinked
  int err_fd_ = -1;
};

}  // namespace omni::tools
