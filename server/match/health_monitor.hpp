#pragma once
// The degraded-robot monitor (DESIGN.md "Health monitor"): classifies every robot from
// its agent's status and from the server's own observation (commanded against actual
// motion, as a vision-based team would), and adapts the high-level commands: speed and
// acceleration scaled to what the remaining motors deliver, motions a
// non-omnidirectional robot cannot make turned into ones it can, an unresponsive robot
// stopped and taken out of play. Every change is an event with its time and reason.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "field/world.hpp"
#include "proto/agent_link.pb.h"
#include "server/match/referee.hpp"
#include "server/runtime/scenario.hpp"
#include "strategy/strategy.hpp"

namespace omni::server {

struct HealthMonitorConfig {
  double unresponsive_s = 0.25;       ///< sim time without an answer ⇒ unresponsive
  int max_consecutive_missed = 0;     ///< lockstep: this many missed deadlines in a row ⇒ unresponsive (0: off)
  double slip_hold_s = 1.0;           ///< a robot stays "slipping" until this long without a slip report
  double stuck_s = 2.0;               ///< commanded but not moving this long ⇒ degraded (observed)
  double max_speed_mps = 3.0;         ///< a healthy robot's limit; degraded ones get speed_scale × this
  double max_acceleration_mps2 = 3.0;
};

/// One robot's record.
struct RobotHealthRecord {
  strategy::RobotHealth state = strategy::RobotHealth::healthy;
  std::string reason;
  double speed_scale = 1.0;
  bool omnidirectional = true;
  kinematics::BodyBasis achievable = kinematics::BodyBasis::Identity(3, 3);  ///< in (vx, vy, R·ω), the robot's own R
  double contact_radius_m = 0.0;  ///< that R (from the robot's spec, at each observe)
  bool removed = false;     ///< taken out of play
  double removed_at_s = -1.0;  ///< when it was last taken out (sim time)
  double max_commanded_speed_mps_since_change = 0.0;
  struct Change {
    double time_s;
    strategy::RobotHealth state;
    std::string reason;
  };
  std::vector<Change> history;
};

class HealthMonitor {
 public:
  HealthMonitor(HealthMonitorConfig config, std::vector<TeamColor> team, std::vector<int> number);

  /// Classifies each robot from its last answer (status) and when it came (sim time).
  /// Takes unresponsive robots out of play (a take-out request: the link releases the
  /// agent too): silent
  /// for unresponsive_s, max_consecutive_missed deadlines missed in a row, or given up by
  /// the link (`link_given_up[i]` non-empty: its reason, e.g. persistently slow answers).
  /// A robot taken out whose agent answers again (a fresh agent registered for it) is
  /// put back at the next stoppage (`stoppage`: play is stopped), on its own half of the
  /// touch line at the halfway line, as a substitute comes on.
  void observe(const field::World& world, Requests& requests, std::span<const proto::WheelOutput> outputs,
               std::span<const double> last_answer_time_s, std::span<const std::uint64_t> consecutive_missed,
               std::span<const HighLevelCommand> commanded, std::span<const std::string> link_given_up = {},
               bool stoppage = false);

  /// Where robot i comes back on: its own half, on the touch line (−y side) near the
  /// halfway line, facing into the field.
  static field::Pose entry_pose(const field::World& world, int robot, TeamColor team, int number);

  /// Adapts robot i's command (frame R) to what it can do; `previous` is the last
  /// adapted command (for acceleration limits over dt_s).
  HighLevelCommand adapt(int robot, const HighLevelCommand& wanted, const HighLevelCommand& previous, double dt_s,
                         const field::RobotState& state);

  const std::vector<RobotHealthRecord>& records() const { return records_; }
  std::vector<MatchEvent> take_events();

 private:
  // Records a change of state or reason (nothing happens, and nothing is allocated, when
  // both are as before).
  void change(int robot, strategy::RobotHealth state, std::string_view reason, double time_s);

  // A non-omnidirectional robot's manoeuvre towards where it should go: it drives along
  // the one direction it can translate in without turning; when that points too far off,
  // it stops (its uncontrolled motion left to die away), turns, then drives again.
  enum class Manoeuvre : std::uint8_t { drive, stop, turn };
  HighLevelCommand manoeuvre(int robot, const HighLevelCommand& wanted, const field::RobotState& state);

  HealthMonitorConfig config_;
  std::vector<TeamColor> team_;
  std::vector<int> number_;
  std::vector<RobotHealthRecord> records_;
  std::vector<double> last_slip_s_;
  std::vector<double> not_moving_since_s_;  // −1: moving as commanded
  std::vector<Manoeuvre> manoeuvre_;
  std::vector<double> stop_since_s_;  // when the current stop began
  double observed_s_ = 0.0;  // sim time of the last observe
  std::vector<MatchEvent> events_;
};

}  // namespace omni::server
