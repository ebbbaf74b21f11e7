#pragma once
// One HTTP exchange with a server on 127.0.0.1, over a plain socket, for the tests of the
// live view (its HTTP server's limits in tests/server, the steering of a live match in
// tests/integration): the request's bytes as written, the reply's as read.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <string>

namespace omni::test {

/// Connects to 127.0.0.1:port, sends `request` as it is and reads until the server closes
/// the connection or `limit_s` has passed; what came ("" if the connection was refused).
inline std::string http_exchange(std::uint16_t port, const std::string& request, double limit_s = 3.0) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return "";
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(port);
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&to), sizeof to) != 0) {
    ::close(fd);
    return "";
  }
  timeval timeout{0, 100000};  // each read waits at most 0.1 s, so the limit is kept
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  (void)::send(fd, request.data(), request.size(), MSG_NOSIGNAL);
  std::string reply;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(limit_s);
  char chunk[4096];
  while (std::chrono::steady_clock::now() < end) {
    const ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
    if (n == 0) break;
    if (n > 0) reply.append(chunk, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return reply;
}

}  // namespace omni::test
