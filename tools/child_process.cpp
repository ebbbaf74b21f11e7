#include "tools/child_process.hpp"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

extern char** environ;

namespace omni::tools {
namespace {

std::string safe_label(const std::string& name) {
  std::string label;
  for (char c : name) {
    const bool keep = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    label.push_back(keep ? c : '_');
  }
  return label.empty() ? "child" : label.substr(0, 64);
}

// A private directory for one child's output files: mode 0700, a fresh random name.
std::string make_private_directory() {
  const char* base = std::getenv("TMPDIR");
  std::string pattern = std::string(base != nullptr && *base == '/' ? base : "/tmp") + "/omniteam-XXXXXX";
  if (::mkdtemp(pattern.data()) == nullptr) return {};
  return pattern;
}

int open_private_file(const std::string& path) {
  return ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
}

// Everything written to `fd` so far, read from its start without moving the offset the
// child writes at.
std::string read_whole(int fd) {
  std::string content;
  if (fd < 0) return content;
  char buffer[4096];
  for (off_t offset = 0;;) {
    const ssize_t got = ::pread(fd, buffer, sizeof buffer, offset);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;
    content.append(buffer, static_cast<std::size_t>(got));
    offset += got;
  }
  return content;
}

// The inherited environment with `extra` (NAME=VALUE) added, replacing same-named entries.
std::vector<std::string> merged_environment(const std::vector<std::string>& extra) {
  std::vector<std::string> merged;
  for (char** entry = environ; entry != nullptr && *entry != nullptr; ++entry) {
    const std::string text = *entry;
    const std::string name = text.substr(0, text.find('='));
    bool replaced = false;
    for (const std::string& e : extra) replaced = replaced || e.substr(0, e.find('=')) == name;
    if (!replaced) merged.push_back(text);
  }
  merged.insert(merged.end(), extra.begin(), extra.end());
  return merged;
}

}  // namespace

ChildProcess::ChildProcess(std::vector<std::string> argv, const std::string& name, std::vector<std::string> environment,
                           Scheduling scheduling) {
  if (argv.empty()) {
    start_error_ = "no program to start";
    return;
  }
  const std::string directory = make_private_directory();
  if (directory.empty()) {
    start_error_ = std::string("cannot make a private temp directory: ") + std::strerror(errno);
    return;
  }
  const std::string label = safe_label(name);
  const std::string stdout_path = directory + "/" + label + ".out";
  const std::string stderr_path = directory + "/" + label + ".err";
  out_fd_ = open_private_file(stdout_path);
  const int out_error = errno;
  err_fd_ = open_private_file(stderr_path);
  const int err_error = errno;
  // The files live on only as descriptors (this one's and the child's): nothing is left in
  // the temp directory whatever ends the launcher, SIGKILL included.
  ::unlink(stdout_path.c_str());
  ::unlink(stderr_path.c_str());
  ::rmdir(directory.c_str());
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  int exec_pipe[2] = {-1, -1};
  if (out_fd_ < 0 || err_fd_ < 0 || null_fd < 0 || ::pipe2(exec_pipe, O_CLOEXEC) != 0) {
    const int error = out_fd_ < 0 ? out_error : err_fd_ < 0 ? err_error : errno;
    start_error_ = std::string("cannot create the output files in ") + directory + ": " + std::strerror(error);
    for (int fd : {null_fd, exec_pipe[0], exec_pipe[1]}) {
      if (fd >= 0) ::close(fd);
    }
    return;
  }
  const int out_fd = out_fd_;
  const int err_fd = err_fd_;

  // Everything the child needs is built before fork(): after it, in a threaded parent,
  // the child may only make async-signal-safe calls.
  std::vector<char*> args;
  for (std::string& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  std::vector<std::string> env_strings = merged_environment(environment);
  std::vector<char*> env;
  for (std::string& e : env_strings) env.push_back(e.data());
  env.push_back(nullptr);
  const pid_t parent = ::getpid();

  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    // Die with the launcher, whatever ends it (SIGKILL included); if it is already gone, stop now.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(127);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::dup2(null_fd, 0);
    ::dup2(out_fd, 1);
    ::dup2(err_fd, 2);
    if (scheduling != Scheduling::inherited) {
      sched_param parameters{};
      parameters.sched_priority = 0;
      const int policy = scheduling == Scheduling::batch ? SCHED_BATCH : SCHED_OTHER;
      if (::sched_setscheduler(0, policy, &parameters) != 0) {  // 0: this child itself
        const int error = -errno;  // negative: the scheduling failed, not exec
        ssize_t ignored = ::write(exec_pipe[1], &error, sizeof error);
        (void)ignored;
        ::_exit(127);
      }
    }
    ::execve(args[0], args.data(), env.data());
    const int error = errno;
    ssize_t ignored = ::write(exec_pipe[1], &error, sizeof error);
    (void)ignored;
    ::_exit(127);
  }
  const int fork_error = errno;
  ::close(exec_pipe[1]);
  ::close(null_fd);
  if (pid < 0) {
    ::close(exec_pipe[0]);
    start_error_ = std::string("fork: ") + std::strerror(fork_error);
    return;
  }
  ::setpgid(pid, pid);  // also from the parent: no window in which the group does not exist yet
  // The pipe closes on a successful exec (close-on-exec) or carries exec's errno.
  int exec_error = 0;
  ssize_t got = 0;
  do {
    got = ::read(exec_pipe[0], &exec_error, sizeof exec_error);
  } while (got < 0 && errno == EINTR);
  ::close(exec_pipe[0]);
  if (got == static_cast<ssize_t>(sizeof exec_error)) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    start_error_ = exec_error < 0 ? "cannot set the scheduling policy of " + argv[0] + ": " + std::strerror(-exec_error)
                                  : "cannot run " + argv[0] + ": " + std::strerror(exec_error);
    return;
  }
  pid_ = pid;
}

