#include "server/ssl/referee_publisher.hpp"

#include <cmath>

namespace omni::server::ssl {
namespace {

using Command = proto::ssl::Referee::Command;
using Play = RefereeSnapshot::Play;

constexpr double kPeriodS = 0.1;  // 10 Hz
constexpr double kSlackS = 0.5e-3;

std::uint64_t micros(double s) { return static_cast<std::uint64_t>(std::llround(s * 1e6)); }

}  // namespace

Status RefereeOutputOptions::check() const {
  if (mode == OutputMode::multicast && !address.multicast()) {
    return Error{"address: " + address.text() + " is not a multicast address (224.0.0.0 … 239.255.255.255) for mode multicast"};
  }
  if (mode == OutputMode::unicast && address.multicast()) {
    return Error{"address: " + address.text() + " is a multicast address; mode multicast sends there (it is opt-in)"};
  }
  if (mode != OutputMode::multicast && !multicast_interface.empty()) {
    return Error{"multicast_interface: " + multicast_interface + " is for mode multicast only"};
  }
  return Status::success();
}

Result<std::unique_ptr<RefereePublisher>> RefereePublisher::create(const RefereeOutputOptions& options, double epoch_s) {
  if (options.mode == OutputMode::off) return Error{"referee output is off"};
  if (Status s = options.check(); !s) return Error{"referee output: " + s.error().message};
  Result<UdpSender> sender = UdpSender::open(options.address, options.multicast_interface);
  if (!sender) return Error{"referee output: " + sender.error().message};
  return std::unique_ptr<RefereePublisher>(new RefereePublisher(std::move(sender).value(), epoch_s));
}

void RefereePublisher::issue(Command command, double time_s) {
  if (command == command_ && counter_ > 0) return;
  command_ = command;
  ++counter_;
  command_time_us_ = micros(epoch_s_ + time_s);
}

void RefereePublisher::update(const RefereeSnapshot& s) {
  const bool blue = s.blue_kicks;
  const int stage = s.play == Play::finished ? proto::ssl::Referee::POST_GAME
                    : s.half >= 2            ? proto::ssl::Referee::NORMAL_SECOND_HALF
                                             : proto::ssl::Referee::NORMAL_FIRST_HALF;
  const std::uint32_t before = counter_;
  switch (s.play) {
    case Play::finished:
      issue(proto::ssl::Referee::HALT, s.time_s);
      break;
    case Play::stopped:
      issue(proto::ssl::Referee::STOP, s.time_s);
      break;
    case Play::kickoff:
      // The game controller's kick-off: prepare (robots in place), then the start. Both
      // go out, in order, so a listener sees the kick-off's team.
      if (command_ != proto::ssl::Referee::NORMAL_START) {
        issue(blue ? proto::ssl::Referee::PREPARE_KICKOFF_BLUE : proto::ssl::Referee::PREPARE_KICKOFF_YELLOW, s.time_s);
        send(s);
        issue(proto::ssl::Referee::NORMAL_START, s.time_s);
      }
      break;
    case Play::free_kick:
      issue(blue ? proto::ssl::Referee::DIRECT_FREE_BLUE : proto::ssl::Referee::DIRECT_FREE_YELLOW, s.time_s);
      break;
    case Play::running:
      if (command_ == proto::ssl::Referee::STOP || command_ == proto::ssl::Referee::HALT) {
        issue(proto::ssl::Referee::FORCE_START, s.time_s);
      }
      break;
  }
  const bool changed = counter_ != before || s.blue_goals != last_blue_ || s.yellow_goals != last_yellow_ || stage != last_stage_;
  if (changed || last_sent_s_ < 0 || s.time_s + kSlackS >= last_sent_s_ + kPeriodS) {
    last_blue_ = s.blue_goals;
    last_yellow_ = s.yellow_goals;
    last_stage_ = stage;
    send(s);
  }
}

void RefereePublisher::send(const RefereeSnapshot& s) {
  proto::ssl::Referee& m = message_;
  m.Clear();
  m.set_source_identifier("omniteam");
  m.set_packet_timestamp(micros(epoch_s_ + s.time_s));
  const bool finished = s.play == Play::finished;
  m.set_stage(finished ? proto::ssl::Referee::POST_GAME
              : s.half >= 2 ? proto::ssl::Referee::NORMAL_SECOND_HALF
                            : proto::ssl::Referee::NORMAL_FIRST_HALF);
  if (!finished) m.set_stage_time_left(static_cast<std::int32_t>(std::llround((s.half * s.half_s - s.time_s) * 1e6)));
  m.set_command(command_);
  m.set_command_counter(counter_);
  m.set_command_timestamp(command_time_us_);
  for (const bool blue : {true, false}) {
    proto::ssl::Referee::TeamInfo& team = blue ? *m.mutable_blue() : *m.mutable_yellow();
    team.set_name(blue ? s.blue_name : s.yellow_name);
    team.set_score(static_cast<std::uint32_t>(blue ? s.blue_goals : s.yellow_goals));
    team.set_red_cards(0);
    team.set_yellow_cards(0);
    team.set_timeouts(4);
    team.set_timeout_time(300'000'000);
    team.set_goalkeeper(0);
  }
  m.set_blue_team_on_positive_half(false);  // blue defends −x
  if (s.play == Play::stopped) {
    const bool blue = s.blue_kicks;
    m.set_next_command(s.upcoming == Play::kickoff ? (blue ? proto::ssl::Referee::PREPARE_KICKOFF_BLUE
                                                           : proto::ssl::Referee::PREPARE_KICKOFF_YELLOW)
                       : s.upcoming == Play::free_kick ? (blue ? proto::ssl::Referee::DIRECT_FREE_BLUE
                                                               : proto::ssl::Referee::DIRECT_FREE_YELLOW)
                                                       : proto::ssl::Referee::FORCE_START);
  }
  if (s.play == Play::kickoff || s.play == Play::free_kick) {
    m.set_current_action_time_remaining(static_cast<std::int32_t>(std::llround(s.action_time_left_s * 1e6)));
  }
  bytes_.clear();
  (void)m.SerializeToString(&bytes_);
  sender_.send(bytes_);
  ++messages_;
  last_sent_s_ = s.time_s;
}

}  // namespace omni::server::ssl
