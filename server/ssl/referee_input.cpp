#include "server/ssl/referee_input.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace omni::server::ssl {
namespace {

using Command = proto::ssl::Referee::Command;
using Play = RefereeSnapshot::Play;
constexpr int kMaxDatagramsPerTick = 64;

}  // namespace

Play play_of(Command command, Command previous, bool* blue_kicks) {
  switch (command) {
    case proto::ssl::Referee::NORMAL_START:
      if (previous == proto::ssl::Referee::PREPARE_KICKOFF_BLUE || previous == proto::ssl::Referee::PREPARE_KICKOFF_YELLOW) {
        *blue_kicks = previous == proto::ssl::Referee::PREPARE_KICKOFF_BLUE;
        return Play::kickoff;
      }
      return Play::running;
    case proto::ssl::Referee::FORCE_START: return Play::running;
    case proto::ssl::Referee::DIRECT_FREE_BLUE:
    case proto::ssl::Referee::INDIRECT_FREE_BLUE: *blue_kicks = true; return Play::free_kick;
    case proto::ssl::Referee::DIRECT_FREE_YELLOW:
    case proto::ssl::Referee::INDIRECT_FREE_YELLOW: *blue_kicks = false; return Play::free_kick;
    default: return Play::stopped;  // HALT, STOP, timeouts, placements, preparing a kick-off or penalty
  }
}

Result<std::unique_ptr<RefereeInput>> RefereeInput::open(const RefereeInputOptions& options) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return Error{std::string("cannot make a UDP socket: ") + std::strerror(errno)};
  const int one = 1;
  if (options.listen.multicast()) (void)::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(options.listen.ipv4);
  a.sin_port = htons(options.listen.port);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int e = errno;
    ::close(fd);
    return Error{"referee input " + options.listen.text() + ": cannot bind: " + std::strerror(e)};
  }
  if (options.listen.multicast()) {
    ip_mreq join{};
    join.imr_multiaddr.s_addr = htonl(options.listen.ipv4);
    join.imr_interface.s_addr = htonl(INADDR_ANY);
    if (!options.multicast_interface.empty() && inet_pton(AF_INET, options.multicast_interface.c_str(), &join.imr_interface) != 1) {
      ::close(fd);
      return Error{"referee input: multicast interface '" + options.multicast_interface + "' is not a dotted IPv4 address"};
    }
    if (::setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &join, sizeof join) != 0) {
      const int e = errno;
      ::close(fd);
      return Error{"referee input: cannot join " + options.listen.text() + ": " + std::strerror(e)};
    }
  }
  socklen_t size = sizeof a;
  (void)::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &size);
  return std::unique_ptr<RefereeInput>(new RefereeInput(fd, ntohs(a.sin_port)));
}

RefereeInput::~RefereeInput() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<ExternalCall> RefereeInput::poll() {
  bool fresh = false;
  ExternalCall call;
  for (int k = 0; k < kMaxDatagramsPerTick; ++k) {
    sockaddr_in from{};
    socklen_t from_size = sizeof from;
    const ssize_t n = ::recvfrom(fd_, buffer_.data(), buffer_.size(), MSG_TRUNC, reinterpret_cast<sockaddr*>(&from), &from_size);
    if (n < 0) break;
    const UdpAddress peer{ntohl(from.sin_addr.s_addr), ntohs(from.sin_port)};
    if (source_ && (source_->ipv4 != peer.ipv4 || source_->port != peer.port)) {
      ++stats_.refused_peers;
      continue;
    }
    proto::ssl::Referee m;
    if (static_cast<std::size_t>(n) > buffer_.size() || !m.ParseFromArray(buffer_.data(), static_cast<int>(n)) ||
        !m.has_command() || !proto::ssl::Referee::Command_IsValid(m.command())) {
      ++stats_.malformed;
      continue;
    }
    if (!source_) source_ = peer;
    ++stats_.messages;
    // A new command (its counter moved on): the one before it is remembered for NORMAL_START.
    if (!have_ || m.command_counter() != counter_) {
      if (have_) previous_ = current_;
      current_ = m.command();
      counter_ = m.command_counter();
      have_ = true;
    }
    call.blue_kicks = true;
    call.play = play_of(current_, previous_, &call.blue_kicks);
    if (m.stage() == proto::ssl::Referee::POST_GAME) call.play = RefereeSnapshot::Play::finished;
    call.blue_goals = static_cast<int>(std::min<std::uint32_t>(m.blue().score(), 1000));
    call.yellow_goals = static_cast<int>(std::min<std::uint32_t>(m.yellow().score(), 1000));
    call.command_counter = counter_;
    fresh = true;
  }
  if (!fresh) return std::nullopt;
  return call;
}

}  // namespace omni::server::ssl
