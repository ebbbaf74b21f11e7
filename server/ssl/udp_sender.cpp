#include "server/ssl/udp_sender.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <utility>

namespace omni::server::ssl {
namespace {

sockaddr_in socket_address(std::uint32_t ipv4, std::uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(ipv4);
  a.sin_port = htons(port);
  return a;
}

}  // namespace

Result<UdpAddress> UdpAddress::parse(std::string_view text, bool listen) {
  const auto fail = [&](const std::string& why) {
    return Error{"'" + std::string(text) + "' is not an IPv4 address and port (a.b.c.d:port): " + why};
  };
  const std::size_t colon = text.rfind(':');
  if (colon == std::string_view::npos) return fail("no ':port'");
  const std::string host(text.substr(0, colon));
  const std::string_view port_text = text.substr(colon + 1);
  in_addr address{};
  if (inet_pton(AF_INET, host.c_str(), &address) != 1) return fail("'" + host + "' is not a dotted IPv4 address");
  unsigned port = 0;
  const auto [end, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (ec != std::errc() || end != port_text.data() + port_text.size() || port_text.empty()) {
    return fail("'" + std::string(port_text) + "' is not a port number");
  }
  if (port > 65535 || (port < 1 && !listen)) {
    return fail("port " + std::to_string(port) + (listen ? " is not 0 … 65535" : " is not 1 … 65535"));
  }
  return UdpAddress{ntohl(address.s_addr), static_cast<std::uint16_t>(port)};
}

std::string UdpAddress::text() const {
  return std::to_string(ipv4 >> 24) + "." + std::to_string((ipv4 >> 16) & 0xff) + "." + std::to_string((ipv4 >> 8) & 0xff) +
         "." + std::to_string(ipv4 & 0xff) + ":" + std::to_string(port);
}

Result<UdpSender> UdpSender::open(const UdpAddress& to, const std::string& multicast_interface) {
  in_addr interface{};
  if (!multicast_interface.empty()) {
    if (!to.multicast()) return Error{"a multicast interface (" + multicast_interface + ") for the unicast address " + to.text()};
    if (inet_pton(AF_INET, multicast_interface.c_str(), &interface) != 1) {
      return Error{"multicast interface '" + multicast_interface + "' is not a dotted IPv4 address"};
    }
  }
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return Error{std::string("cannot make a UDP socket: ") + std::strerror(errno)};
  UdpSender sender(fd, to);
  // Bound before the first send, so the kernel never binds it to every interface for us.
  std::uint32_t local = INADDR_LOOPBACK;
  if (to.multicast()) {
    local = multicast_interface.empty() ? INADDR_ANY : ntohl(interface.s_addr);
  } else if (!to.loopback()) {
    local = INADDR_ANY;  // a configured address elsewhere: the route picks the interface
  }
  const sockaddr_in bind_to = socket_address(local, 0);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&bind_to), sizeof bind_to) != 0) {
    return Error{std::string("cannot bind the UDP socket for ") + to.text() + ": " + std::strerror(errno)};
  }
  if (to.multicast()) {
    const unsigned char ttl = 1;
    const unsigned char loop = 1;
    if (::setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0 ||
        ::setsockopt(fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0) {
      return Error{std::string("cannot set up multicast to ") + to.text() + ": " + std::strerror(errno)};
    }
    if (!multicast_interface.empty() && ::setsockopt(fd, IPPROTO_IP, IP_MULTICAST_IF, &interface, sizeof interface) != 0) {
      return Error{"cannot send multicast from interface " + multicast_interface + ": " + std::strerror(errno)};
    }
  }
  return sender;
}

UdpSender::UdpSender(UdpSender&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), to_(other.to_), stats_(other.stats_) {}

UdpSender& UdpSender::operator=(UdpSender&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    to_ = other.to_;
    stats_ = other.stats_;
  }
  return *this;
}

UdpSender::~UdpSender() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpSender::send(std::string_view bytes) {
  const sockaddr_in to = socket_address(to_.ipv4, to_.port);
  const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&to),
                             sizeof to);
  if (n != static_cast<ssize_t>(bytes.size())) {
    ++stats_.failed;
    return false;
  }
  ++stats_.datagrams;
  stats_.bytes += bytes.size();
  return true;
}

std::uint16_t UdpSender::local_port() const {
  sockaddr_in local{};
  socklen_t size = sizeof local;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&local), &size) != 0) return 0;
  return ntohs(local.sin_port);
}

}  // namespace omni::server::ssl
