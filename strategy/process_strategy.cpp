#include "strategy/process_strategy.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "strategy/detail/wire.hpp"

extern char** environ;

namespace omni::strategy {
namespace {

using Clock = std::chrono::steady_clock;

std::string default_host_binary() {
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::string() : (exe.parent_path() / "omniteam-strategy-host").string();
}

std::string describe_status(int status) {
  if (WIFSIGNALED(status)) {
    const int number = WTERMSIG(status);
    return "killed by signal " + std::to_string(number) + " (" + strsignal(number) + ")";
  }
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  return "ended";
}

class ProcessStrategy final : public Strategy {
 public:
  ProcessStrategy(pid_t pid, int fd, std::string plugin, double tick_deadline_s)
      : pid_(pid), fd_(fd), plugin_(std::move(plugin)), tick_deadline_s_(tick_deadline_s) {}
  ~ProcessStrategy() override {
    if (fd_ >= 0) ::close(fd_);  // the host sees the end of its input and exits
    if (pid_ > 1) {
      for (int i = 0; i < 100 && ::waitpid(pid_, nullptr, WNOHANG) == 0; ++i) ::usleep(2000);
      if (::waitpid(pid_, nullptr, WNOHANG) == 0) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, nullptr, 0);
      }
    }
  }
  ProcessStrategy(const ProcessStrategy&) = delete;
  ProcessStrategy& operator=(const ProcessStrategy&) = delete;

  /// Waits for the host's first word: loaded, or why not.
  Status await_loaded(double deadline_s) {
    wire::Kind kind{};
    std::string payload;
    if (!receive(deadline_s, &kind, &payload)) return Error{gone_};
    if (kind == wire::Kind::error) return Error{payload};
    if (kind != wire::Kind::ready) return Error{"strategy library '" + plugin_ + "': its host process answered nonsense"};
    return Status::success();
  }

  void configure(const TeamInfo& info) override {
    wire::encode_team_info(info, &payload_);
    request(wire::Kind::configure);
    wire::Kind kind{};
    if (!receive(tick_deadline_s_ * 20, &kind, &reply_)) throw std::runtime_error(gone_);
    if (kind == wire::Kind::error) throw std::runtime_error(reply_);
    if (kind != wire::Kind::ready) throw std::runtime_error(fail("answered configure with nonsense"));
  }

  void tick(const WorldSnapshot& snapshot, std::span<Command> commands) override {
    // Once gone, the team stands still (commands arrive as stops); the failure was
    // reported once, when it happened.
    if (!gone_.empty()) return;
    wire::encode_snapshot(snapshot, &payload_);
    request(wire::Kind::tick);
    wire::Kind kind{};
    if (!receive(tick_deadline_s_, &kind, &reply_)) throw std::runtime_error(gone_);
    if (kind == wire::Kind::exception) throw std::runtime_error(reply_);
    if (kind != wire::Kind::commands || !wire::decode_commands(reply_, commands)) {
      throw std::runtime_error(fail("answered a tick with something that is not one command per robot"));
    }
  }

 private:
  // Ends the host (if still running) and remembers why; returns the reason. `exiting`: its
  // end of the socket closed, so it is on its way out; its status is waited for briefly
  // (descriptors close before a dying process can be reaped, a large one takes a while).
  std::string fail(const std::string& why, bool exiting = false) {
    if (gone_.empty()) {
      std::string how;
      if (pid_ > 1) {
        int status = 0;
        pid_t reaped = ::waitpid(pid_, &status, WNOHANG);
        for (int i = 0; exiting && reaped == 0 && i < 250; ++i) {
          ::usleep(2000);
          reaped = ::waitpid(pid_, &status, WNOHANG);
        }
        if (reaped == pid_) {
          how = describe_status(status);
        } else {
          ::kill(pid_, SIGKILL);
          ::waitpid(pid_, &status, 0);
          how = "stopped";
        }
        pid_ = -1;
      }
      gone_ = "strategy library '" + plugin_ + "': its process " + why + (how.empty() ? "" : " (" + how + ")") +
              "; the team stays stopped";
    }
    return gone_;
  }

