#pragma once
// What the SSL tests that run a whole match need to play outside software: a UDP peer on
// loopback, a free port for the match to bind, and the match as a child process. The replay
// tests' synchronous client and an agent-process test take the peer and the port from here
// too.

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace omni::test {

/// A non-blocking UDP socket bound to `address` (any free port), with a 4 MiB receive buffer.
class UdpPeer {
 public:
  explicit UdpPeer(const char* address = "127.0.0.1") {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    const int big = 4 << 20;
    (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    ::inet_pton(AF_INET, address, &a.sin_addr);
    bound_ = ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    socklen_t size = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &size);
    port_ = ntohs(a.sin_port);
  }
  ~UdpPeer() { ::close(fd_); }
  UdpPeer(const UdpPeer&) = delete;
  UdpPeer& operator=(const UdpPeer&) = delete;
  bool bound() const { return bound_; }
  std::uint16_t port() const { return port_; }
  /// Sends to 127.0.0.1:port.
  void send_to(std::uint16_t port, const std::string& bytes) const {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(port);
    (void)::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a);
  }
  /// Every datagram waiting now.
  std::vector<std::string> drain() const {
    std::vector<std::string> got;
    for (;;) {
      std::optional<std::string> one = receive(0);
      if (!one) break;
      got.push_back(std::move(*one));
    }
    return got;
  }
  /// The next datagram within timeout_s, if one comes.
  std::optional<std::string> receive(double timeout_s) const {
    pollfd p{fd_, POLLIN, 0};
    if (timeout_s > 0 && ::poll(&p, 1, static_cast<int>(timeout_s * 1000)) <= 0) return std::nullopt;
    char buffer[65536];
    const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
    if (n < 0) return std::nullopt;
    return std::string(buffer, static_cast<std::size_t>(n));
  }

 private:
  int fd_ = -1;
  bool bound_ = false;
  std::uint16_t port_ = 0;
};

/// A port free now, for the match to bind (closed again at once: a small race, on loopback only).
inline std::uint16_t free_udp_port() {
  UdpPeer s;
  return s.port();
}

/// Waits up to timeout_s until some socket of this machine is bound to UDP `port` on
/// 127.0.0.1 or any address (from /proc/net/udp); true if one is.
inline bool wait_until_udp_port_bound(std::uint16_t port, double timeout_s) {
  char loopback[16], any[16];
  std::snprintf(loopback, sizeof loopback, "0100007F:%04X", static_cast<unsigned>(port));
  std::snprintf(any, sizeof any, "00000000:%04X", static_cast<unsigned>(port));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  do {
    std::ifstream table("/proc/net/udp");
    std::string line;
    while (std::getline(table, line)) {
      if (line.find(loopback) != std::string::npos || line.find(any) != std::string::npos) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  } while (std::chrono::steady_clock::now() < deadline);
  return false;
}

/// Starts args[0] with args, its stdout to /dev/null (or, with `output`, its stdout and
/// stderr to that file); the caller waits for it with finish().
inline pid_t start(std::vector<std::string> args, const std::string& output = "") {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = output.empty() ? ::open("/dev/null", O_WRONLY) : ::open(output.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    ::dup2(fd, 1);
    if (!output.empty()) ::dup2(fd, 2);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

/// Waits up to 40 s for the one process the test started (then terminates it); its exit
/// status (−1: killed, or it did not exit normally).
inline int finish(pid_t pid) {
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(40);
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGTERM);
      ::waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace omni::test
