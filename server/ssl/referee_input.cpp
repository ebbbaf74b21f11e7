#include "server/ssl/referee_input.hpp"

#include <algorithm>

namespace omni::server::ssl {
namespace {

using Command = proto::ssl::Referee::Command;
using Play = RefereeSnapshot::Play;
constexpr int kMaxRefereeDatagramsPerTick = 64;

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
  Result<UdpListener> listener = UdpListener::open(options.listen, "referee input", options.multicast_interface);
  if (!listener) return listener.error();
  return std::unique_ptr<RefereeInput>(new RefereeInput(std::move(listener).value()));
}

std::optional<ExternalCall> RefereeInput::poll() {
  bool fresh = false;
  ExternalCall call;
  for (int k = 0; k < kMaxRefereeDatagramsPerTick; ++k) {
    const std::optional<Datagram> d = listener_.receive();
    if (!d) break;
    if (!source_.admits(d->from)) {
      ++stats_.refused_peers;
      continue;
    }
    proto::ssl::Referee m;
    if (d->truncated || !m.ParseFromArray(d->bytes.data(), static_cast<int>(d->bytes.size())) ||
        !m.has_command() || !proto::ssl::Referee::Command_IsValid(m.command())) {
      ++stats_.malformed;
      continue;
    }
    source_.claim(d->from);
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
