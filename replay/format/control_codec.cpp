#include "replay/format/control_codec.hpp"

#include <algorithm>
#include <cmath>

#include "proto/agent_link_checks.hpp"

namespace omni::replay {
namespace {

bool same_health(const proto::AgentStatus& a, const proto::AgentStatus& b) {
  if (a.wheel_health_size() != b.wheel_health_size() || a.has_capability() != b.has_capability()) return false;
  for (int i = 0; i < a.wheel_health_size(); ++i) {
    if (a.wheel_health(i) != b.wheel_health(i)) return false;
  }
  if (!a.has_capability()) return true;
  const proto::Capability& x = a.capability();
  const proto::Capability& y = b.capability();
  if (x.omnidirectional() != y.omnidirectional() || x.speed_scale() != y.speed_scale() ||
      x.achievable_motions_size() != y.achievable_motions_size()) {
    return false;
  }
  for (int i = 0; i < x.achievable_motions_size(); ++i) {
    if (x.achievable_motions(i) != y.achievable_motions(i)) return false;
  }
  return true;
}

void copy_health(const proto::AgentStatus& from, proto::AgentStatus* to) {
  to->mutable_wheel_health()->CopyFrom(from.wheel_health());
  if (from.has_capability()) {
    *to->mutable_capability() = from.capability();
  } else {
    to->clear_capability();
  }
}

}  // namespace

ControlBlockEncoder::ControlBlockEncoder(std::vector<int> wheel_counts)
    : wheel_counts_(std::move(wheel_counts)), last_(wheel_counts_.size()) {}

void ControlBlockEncoder::begin_tick(std::uint64_t tick) {
  if (in_tick_) end_tick();
  if (block_.ticks() == 0) block_.set_first_tick(tick);
  in_tick_ = true;
  mask_ = 0;
}

void ControlBlockEncoder::add_answer(int robot, std::span<const std::int32_t> duties, double kick_speed_mps,
                                     bool dribbler_on, std::uint64_t output_tick_lag, const proto::AgentStatus& status,
                                     bool refused) {
  if (robot < 0 || robot >= static_cast<int>(wheel_counts_.size()) || robot >= kMaxLoggedRobots) return;
  Last& last = last_[static_cast<std::size_t>(robot)];
  mask_ |= std::uint64_t{1} << robot;
  const int wheels = std::min(wheel_counts_[static_cast<std::size_t>(robot)], kMaxDutyWheels);
  for (int w = 0; w < wheels; ++w) {
    const std::int32_t duty = w < static_cast<int>(duties.size()) ? duties[static_cast<std::size_t>(w)] : 0;
    block_.add_duty_delta(duty - last.duty[static_cast<std::size_t>(w)]);
    last.duty[static_cast<std::size_t>(w)] = duty;
  }
  if (!last.seen || last.kick != kick_speed_mps || last.dribbler != dribbler_on || last.lag != output_tick_lag ||
      last.refused != refused || !same_health(last.status, status)) {
    proto::log::OutputExtra& extra = next_extra();
    extra.set_tick_offset(block_.ticks());
    extra.set_robot(static_cast<std::uint32_t>(robot));
    extra.set_kick_speed_mps(kick_speed_mps);
    extra.set_dribbler_on(dribbler_on);
    extra.set_output_tick_lag(output_tick_lag);
    extra.set_refused(refused);
    extra.mutable_wheel_health()->CopyFrom(status.wheel_health());
    if (status.has_capability()) {
      *extra.mutable_capability() = status.capability();
    } else if (extra.has_capability()) {
      extra.clear_capability();
    }
    last.seen = true;
    last.kick = kick_speed_mps;
    last.dribbler = dribbler_on;
    last.lag = output_tick_lag;
    last.refused = refused;
    copy_health(status, &last.status);
  }
}

void ControlBlockEncoder::end_tick() {
  block_.add_received(mask_);
  block_.set_ticks(block_.ticks() + 1);
  in_tick_ = false;
}

const proto::log::ControlBlock& ControlBlockEncoder::block() {
  if (in_tick_) end_tick();
  return block_;
}

proto::log::OutputExtra& ControlBlockEncoder::next_extra() {
  if (spare_extras_.empty()) return *block_.add_extras();
  proto::log::OutputExtra* extra = spare_extras_.back().release();
  spare_extras_.pop_back();
  block_.mutable_extras()->AddAllocated(extra);  // every field is set by the caller
  return *extra;
}

void ControlBlockEncoder::restart() {
  if (in_tick_) end_tick();
  // The extras are kept for the next block: clearing them would delete their capability
  // messages (proto3), and the next block would allocate them again.
  while (block_.extras_size() > 0) spare_extras_.emplace_back(block_.mutable_extras()->ReleaseLast());
  block_.Clear();  // repeated fields keep their capacity
}

proto::log::ControlBlock ControlBlockEncoder::take() {
  if (in_tick_) end_tick();
  proto::log::ControlBlock out;
  out.Swap(&block_);
  // The next block is about as large: reserve now, so the ticks that fill it do not
  // reallocate as it grows.
  block_.mutable_received()->Reserve(out.received_size());
  block_.mutable_duty_delta()->Reserve(out.duty_delta_size());
  return out;
}

ControlBlockDecoder::ControlBlockDecoder(std::vector<int> wheel_counts)
    : wheel_counts_(std::move(wheel_counts)), answers_(wheel_counts_.size()) {}

Status ControlBlockDecoder::load(const proto::log::ControlBlock& block) {
  if (static_cast<std::uint64_t>(block.received_size()) != block.ticks()) {
    return Error{"control block at tick " + std::to_string(block.first_tick()) + ": " + std::to_string(block.ticks()) +
                 " ticks but " + std::to_string(block.received_size()) + " answer masks"};
  }
  if (loaded_any_ && block.first_tick() != expected_first_) {
    return Error{"control block starts at tick " + std::to_string(block.first_tick()) + "; tick " +
                 std::to_string(expected_first_) + " was expected next"};
  }
  std::size_t duties = 0;
  for (std::uint64_t mask : block.received()) {
    for (std::size_t r = 0; r < wheel_counts_.size() && r < kMaxLoggedRobots; ++r) {
      if (((mask >> r) & 1u) != 0) duties += static_cast<std::size_t>(std::min(wheel_counts_[r], kMaxDutyWheels));
    }
    if (wheel_counts_.size() < kMaxLoggedRobots && (mask >> wheel_counts_.size()) != 0) {
      return Error{"control block at tick " + std::to_string(block.first_tick()) + ": an answer from a robot the header does not have"};
    }
  }
  if (duties != static_cast<std::size_t>(block.duty_delta_size())) {
    return Error{"control block at tick " + std::to_string(block.first_tick()) + ": " +
                 std::to_string(block.duty_delta_size()) + " duties where the answer masks need " + std::to_string(duties)};
  }
  for (const proto::log::OutputExtra& extra : block.extras()) {
    if (extra.robot() >= wheel_counts_.size() || extra.tick_offset() >= block.ticks()) {
      return Error{"control block at tick " + std::to_string(block.first_tick()) + ": an extra for robot " +
                   std::to_string(extra.robot()) + " at offset " + std::to_string(extra.tick_offset()) + " is out of range"};
    }
    // The same bounds as on the link: a log is outside input too.
    proto::AgentStatus status;
    status.mutable_wheel_health()->CopyFrom(extra.wheel_health());
    if (extra.has_capability()) *status.mutable_capability() = extra.capability();
    const char* problem = proto::agent_status_problem(status, wheel_counts_[extra.robot()]);
    if (problem == nullptr && !std::isfinite(extra.kick_speed_mps())) problem = "kick_speed_mps is not finite";
    if (problem != nullptr) {
      return Error{"control block at tick " + std::to_string(block.first_tick()) + ": the answer of robot " +
                   std::to_string(extra.robot()) + " at offset " + std::to_string(extra.tick_offset()) + ": " + problem};
    }
  }
  block_ = block;
  first_tick_ = block.first_tick();
  ticks_ = block.ticks();
  next_ = 0;
  duty_at_ = 0;
  extra_at_ = 0;
  loaded_any_ = true;
  expected_first_ = first_tick_ + ticks_;
  return Status::success();
}

void ControlBlockDecoder::advance() {
  if (next_ >= ticks_) return;
  mask_ = block_.received(static_cast<int>(next_));
  for (std::size_t r = 0; r < wheel_counts_.size() && r < kMaxLoggedRobots; ++r) {
    if (((mask_ >> r) & 1u) == 0) continue;
    LoggedAnswer& answer = answers_[r];
    const int wheels = std::min(wheel_counts_[r], kMaxDutyWheels);
    for (int w = 0; w < wheels; ++w) answer.duty[static_cast<std::size_t>(w)] += block_.duty_delta(duty_at_++);
  }
  while (extra_at_ < block_.extras_size() && block_.extras(extra_at_).tick_offset() == next_) {
    const proto::log::OutputExtra& extra = block_.extras(extra_at_++);
    LoggedAnswer& answer = answers_[extra.robot()];
    answer.kick_speed_mps = extra.kick_speed_mps();
    answer.dribbler_on = extra.dribbler_on();
    answer.output_tick_lag = extra.output_tick_lag();
    answer.refused = extra.refused();
    answer.status.mutable_wheel_health()->CopyFrom(extra.wheel_health());
    if (extra.has_capability()) {
      *answer.status.mutable_capability() = extra.capability();
    } else {
      answer.status.clear_capability();
    }
  }
  ++next_;
}

}  // namespace omni::replay
