#pragma once
// The server's control loop: at every control tick, build each robot's ControlTick
// (command + sensors), exchange with the agents, apply their wheel outputs, step the
// physics. Phases: command (at vision rate) → sense → exchange → actuate → step. Each
// tick fills one TickRecord that the observers read (server/runtime/tick_record.hpp).

#include <cstdint>
#include <memory>
#include <vector>

#include "core/sim_time.hpp"
#include "field/world.hpp"
#include "proto/agent_link.pb.h"
#include "server/runtime/agent_link.hpp"
#include "server/runtime/scenario.hpp"
#include "server/runtime/tick_record.hpp"

namespace omni::server {

struct TickLoopConfig {
  ControlPeriod control_period = ControlPeriod::one_millisecond();  ///< one exchange with every agent per period
  double vision_period_s = 1.0 / 60;  ///< command rate (rounded to whole control ticks)
  /// Errors: the period is not a whole number of physics steps; vision faster than control.
  Status validate(double physics_step_s) const;
};

/// Per-robot link statistics.
struct LinkStats {
  std::uint64_t answered = 0;  ///< ticks answered in time
  std::uint64_t missing = 0;   ///< ticks with no answer in time (the last voltages stay)
  std::uint64_t motor_timeouts = 0;  ///< times the world's drivers cut the motors (no command for their timeout)
};

class TickLoop {
 public:
  /// world, link and scenario must outlive the loop. Errors: a bad config.
  static Result<TickLoop> create(field::World& world, AgentLink& link, Scenario& scenario, const TickLoopConfig& config);

  /// Adds an observer (it must outlive the loop); observers are called in the order added.
  void observe(TickObserver& observer) { observers_.push_back(&observer); }
  /// Adds an outside input (it must outlive the loop), drained at each command phase
  /// before the scenario decides, in the order added.
  void take_requests_from(RequestSource& source) { sources_.push_back(&source); }

  /// Runs one control tick.
  void tick();
  /// Runs until the scenario finishes, an observer halts, or max_sim_s of sim time has passed.
  void run(double max_sim_s);

  std::uint64_t control_tick() const { return tick_; }
  const TickLoopConfig& config() const { return config_; }
  /// The link the loop exchanges over (the clock waits in it between realtime ticks).
  AgentLink& link() const { return link_; }
  /// True once the scenario has nothing more to do or an observer ended the run.
  bool finished() const;
  /// True when an observer ended the run (not the scenario).
  bool halted() const;
  const std::vector<LinkStats>& stats() const { return stats_; }
  /// The last answer from each robot (its status).
  const std::vector<proto::WheelOutput>& outputs() const { return outputs_; }

 private:
  TickLoop(field::World& world, AgentLink& link, Scenario& scenario, const TickLoopConfig& config, int steps_per_tick);

  field::World& world_;
  AgentLink& link_;
  Scenario& scenario_;
  TickLoopConfig config_;
  int steps_per_tick_;
  int ticks_per_vision_;
  std::uint64_t tick_ = 0;
  std::uint64_t command_issued_tick_ = 0;
  std::vector<HighLevelCommand> commands_;
  std::vector<proto::ControlTick> ticks_;
  std::vector<proto::WheelOutput> outputs_;
  std::unique_ptr<bool[]> received_;  // per robot (std::vector<bool> cannot be a span)
  std::vector<OutputFate> fates_;
  std::vector<LinkStats> stats_;
  std::vector<std::uint64_t> applied_output_tick_plus_one_;
  std::vector<double> last_answer_time_s_;
  std::vector<std::uint64_t> consecutive_missed_;
  std::span<const std::string> given_up_;  // the link's, as read at the last vision tick
  std::unique_ptr<Requests> requests_;  // points at world_ and link_: stable across moves
  std::vector<TickObserver*> observers_;
  std::vector<RequestSource*> sources_;
  std::vector<field::FieldEvent> field_events_;  // of this tick's steps (storage reused)
};

}  // namespace omni::server
