#include "server/ssl/udp_listener.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <utility>

namespace omni::server::ssl {
namespace {

constexpr std::size_t kMaxDatagram = 65536;  // more than IPv4's largest UDP payload (65507)

sockaddr_in socket_address(const UdpAddress& a) {
  sockaddr_in s{};
  s.sin_family = AF_INET;
  s.sin_addr.s_addr = htonl(a.ipv4);
  s.sin_port = htons(a.port);
  return s;
}

}  // namespace

Result<UdpListener> UdpListener::open(const UdpAddress& listen, std::string_view what, const std::string& multicast_interface) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return Error{std::string("cannot make a UDP socket: ") + std::strerror(errno)};
  const auto fail = [&](const std::string& why) {
    ::close(fd);
    return Error{std::string(what) + " " + listen.text() + ": " + why};
  };
  const int one = 1;
  if (listen.multicast()) (void)::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a = socket_address(listen);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int e = errno;
    return fail(std::string("cannot bind: ") + std::strerror(e) +
                (e == EADDRINUSE ? " (another program, or another match, uses it)" : ""));
  }
  if (listen.multicast()) {
    ip_mreq join{};
    join.imr_multiaddr.s_addr = htonl(listen.ipv4);
    join.imr_interface.s_addr = htonl(INADDR_ANY);
    if (!multicast_interface.empty() && inet_pton(AF_INET, multicast_interface.c_str(), &join.imr_interface) != 1) {
      return fail("multicast interface '" + multicast_interface + "' is not a dotted IPv4 address");
    }
    if (::setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &join, sizeof join) != 0) {
      return fail(std::string("cannot join the group: ") + std::strerror(errno));
    }
  }
  socklen_t size = sizeof a;
  (void)::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &size);
  return UdpListener(fd, ntohs(a.sin_port));
}

UdpListener::UdpListener(int fd, std::uint16_t port) : fd_(fd), port_(port), buffer_(kMaxDatagram, '\0') {}

UdpListener::UdpListener(UdpListener&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), port_(other.port_), buffer_(std::move(other.buffer_)) {}

UdpListener& UdpListener::operator=(UdpListener&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    port_ = other.port_;
    buffer_ = std::move(other.buffer_);
  }
  return *this;
}

UdpListener::~UdpListener() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<Datagram> UdpListener::receive() {
  sockaddr_in from{};
  socklen_t from_size = sizeof from;
  const ssize_t n = ::recvfrom(fd_, buffer_.data(), buffer_.size(), MSG_TRUNC, reinterpret_cast<sockaddr*>(&from), &from_size);
  if (n < 0) return std::nullopt;
  Datagram d;
  d.from = UdpAddress{ntohl(from.sin_addr.s_addr), ntohs(from.sin_port)};
  d.truncated = static_cast<std::size_t>(n) > buffer_.size();
  d.bytes = std::string_view(buffer_.data(), d.truncated ? buffer_.size() : static_cast<std::size_t>(n));
  return d;
}

bool UdpListener::wait(double timeout_s) const {
  pollfd p{fd_, POLLIN, 0};
  const int ms = timeout_s <= 0 ? 0 : static_cast<int>(std::ceil(std::min(timeout_s, 3600.0) * 1000));
  return ::poll(&p, 1, ms) > 0 && (p.revents & POLLIN) != 0;
}

bool UdpListener::send_to(const UdpAddress& to, std::string_view bytes) const {
  const sockaddr_in a = socket_address(to);
  return ::sendto(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&a), sizeof a) ==
         static_cast<ssize_t>(bytes.size());
}

}  // namespace omni::server::ssl
