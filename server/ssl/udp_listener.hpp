#pragma once
// Datagrams in on one IPv4 address, for the ports outside software sends to (robot
// control, simulation control, grSim, a game controller's referee, the synchronous
// simulation): bound where the user said (127.0.0.1 by default), non-blocking, each read
// bounded by the largest datagram IPv4 can carry; a multicast address joins its group.
// Who may use a port is a PeerLock's business: the first peer it admits, or the one the
// user configured, and nobody else.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "core/result.hpp"
#include "server/ssl/udp_sender.hpp"

namespace omni::server::ssl {

/// One datagram read: its bytes (valid until the next receive) and who sent it.
struct Datagram {
  std::string_view bytes;
  UdpAddress from;
  bool truncated = false;  ///< larger than the buffer: bytes hold only its start
};

class UdpListener {
 public:
  /// Binds `listen` (port 0: any free port); a multicast address is bound and its group
  /// joined on multicast_interface (an interface's IPv4 address; empty: the kernel's
  /// choice). what names the port in errors ("blue robot control port").
  /// Errors: the socket cannot be made or bound (in use: said so), the group not joined.
  static Result<UdpListener> open(const UdpAddress& listen, std::string_view what,
                                  const std::string& multicast_interface = {});
  UdpListener(UdpListener&& other) noexcept;
  UdpListener& operator=(UdpListener&& other) noexcept;
  UdpListener(const UdpListener&) = delete;
  UdpListener& operator=(const UdpListener&) = delete;
  ~UdpListener();

  /// The next datagram waiting, if one is; never blocks.
  std::optional<Datagram> receive();
  /// Waits up to timeout_s for a datagram to arrive; true if one is waiting.
  bool wait(double timeout_s) const;
  /// Sends `bytes` to `to` from this port without blocking; false if the kernel refused.
  bool send_to(const UdpAddress& to, std::string_view bytes) const;
  /// The port bound (the one chosen, for port 0).
  std::uint16_t port() const { return port_; }

 private:
  UdpListener(int fd, std::uint16_t port);
  int fd_ = -1;
  std::uint16_t port_ = 0;
  std::string buffer_;
};

/// Who may use a port: the configured peer only, or else the first one admitted.
class PeerLock {
 public:
  explicit PeerLock(std::optional<UdpAddress> configured = std::nullopt) : owner_(configured) {}
  /// True if `peer` may use the port (it is, or there is not yet, the owner).
  bool admits(const UdpAddress& peer) const { return !owner_ || *owner_ == peer; }
  /// Makes `peer` the owner if there is none yet.
  void claim(const UdpAddress& peer) {
    if (!owner_) owner_ = peer;
  }
  const std::optional<UdpAddress>& owner() const { return owner_; }

 private:
  std::optional<UdpAddress> owner_;
};

}  // namespace omni::server::ssl
