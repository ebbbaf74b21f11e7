#pragma once
// A match: two strategies (one per team, each in its host), the referee and the health
// monitor, as the tick loop's command source at vision rate. Phases each vision tick:
// referee → monitor (both through the tick's requests) → snapshots → strategies →
// adaptation → commands.

#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "field/world.hpp"
#include "server/match/health_monitor.hpp"
#include "server/match/referee.hpp"
#include "server/runtime/scenario.hpp"
#include "strategy/host.hpp"

namespace omni::server {

/// The strategy name of a team played by outside software.
inline constexpr const char* kExternalStrategy = "external";

struct MatchConfig {
  int robots_per_team = 6;
  std::string blue = "basic";
  std::string yellow = "formation";
  RefereeConfig referee{};
  HealthMonitorConfig monitor{};
  std::uint64_t seed = 1;
  bool print_events = false;  ///< also print every event to stderr as it happens
  /// Vision as the strategies see it: seeded Gaussian noise on every position [m] and
  /// orientation [rad], and a latency in whole vision frames (1/60 s each).
  double vision_noise_m = 0.0;
  double vision_noise_rad = 0.0;
  int vision_latency_frames = 0;
};

/// The world for a match: 2 × robots_per_team default robots (blue first, then yellow),
/// on a Division B (or A) field.
field::WorldSpec match_world(int robots_per_team, bool division_a, std::uint64_t seed);

/// Makes a team's strategy from its name. The default: strategy::make_strategy (built-ins
/// and plug-ins); the run adds "external" (a team played by outside software).
using StrategyFactory =
    std::function<Result<std::unique_ptr<strategy::Strategy>>(const std::string& name, TeamColor team)>;

class Match final : public Scenario {
 public:
  /// Errors: unknown strategy names, a world that does not hold 2 × robots_per_team robots.
  static Result<std::unique_ptr<Match>> create(const MatchConfig& config, const field::World& world,
                                               const StrategyFactory& factory = {});

  void command(const field::World& world, const ScenarioContext& context, Requests& requests,
               std::span<HighLevelCommand> commands) override;
  bool finished() const override { return referee_.finished(); }

  const Referee& referee() const { return referee_; }
  /// An outside game controller's call (a match whose referee config is external).
  void follow_referee(const RefereeCall& call, double now_s) { referee_.follow(call, now_s); }
  const HealthMonitor& monitor() const { return monitor_; }
  const std::vector<MatchEvent>& events() const { return events_; }
  TeamColor team_of(int robot) const { return team_[static_cast<std::size_t>(robot)]; }
  int number_of(int robot) const { return number_[static_cast<std::size_t>(robot)]; }
  const std::string& strategy_name(TeamColor team) const { return team == TeamColor::blue ? config_.blue : config_.yellow; }

  /// Re-simulating a log: the team's orders are the log's (set_replayed_order), its strategy
  /// is not run. A team played by outside software has its orders recorded, as
  /// outside_order events each time one changes, so that its match can be re-simulated.
  void replay_orders_of(TeamColor team) { replayed_[team == TeamColor::blue ? 0 : 1] = true; }
  /// The order for the team's robot `number` from now on (an outside_order event's).
  /// Errors: no such robot.
  Status set_replayed_order(TeamColor team, int number, const strategy::RobotOrder& order);

 private:
  Match(const MatchConfig& config, std::vector<TeamColor> team, std::vector<int> number,
        std::unique_ptr<strategy::StrategyHost> blue, std::unique_ptr<strategy::StrategyHost> yellow);
  // The team's view of the world, built in storage kept from one vision tick to the next.
  const strategy::WorldSnapshot& snapshot(const field::World& world, TeamColor team);
  void record(std::vector<MatchEvent> events, Requests& requests);
  // An outside_order event for each of the team's orders that changed.
  void record_outside_orders(TeamColor team, const std::vector<strategy::RobotOrder>& orders, double now_s, Requests& requests);

  MatchConfig config_;
  std::vector<TeamColor> team_;
  std::vector<int> number_;
  Referee referee_;
  HealthMonitor monitor_;
  std::unique_ptr<strategy::StrategyHost> blue_;
  std::unique_ptr<strategy::StrategyHost> yellow_;
  std::vector<HighLevelCommand> previous_;
  struct Frame {  // what vision saw at one vision tick, with its noise
    std::vector<field::Pose> poses;
    std::vector<field::Vec2> velocities;
    field::Vec2 ball;
    field::Vec2 ball_velocity;
  };
  void capture(const field::World& world);
  std::vector<Frame> frames_;  // ring of vision_latency_frames + 1
  std::size_t newest_ = 0;
  std::size_t captured_ = 0;
  std::mt19937_64 vision_rng_;
  std::vector<MatchEvent> events_;
  strategy::WorldSnapshot snapshots_[2];  // blue's, yellow's
  bool replayed_[2] = {false, false};     // blue's, yellow's orders come from a log
  std::vector<strategy::RobotOrder> replayed_orders_[2];
  std::vector<std::optional<strategy::RobotOrder>> recorded_orders_[2];  // an outside team's, as last recorded
  double robot_radius_m_ = 0.0;           // the widest chassis on the field, as the strategies see robots
};

}  // namespace omni::server
