#pragma once
// The strategy plug-in interface: plain value types only — no Box2D, sockets, clocks or
// globals. A strategy is configured once, then at every vision tick it reads an immutable
// snapshot of the world and fills one command per robot of its team.
//
// Team frame: every snapshot is given as if the team defends the goal at −x and attacks
// the goal at +x (the host mirrors the field for the team playing the other way), so a
// strategy never needs to know its side. Units are SI; angles counter-clockwise.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace omni::strategy {

enum class GameState : std::uint8_t {
  stopped,    ///< everybody stands still (before a restart, after the final whistle)
  kickoff,    ///< the kicking team may touch the ball, starting in the centre
  running,
  free_kick,  ///< the kicking team takes it; the others keep 0.5 m from the ball
};

/// What reaches a robot: a velocity in its frame R, kicker and dribbler — what a
/// strategy's command becomes after the host, and what the server sends the agent.
struct RobotOrder {
  double vx_mps = 0.0;
  double vy_mps = 0.0;
  double omega_radps = 0.0;
  double kick_speed_mps = 0.0;
  bool dribbler_on = false;
  bool operator==(const RobotOrder&) const = default;
};

/// What the health monitor knows about a robot of the team (DESIGN.md "Health monitor").
enum class RobotHealth : std::uint8_t { healthy, slipping, degraded, non_omnidirectional, unresponsive };

/// "healthy", "slipping", "degraded", "non_omnidirectional", "unresponsive".
const char* to_string(RobotHealth health);

struct RobotView {
  int number = 0;
  bool present = true;  ///< false: out of play (removed by the referee or the monitor)
  double x_m = 0.0;     ///< team frame
  double y_m = 0.0;
  double orientation_rad = 0.0;  ///< angle of the robot's forward axis, team frame
  double vx_team_mps = 0.0;      ///< team frame
  double vy_team_mps = 0.0;
  double omega_radps = 0.0;
};

struct OwnRobotView : RobotView {
  RobotHealth health = RobotHealth::healthy;
  double speed_scale = 1.0;     ///< share of its healthy force it can still exert (weakest direction)
  bool omnidirectional = true;
};

struct BallView {
  double x_m = 0.0;
  double y_m = 0.0;
  double vx_mps = 0.0;
  double vy_mps = 0.0;
};

struct FieldView {
  double length_m = 9.0;
  double width_m = 6.0;
  double goal_width_m = 1.0;
  double defense_area_depth_m = 1.0;
  double defense_area_width_m = 2.0;
  double robot_radius_m = 0.09;
  double ball_radius_m = 0.0215;
};

/// The world as a strategy sees it at one vision tick.
struct WorldSnapshot {
  double time_s = 0.0;
  GameState state = GameState::stopped;
  bool we_kick = false;  ///< for kickoff and free kick: it is our restart
  int our_goals = 0;
  int their_goals = 0;
  FieldView field;
  BallView ball;
  std::vector<OwnRobotView> ours;   ///< in a fixed order; commands[i] is for ours[i]
  std::vector<RobotView> theirs;
};

/// One robot's command: a body velocity in its own frame R, or a target pose the host
/// drives it to (with acceleration limits); plus kicker and dribbler.
struct Command {
  enum class Mode : std::uint8_t { velocity, target_pose };
  Mode mode = Mode::velocity;
  double vx_robot_mps = 0.0;  ///< velocity mode: frame R (x to the robot's right, y forward)
  double vy_robot_mps = 0.0;
  double omega_radps = 0.0;
  double target_x_m = 0.0;  ///< target-pose mode: team frame
  double target_y_m = 0.0;
  double target_orientation_rad = 0.0;
  double max_speed_mps = 2.0;  ///< target-pose mode: cruise speed
  double kick_speed_mps = 0.0;  ///< > 0 arms the kicker
  bool dribbler_on = false;

  static Command stop() { return {}; }
  static Command go_to(double x_m, double y_m, double orientation_rad, double max_speed_mps = 2.0) {
    Command c;
    c.mode = Mode::target_pose;
    c.target_x_m = x_m;
    c.target_y_m = y_m;
    c.target_orientation_rad = orientation_rad;
    c.max_speed_mps = max_speed_mps;
    return c;
  }
};

/// Told once, before the first tick.
struct TeamInfo {
  std::string team;   ///< "blue" or "yellow"
  int robots = 0;     ///< size of WorldSnapshot::ours
  std::uint64_t seed = 0;  ///< for strategies that randomise: use this, not a clock
};

class Strategy {
 public:
  virtual ~Strategy() = default;
  virtual void configure(const TeamInfo& info) { (void)info; }
  /// Fills commands[i] for snapshot.ours[i] (commands arrive as Command::stop()). May throw;
  /// the host turns that into a safe stop.
  virtual void tick(const WorldSnapshot& snapshot, std::span<Command> commands) = 0;
};

}  // namespace omni::strategy
