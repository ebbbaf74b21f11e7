#pragma once
// The host of one team's strategy: owns the plug-in, enforces its lifecycle, times each
// tick, mirrors the field for the team that plays towards −x, turns target poses into
// velocities with acceleration limits, and turns an exception, a timeout or a bad
// command (NaN, infinite, absurdly fast) into a safe stop for the team and an error
// record. The match goes on.

#include <memory>
#include <string>
#include <vector>

#include "strategy/strategy.hpp"

namespace omni::strategy {

struct HostLimits {
  double max_speed_mps = 3.0;              ///< faster target-pose motion is capped
  double max_acceleration_mps2 = 3.0;      ///< target-pose velocity changes at most this fast
  double max_angular_speed_radps = 6.0;
  double absurd_speed_mps = 10.0;          ///< a command beyond this is an error
  double absurd_angular_speed_radps = 60.0;
  double absurd_kick_mps = 20.0;
  double tick_budget_s = 0.050;            ///< a tick slower than this (wall time) is a timeout
};

/// A strategy error, for the event log.
struct StrategyError {
  double time_s = 0.0;
  std::string message;
};

class StrategyHost {
 public:
  /// plays_towards_positive_x: this team attacks the goal at +x in the field frame.
  StrategyHost(std::unique_ptr<Strategy> strategy, TeamInfo info, bool plays_towards_positive_x,
               HostLimits limits = {});

  /// The snapshot in field frame; returns one order per robot (frame R). Errors are
  /// recorded and answered with a safe stop for the whole team.
  const std::vector<RobotOrder>& tick(const WorldSnapshot& field_snapshot, double vision_period_s);

  const std::vector<StrategyError>& errors() const { return errors_; }
  /// Errors not yet taken by the caller (for event logs), then cleared.
  std::vector<StrategyError> take_new_errors();
  const std::string& team() const { return info_.team; }
  double last_tick_wall_s() const { return last_tick_wall_s_; }

 private:
  // The snapshot in the team frame, into team_snapshot_ (its storage is kept).
  void to_team_frame(const WorldSnapshot& field);
  bool validate(const Command& command, std::string* problem) const;
  RobotOrder order_for(const Command& command, const OwnRobotView& robot_team, std::size_t index, double dt_s);
  void fail(double time_s, const std::string& message);

  std::unique_ptr<Strategy> strategy_;
  TeamInfo info_;
  bool positive_;
  HostLimits limits_;
  WorldSnapshot team_snapshot_;
  std::vector<Command> commands_;
  std::vector<RobotOrder> orders_;
  std::vector<std::pair<double, double>> last_target_velocity_team_;  // per robot, for acceleration limits
  std::vector<StrategyError> errors_;
  std::size_t reported_errors_ = 0;
  double last_tick_wall_s_ = 0.0;
};

}  // namespace omni::strategy