ChildProcess::~ChildProcess() {
  if (started() && !exited_) kill_and_reap();
  for (int fd : {out_fd_, err_fd_}) {
    if (fd >= 0) ::close(fd);
  }
}

void ChildProcess::signal(int number) const {
  if (started() && !exited_) ::kill(pid_, number);
}

void ChildProcess::kill_and_reap() {
  // The child leads its own group (pgid == pid_) until it is reaped, so −pid_ names only
  // the child and what it started. pid_ > 1 is checked by the callers (started()).
  ::kill(-pid_, SIGKILL);
  ::kill(pid_, SIGKILL);
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  exited_ = true;
  exit_code_ = -1;
}

bool ChildProcess::poll(int* exit_code) {
  if (!started()) {
    if (exit_code != nullptr) *exit_code = -1;
    return true;
  }
  if (!exited_) {
    int status = 0;
    rusage usage{};
    if (::wait4(pid_, &status, WNOHANG, &usage) == pid_) {
      peak_rss_kib_ = usage.ru_maxrss;
      exited_ = true;
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
  }
  if (exited_ && exit_code != nullptr) *exit_code = exit_code_;
  return exited_;
}

int ChildProcess::wait(double timeout_s) {
  if (!started()) return -1;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int code = -1;
  for (;;) {
    if (poll(&code)) return code;
    if (std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill_and_reap();
  return -1;
}

std::string ChildProcess::output() const { return read_whole(out_fd_); }
std::string ChildProcess::errors() const {
  if (!start_error_.empty()) return start_error_ + "\n";
  return read_whole(err_fd_);
}

bool ChildProcess::wait_for_output(const std::string& text, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    if (output().find(text) != std::string::npos) return true;
    if (poll(nullptr) || std::chrono::steady_clock::now() >= deadline) {
      return output().find(text) != std::string::npos;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace omni::tools
