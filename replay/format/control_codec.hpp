#pragma once
// The agents' outputs in the log, one ControlBlock per vision period: for every control
// tick, which robots answered, their PWM duties (difference to the robot's previous
// duty) and, when it changed, the rest of the answer that matters to the server (kick,
// dribbler, how old the answer was, the wheel health and capability the monitor reads).
// This is what a re-simulation feeds to the match runtime instead of live agents.

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "core/result.hpp"
#include "proto/agent_link.pb.h"
#include "proto/match_log.pb.h"

namespace omni::replay {

inline constexpr int kMaxLoggedRobots = 64;  ///< received flags are one 64-bit mask per tick
inline constexpr int kMaxDutyWheels = 8;

/// One robot's answer as the log keeps it.
struct LoggedAnswer {
  std::array<std::int32_t, kMaxDutyWheels> duty{};
  double kick_speed_mps = 0.0;
  bool dribbler_on = false;
  std::uint64_t output_tick_lag = 0;
  bool refused = false;
  proto::AgentStatus status;  ///< wheel_health and capability only
};

class ControlBlockEncoder {
 public:
  /// wheel_counts: per robot (at most kMaxLoggedRobots robots).
  explicit ControlBlockEncoder(std::vector<int> wheel_counts);

  void begin_tick(std::uint64_t tick);
  /// Robot answered this tick. `duties` has one entry per wheel of the robot.
  void add_answer(int robot, std::span<const std::int32_t> duties, double kick_speed_mps, bool dribbler_on,
                  std::uint64_t output_tick_lag, const proto::AgentStatus& status, bool refused);
  bool empty() const { return block_.ticks() == 0; }
  /// The block so far (and a fresh one begins).
  proto::log::ControlBlock take();
  /// The block so far, ended at the current tick; restart() then begins a fresh one in
  /// the same storage (so that recording allocates nothing once warm).
  const proto::log::ControlBlock& block();
  void restart();

 private:
  struct Last {
    std::array<std::int32_t, kMaxDutyWheels> duty{};
    double kick = 0.0;
    bool dribbler = false;
    std::uint64_t lag = 0;
    bool refused = false;
    bool seen = false;
    proto::AgentStatus status;
  };
  std::vector<int> wheel_counts_;
  std::vector<Last> last_;
  proto::log::ControlBlock block_;
  std::uint64_t mask_ = 0;
  bool in_tick_ = false;
  std::vector<std::int32_t> pending_duties_;  // this tick's, in robot order
  std::vector<std::unique_ptr<proto::log::OutputExtra>> spare_extras_;  // from earlier blocks, for reuse
  void end_tick();
  proto::log::OutputExtra& next_extra();
};

class ControlBlockDecoder {
 public:
  explicit ControlBlockDecoder(std::vector<int> wheel_counts);

  /// Takes the next block. Errors: its first tick does not follow the previous block's
  /// last, or its numbers do not match its flags.
  Status load(const proto::log::ControlBlock& block);
  /// True while the loaded block has ticks left.
  bool has_tick() const { return next_ < ticks_; }
  /// The tick about to be read.
  std::uint64_t tick() const { return first_tick_ + next_; }
  /// Advances one tick: after it, received(r) and answer(r) describe that tick.
  void advance();
  bool received(int robot) const { return ((mask_ >> robot) & 1u) != 0; }
  const LoggedAnswer& answer(int robot) const { return answers_[static_cast<std::size_t>(robot)]; }

 private:
  std::vector<int> wheel_counts_;
  std::vector<LoggedAnswer> answers_;
  proto::log::ControlBlock block_;
  std::uint64_t first_tick_ = 0;
  std::uint64_t ticks_ = 0;
  std::uint64_t next_ = 0;
  std::uint64_t mask_ = 0;
  int duty_at_ = 0;
  int extra_at_ = 0;
  bool loaded_any_ = false;
  std::uint64_t expected_first_ = 0;
};

}  // namespace omni::replay
