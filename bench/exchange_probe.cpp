#include "bench/exchange_probe.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace omni::bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kBatch = 64;                            // datagrams per sendmmsg/recvmmsg, as the hub
constexpr std::size_t kMaxDatagram = 65507;           // UDP over IPv4
constexpr std::uint64_t kHello = ~std::uint64_t{0};   // an agent's first datagram: kHello, then its index
constexpr int kMaxAgents = 256;

// User and system seconds of this process and its reaped children.
CpuTimes own_and_children() {
  const CpuTimes self = cpu_times(RUSAGE_SELF);
  const CpuTimes children = cpu_times(RUSAGE_CHILDREN);
  return {self.user_s + children.user_s, self.system_s + children.system_s};
}

void set_receive_timeout(int fd, double seconds) {
  timeval timeout{};
  timeout.tv_sec = static_cast<time_t>(seconds);
  timeout.tv_usec = static_cast<suseconds_t>((seconds - static_cast<double>(timeout.tv_sec)) * 1e6);
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
}

// The agent: answers each datagram with answer_bytes echoing its first 8 (the tick), until
// a 1-byte stop datagram, a second of silence, or its parent's death. Never returns.
[[noreturn]] void agent_main(int index, const sockaddr_in& server, int inherited_fd, std::size_t answer_bytes,
                             pid_t parent, bool batch) {
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != parent) _exit(3);  // the parent died before the line above
  sched_param parameters{};
  if (sched_setscheduler(0, batch ? SCHED_BATCH : SCHED_OTHER, &parameters) != 0) _exit(4);  // 0: this agent
  // Nothing of the caller's stays open here: its socket, its pipes to other children.
  close(inherited_fd);
  close_range(3, ~0U, 0);
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in self{};
  self.sin_family = AF_INET;
  self.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd < 0 || bind(fd, reinterpret_cast<const sockaddr*>(&self), sizeof self) != 0 ||
      connect(fd, reinterpret_cast<const sockaddr*>(&server), sizeof server) != 0) {
    _exit(4);
  }
  set_receive_timeout(fd, 1.0);
  std::vector<char> answer(answer_bytes, 'a');
  std::vector<char> buffer(kMaxDatagram + 1);
  unsigned char hello[12];
  std::memcpy(hello, &kHello, 8);
  const std::uint32_t number = static_cast<std::uint32_t>(index);
  std::memcpy(hello + 8, &number, 4);
  if (send(fd, hello, sizeof hello, 0) != static_cast<ssize_t>(sizeof hello)) _exit(5);
  for (;;) {
    const ssize_t size = recv(fd, buffer.data(), buffer.size(), 0);
    if (size < 0) {
      if (errno == EINTR) continue;
      _exit(errno == EAGAIN || errno == EWOULDBLOCK ? 6 : 7);  // silence, or the server is gone
    }
    if (size == 1) _exit(0);
    if (size < 8) continue;
    std::memcpy(answer.data(), buffer.data(), 8);
    send(fd, answer.data(), answer.size(), MSG_DONTWAIT);
  }
}

// Waits for the forked agents (bounded), then kills and reaps any that is still there.
void reap(const std::vector<pid_t>& pids, double patience_s) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(patience_s);
  std::vector<bool> done(pids.size(), false);
  for (;;) {
    bool all = true;
    for (std::size_t i = 0; i < pids.size(); ++i) {
      if (done[i]) continue;
      int status = 0;
      const pid_t r = waitpid(pids[i], &status, WNOHANG);
      if (r == pids[i] || (r < 0 && errno == ECHILD)) {
        done[i] = true;
      } else {
        all = false;
      }
    }
    if (all) return;
    if (Clock::now() >= deadline) break;
    usleep(2000);
  }
  for (std::size_t i = 0; i < pids.size(); ++i) {
    if (done[i] || pids[i] <= 0) continue;
    kill(pids[i], SIGKILL);  // a pid this probe forked, never 0 or -1
    int status = 0;
    waitpid(pids[i], &status, 0);
  }
}