  void request(wire::Kind kind) {
    if (!gone_.empty()) throw std::runtime_error(gone_);
    frame_.clear();
    wire::append_frame(kind, payload_, &frame_);
    std::size_t sent = 0;
    while (sent < frame_.size()) {
      const ssize_t n = ::send(fd_, frame_.data() + sent, frame_.size() - sent, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw std::runtime_error(fail("cannot be reached", /*exiting=*/true));
      sent += static_cast<std::size_t>(n);
    }
  }

  // Reads exactly `size` bytes before `deadline`.
  bool read_exactly(char* out, std::size_t size, Clock::time_point deadline) {
    std::size_t got = 0;
    while (got < size) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) {
        fail("did not answer within " + std::to_string(static_cast<int>(tick_deadline_s_ * 1000)) + " ms");
        return false;
      }
      pollfd descriptor{fd_, POLLIN, 0};
      const int ready = ::poll(&descriptor, 1, static_cast<int>(left));
      if (ready < 0 && errno == EINTR) continue;
      if (ready <= 0) continue;
      const ssize_t n = ::recv(fd_, out + got, size - got, 0);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        fail("ended", /*exiting=*/true);
        return false;
      }
      got += static_cast<std::size_t>(n);
    }
    return true;
  }

  bool receive(double deadline_s, wire::Kind* kind, std::string* payload) {
    if (!gone_.empty()) return false;
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(deadline_s));
    char head[5];
    if (!read_exactly(head, sizeof head, deadline)) return false;
    std::uint32_t size = 0;
    std::memcpy(&size, head + 1, sizeof size);
    if (size > wire::kMaxFrameBytes) {
      fail("sent a frame of " + std::to_string(size) + " bytes");
      return false;
    }
    payload->resize(size);
    if (size > 0 && !read_exactly(payload->data(), size, deadline)) return false;
    *kind = static_cast<wire::Kind>(head[0]);
    return true;
  }

  pid_t pid_;
  int fd_;
  std::string plugin_;
  double tick_deadline_s_;
  std::string gone_;  // why the process is no more ("" while it serves)
  std::string payload_, frame_, reply_;
};

}  // namespace

Result<std::unique_ptr<Strategy>> start_plugin_process(const std::string& plugin_path, const ProcessStrategyOptions& options) {
  const std::string host = options.host_binary.empty() ? default_host_binary() : options.host_binary;
  if (host.empty() || ::access(host.c_str(), X_OK) != 0) {
    return Error{"strategy library '" + plugin_path + "': its host process '" + host + "' cannot be run"};
  }
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) {
    return Error{std::string("strategy library '") + plugin_path + "': socketpair: " + std::strerror(errno)};
  }
  std::vector<std::string> argv_strings = {host, plugin_path};
  std::vector<char*> argv;
  for (std::string& a : argv_strings) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t parent = ::getpid();
  const rlim_t limit = static_cast<rlim_t>(options.memory_limit_bytes);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlives the server
    if (::getppid() != parent) ::_exit(127);
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
    // Sanitizers reserve terabytes of address space; only plain builds get the limit.
    if (limit > 0) {
      const rlimit memory{limit, limit};
      ::setrlimit(RLIMIT_AS, &memory);
    }
#else
    (void)limit;
#endif
    ::dup2(fds[1], 3);  // the protocol; stdout stays stderr-like for the plug-in's prints
    ::dup2(2, 1);
    // Nothing else of the server's reaches the plug-in: a descriptor it inherited without
    // close-on-exec (omniteam match hands it its configuration so) stays with it.
    ::close_range(4, ~0U, 0);
    ::execve(argv[0], argv.data(), environ);
    ::_exit(127);
  }
  const int fork_error = errno;
  ::close(fds[1]);
  if (pid < 0) {
    ::close(fds[0]);
    return Error{std::string("strategy library '") + plugin_path + "': fork: " + std::strerror(fork_error)};
  }
  auto strategy = std::make_unique<ProcessStrategy>(pid, fds[0], plugin_path, options.tick_deadline_s);
  if (Status s = strategy->await_loaded(options.start_deadline_s); !s) return s.error();
  return std::unique_ptr<Strategy>(std::move(strategy));
}

}  // namespace omni::strategy
