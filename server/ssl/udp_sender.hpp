#pragma once
// Datagrams out to one IPv4 address, unicast or multicast, never blocking the tick: a
// send the kernel cannot take at once is counted and dropped. For a loopback address the
// socket is bound to 127.0.0.1 (nothing listens beyond the machine); for another address,
// only because the user configured it, to the address the route needs.

#include <cstdint>
#include <string>
#include <string_view>

#include "core/result.hpp"

namespace omni::server::ssl {

/// An IPv4 address and port, as written "a.b.c.d:port" (no names: nothing is looked up).
struct UdpAddress {
  std::uint32_t ipv4 = 0;  ///< host byte order
  std::uint16_t port = 0;

  /// Errors: not "a.b.c.d:port", or a port outside 1 … 65535 — or 0 … 65535 for an
  /// address to listen on (`listen`), where 0 is any free port.
  static Result<UdpAddress> parse(std::string_view text, bool listen = false);
  bool multicast() const { return (ipv4 >> 28) == 0xe; }  ///< 224.0.0.0/4
  bool loopback() const { return (ipv4 >> 24) == 127; }
  std::string text() const;
  friend bool operator==(const UdpAddress&, const UdpAddress&) = default;
};

/// What a sender has done.
struct UdpSenderStats {
  std::uint64_t datagrams = 0;  ///< handed to the kernel
  std::uint64_t bytes = 0;
  std::uint64_t failed = 0;     ///< refused or would have blocked (dropped, never retried)
};

class UdpSender {
 public:
  /// Opens a non-blocking socket to `to`. multicast_interface (multicast only; empty: the
  /// kernel's route) is the IPv4 address of the interface to send from; multicast is
  /// looped back to this machine and kept to the local network (TTL 1).
  /// Errors: the socket cannot be made, a bad interface address.
  static Result<UdpSender> open(const UdpAddress& to, const std::string& multicast_interface = {});
  UdpSender(UdpSender&& other) noexcept;
  UdpSender& operator=(UdpSender&& other) noexcept;
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;
  ~UdpSender();

  /// Sends one datagram; false (and counted) when the kernel did not take it.
  bool send(std::string_view bytes);
  const UdpSenderStats& stats() const { return stats_; }
  const UdpAddress& to() const { return to_; }
  /// The local port the socket sends from.
  std::uint16_t local_port() const;

 private:
  UdpSender(int fd, const UdpAddress& to) : fd_(fd), to_(to) {}
  int fd_ = -1;
  UdpAddress to_;
  UdpSenderStats stats_;
};

}  // namespace omni::server::ssl