class Probe {
 public:
  explicit Probe(const ExchangeProbeOptions& options) : options_(options) {}
  ~Probe() {
    stop_agents();
    if (fd_ >= 0) close(fd_);
  }
  Probe(const Probe&) = delete;
  Probe& operator=(const Probe&) = delete;

  Result<ExchangeProbeResult> run() {
    const CpuTimes before = own_and_children();
    if (Status started = start(); !started) return started.error();
    ExchangeProbeResult result;
    result.control_period_s = options_.control_period_s;
    const auto begin = Clock::now();
    for (std::uint64_t tick = 0; tick < options_.ticks; ++tick) exchange(tick, &result);
    result.wall_s = std::chrono::duration<double>(Clock::now() - begin).count();
    result.ticks = options_.ticks;
    stop_agents();
    const CpuTimes after = own_and_children();
    result.user_s = after.user_s - before.user_s;
    result.system_s = after.system_s - before.system_s;
    result.cpu_s = result.user_s + result.system_s;
    return result;
  }

 private:
  Status start() {
    fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof address;
    if (fd_ < 0 || bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0 ||
        getsockname(fd_, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
      return Error{std::string("exchange probe: cannot open a UDP socket on 127.0.0.1: ") + std::strerror(errno)};
    }
    const pid_t self = getpid();
    for (int i = 0; i < options_.agents; ++i) {
      const pid_t pid = fork();
      if (pid < 0) return Error{std::string("exchange probe: fork of agent ") + std::to_string(i) + ": " + std::strerror(errno)};
      if (pid == 0) agent_main(i, address, fd_, options_.answer_bytes, self, options_.batch_agents);
      pids_.push_back(pid);
    }
    // Each agent's hello gives its address.
    agents_.assign(static_cast<std::size_t>(options_.agents), sockaddr_in{});
    std::vector<bool> heard(agents_.size(), false);
    int registered = 0;
    set_receive_timeout(fd_, 0.05);
    const auto deadline = Clock::now() + std::chrono::seconds(10);
    while (registered < options_.agents && Clock::now() < deadline) {
      unsigned char hello[16];
      sockaddr_in from{};
      socklen_t from_length = sizeof from;
      const ssize_t size = recvfrom(fd_, hello, sizeof hello, 0, reinterpret_cast<sockaddr*>(&from), &from_length);
      std::uint64_t marker = 0;
      std::uint32_t index = 0;
      if (size != 12) continue;
      std::memcpy(&marker, hello, 8);
      std::memcpy(&index, hello + 8, 4);
      if (marker != kHello || index >= agents_.size() || heard[index]) continue;
      heard[index] = true;
      agents_[index] = from;
      ++registered;
    }
    if (registered < options_.agents) {
      return Error{"exchange probe: " + std::to_string(options_.agents - registered) + " of " +
                   std::to_string(options_.agents) + " agents did not say hello within 10 s"};
    }
    set_receive_timeout(fd_, 0.01);
    request_.assign(options_.request_bytes, 'r');
    receive_.assign(static_cast<std::size_t>(kBatch) * (kMaxDatagram + 1), 0);
    return Status::success();
  }

  void exchange(std::uint64_t tick, ExchangeProbeResult* result) {
    std::memcpy(request_.data(), &tick, 8);
    mmsghdr messages[kBatch];
    iovec vectors[kBatch];
    std::size_t next = 0;
    while (next < agents_.size()) {
      int batch = 0;
      for (; next < agents_.size() && batch < kBatch; ++next, ++batch) {
        vectors[batch] = {request_.data(), request_.size()};
        messages[batch] = {};
        messages[batch].msg_hdr.msg_iov = &vectors[batch];
        messages[batch].msg_hdr.msg_iovlen = 1;
        messages[batch].msg_hdr.msg_name = &agents_[next];
        messages[batch].msg_hdr.msg_namelen = sizeof agents_[next];
      }
      int sent = 0;
      while (sent < batch) {
        const int count = sendmmsg(fd_, messages + sent, static_cast<unsigned>(batch - sent), MSG_DONTWAIT);
        if (count <= 0) {
          if (errno != EINTR) ++sent;  // a full buffer: that agent's tick is lost, as in the hub
          continue;
        }
        sent += count;
      }
    }
    const auto deadline = Clock::now() + std::chrono::duration<double>(options_.answer_timeout_s);
    std::size_t answered = 0;
    while (answered < agents_.size()) {
      for (int i = 0; i < kBatch; ++i) {
        vectors[i] = {receive_.data() + static_cast<std::size_t>(i) * (kMaxDatagram + 1), kMaxDatagram + 1};
        messages[i] = {};
        messages[i].msg_hdr.msg_iov = &vectors[i];
        messages[i].msg_hdr.msg_iovlen = 1;
      }
      const int count = recvmmsg(fd_, messages, kBatch, MSG_WAITFORONE, nullptr);
      for (int i = 0; i < count; ++i) {
        std::uint64_t echoed = 0;
        if (messages[i].msg_len < 8) continue;
        std::memcpy(&echoed, vectors[i].iov_base, 8);
        if (echoed == tick) ++answered;  // a late answer to an earlier tick is not this tick's
      }
      if (answered < agents_.size() && Clock::now() >= deadline) break;
    }
    result->answers += answered;
    result->missing += agents_.size() - answered;
  }

  void stop_agents() {
    if (pids_.empty()) return;
    const char stop = 's';
    for (const sockaddr_in& agent : agents_) {
      if (agent.sin_port != 0) sendto(fd_, &stop, 1, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&agent), sizeof agent);
    }
    reap(pids_, 2.0);
    pids_.clear();
  }

