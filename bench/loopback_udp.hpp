#pragma once
// Loopback UDP sockets for the benchmarks that play an outside program against a match
// (ssl_latency, ssl_sync_bench): each binds 127.0.0.1 on a port the kernel picks. Header
// only; a failure says which call failed and why, and the bench stops there.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <string>

namespace omni::bench {

struct LoopbackSocket {
  int fd = -1;              ///< -1: not opened (error says why)
  std::uint16_t port = 0;   ///< the port it is bound to
  std::string error;
};

struct LoopbackOptions {
  bool nonblocking = false;
  int receive_buffer_bytes = 0;  ///< 0: the kernel's default
};

/// A UDP socket bound to 127.0.0.1 on a free port.
inline LoopbackSocket loopback_udp_socket(LoopbackOptions options = {}) {
  LoopbackSocket s;
  const auto fail = [&s](const char* call) {
    s.error = std::string(call) + ": " + std::strerror(errno);
    if (s.fd >= 0) ::close(s.fd);
    s.fd = -1;
    return s;
  };
  s.fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | (options.nonblocking ? SOCK_NONBLOCK : 0), 0);
  if (s.fd < 0) return fail("socket");
  if (options.receive_buffer_bytes > 0 &&
      ::setsockopt(s.fd, SOL_SOCKET, SO_RCVBUF, &options.receive_buffer_bytes, sizeof options.receive_buffer_bytes) != 0) {
    return fail("setsockopt(SO_RCVBUF)");
  }
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(s.fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) return fail("bind(127.0.0.1:0)");
  socklen_t size = sizeof a;
  if (::getsockname(s.fd, reinterpret_cast<sockaddr*>(&a), &size) != 0) return fail("getsockname");
  s.port = ntohs(a.sin_port);
  return s;
}

/// A loopback port that was free a moment ago, for a child process to bind (the kernel may
/// hand it out again before the child binds it; the bench then reports the child's error).
inline LoopbackSocket free_loopback_port() {
  LoopbackSocket s = loopback_udp_socket();
  if (s.fd >= 0) ::close(s.fd);
  s.fd = -1;
  return s;
}

}  // namespace omni::bench
