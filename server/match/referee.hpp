#pragma once
// The match's referee: kick-off, goals and the restart after them, ball out of the field
// (placement and a free kick for the other team), no progress (a dropped ball), robots
// off the field put back, halves and the final whistle. It acts on the world the way a
// human referee and ball boy would — it stops play, places ball and robots, restarts —
// through the tick's requests (it never edits the world itself).

#include <cstdint>
#include <string>
#include <vector>

#include "field/world.hpp"
#include "server/runtime/event.hpp"
#include "server/runtime/tick_record.hpp"
#include "strategy/strategy.hpp"

namespace omni::server {

enum class TeamColor : std::uint8_t { blue, yellow };
const char* to_string(TeamColor team);

struct RefereeConfig {
  double half_s = 60.0;              ///< length of each half [s of sim time]
  double kickoff_timeout_s = 3.0;    ///< a kick-off not taken by then: play on
  double free_kick_timeout_s = 4.0;
  double no_progress_s = 8.0;        ///< ball not moving that long in play: drop it
  double restart_pause_s = 0.5;      ///< stopped before each restart
  /// Follow an outside game controller (Referee::follow) instead of deciding: no goals,
  /// restarts, placements or halves of its own.
  bool external = false;
};

/// What an outside game controller says, as the match plays it.
struct RefereeCall {
  strategy::GameState state = strategy::GameState::stopped;
  TeamColor kicking = TeamColor::blue;  ///< for kickoff and free_kick
  int blue_goals = 0;
  int yellow_goals = 0;
  bool finished = false;  ///< the game is over (stage POST_GAME)
};

/// The event that records an outside game controller's call (EventKind::referee_call).
MatchEvent referee_call_event(const RefereeCall& call, double time_s);
/// The call such an event records. Errors: not a referee_call, or values out of range.
Result<RefereeCall> referee_call_of(const MatchEvent& event);

class Referee {
 public:
  /// robot_team[i], robot_number[i]: who robot i of the world is. Blue defends −x.
  Referee(RefereeConfig config, std::vector<TeamColor> robot_team, std::vector<int> robot_number);

  /// At each vision tick, before commands are decided. Asks for ball and robot placements
  /// as needed.
  void update(const field::World& world, Requests& requests);

  strategy::GameState state() const { return state_; }
  TeamColor kicking_team() const { return kicking_; }
  /// While stopped: the state play resumes in (kickoff or free_kick), and when [s].
  strategy::GameState upcoming() const { return after_pause_; }
  double resumes_at_s() const { return pause_until_s_; }
  /// Since when the current state holds [s of sim time].
  double state_since_s() const { return state_since_s_; }
  int half() const { return half_; }
  const RefereeConfig& config() const { return config_; }
  int goals(TeamColor team) const { return team == TeamColor::blue ? blue_goals_ : yellow_goals_; }
  bool finished() const { return finished_; }
  /// With config.external: play as the outside game controller says from now on. A goal
  /// (a score that went up) and the end are events, as the built-in referee's are.
  void follow(const RefereeCall& call, double now_s);

  /// Events since the last call (moved out).
  std::vector<MatchEvent> take_events();
  const std::vector<MatchEvent>& goals_scored() const { return goal_events_; }

 private:
  void start_kickoff(const field::World& world, Requests& requests, TeamColor team);
  void start_free_kick(const field::World& world, Requests& requests, TeamColor team, field::Vec2 spot,
                       const std::string& reason);
  void place_robots_for_kickoff(const field::World& world, Requests& requests);
  void event(double time_s, EventKind kind, const std::string& team, int robot, const std::string& detail);

  RefereeConfig config_;
  std::vector<TeamColor> team_;
  std::vector<int> number_;
  strategy::GameState state_ = strategy::GameState::stopped;
  TeamColor kicking_ = TeamColor::blue;
  double state_since_s_ = 0.0;
  double pause_until_s_ = -1.0;
  strategy::GameState after_pause_ = strategy::GameState::kickoff;
  field::Vec2 restart_spot_{};
  int blue_goals_ = 0;
  int yellow_goals_ = 0;
  int half_ = 1;
  bool finished_ = false;
  bool started_ = false;
  int last_touch_ = -1;  ///< robot index
  field::Vec2 progress_spot_{};
  double progress_since_s_ = 0.0;
  std::vector<MatchEvent> events_;
  std::vector<MatchEvent> goal_events_;
};

}  // namespace omni::server