  ExchangeProbeOptions options_;
  int fd_ = -1;
  std::vector<pid_t> pids_;
  std::vector<sockaddr_in> agents_;
  std::vector<char> request_;
  std::vector<char> receive_;
};

}  // namespace

CpuTimes cpu_times(int who) {
  rusage usage{};
  getrusage(who, &usage);
  const auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return {seconds(usage.ru_utime), seconds(usage.ru_stime)};
}

Status validate(const ExchangeProbeOptions& options) {
  if (options.agents < 1 || options.agents > kMaxAgents) {
    return Error{"exchange probe: agents must be 1 to " + std::to_string(kMaxAgents) + ", not " +
                 std::to_string(options.agents)};
  }
  if (options.ticks < 1 || options.ticks > 1000000000) {
    return Error{"exchange probe: ticks must be 1 to 10^9, not " + std::to_string(options.ticks)};
  }
  if (options.request_bytes < 8 || options.request_bytes > kMaxDatagram) {
    return Error{"exchange probe: request_bytes must be 8 to 65507 (it carries the tick), not " +
                 std::to_string(options.request_bytes)};
  }
  if (options.answer_bytes < 8 || options.answer_bytes > kMaxDatagram) {
    return Error{"exchange probe: answer_bytes must be 8 to 65507 (it echoes the tick), not " +
                 std::to_string(options.answer_bytes)};
  }
  if (!(options.answer_timeout_s > 0.0 && options.answer_timeout_s <= 10.0)) {
    return Error{"exchange probe: answer_timeout_s must be in (0, 10] s, not " + std::to_string(options.answer_timeout_s)};
  }
  if (!(options.control_period_s > 0.0 && options.control_period_s <= 1.0)) {
    return Error{"exchange probe: control_period_s must be in (0, 1] s, not " + std::to_string(options.control_period_s)};
  }
  return Status::success();
}

std::string describe(const ExchangeProbeResult& result, int agents) {
  char text[256];
  std::snprintf(text, sizeof text,
                "bare exchange probe, %d agents: %llu ticks in %.2f s wall, real-time factor %.2f at %.0f ms, "
                "%.3f CPU-s per sim-s (user %.3f, system %.3f), %llu missing answers",
                agents, static_cast<unsigned long long>(result.ticks), result.wall_s, result.real_time_factor(),
                result.control_period_s * 1e3, result.cpu_per_sim_s(), result.per_sim_s(result.user_s),
                result.per_sim_s(result.system_s), static_cast<unsigned long long>(result.missing));
  return text;
}

Result<ExchangeProbeResult> run_exchange_probe(const ExchangeProbeOptions& options) {
  if (Status valid = validate(options); !valid) return valid.error();
  Probe probe(options);
  return probe.run();
}

}  // namespace omni::bench
