#include "server/match/match.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "strategy/plugin_loader.hpp"

namespace omni::server {

field::WorldSpec match_world(int robots_per_team, bool division_a, std::uint64_t seed) {
  field::WorldSpec spec;
  spec.seed = seed;
  if (division_a) spec.field = field::FieldSpec::division_a();
  for (int i = 0; i < 2 * robots_per_team; ++i) {
    // Start spread along the touch line; the referee places everybody for the kick-off.
    const double side = i < robots_per_team ? -1.0 : 1.0;
    spec.robots.push_back({field::RobotSpec{}, {side * (0.5 + 0.4 * (i % robots_per_team)), -spec.field.width_m / 2 + 0.2,
                                                 side < 0 ? 0.0 : std::numbers::pi},
                           true});
  }
  return spec;
}

Result<std::unique_ptr<Match>> Match::create(const MatchConfig& config, const field::World& world,
                                             const StrategyFactory& factory) {
  if (world.robot_count() != 2 * config.robots_per_team) {
    return Error{"match: the world has " + std::to_string(world.robot_count()) + " robots, not 2 × " +
                 std::to_string(config.robots_per_team)};
  }
  std::vector<TeamColor> team;
  std::vector<int> number;
  for (int i = 0; i < world.robot_count(); ++i) {
    team.push_back(i < config.robots_per_team ? TeamColor::blue : TeamColor::yellow);
    number.push_back(i % config.robots_per_team);
  }
  const auto make = [&](const std::string& name, TeamColor color) {
    return factory ? factory(name, color) : strategy::make_strategy(name);
  };
  auto blue = make(config.blue, TeamColor::blue);
  if (!blue) return Error{"--blue: " + blue.error().message};
  auto yellow = make(config.yellow, TeamColor::yellow);
  if (!yellow) return Error{"--yellow: " + yellow.error().message};
  auto blue_host = std::make_unique<strategy::StrategyHost>(
      std::move(blue).value(), strategy::TeamInfo{"blue", config.robots_per_team, config.seed * 2 + 1}, true);
  auto yellow_host = std::make_unique<strategy::StrategyHost>(
      std::move(yellow).value(), strategy::TeamInfo{"yellow", config.robots_per_team, config.seed * 2 + 2}, false);
  std::unique_ptr<Match> match(new Match(config, std::move(team), std::move(number), std::move(blue_host),
                                         std::move(yellow_host)));
  for (int i = 0; i < world.robot_count(); ++i) {
    match->robot_radius_m_ = std::max(match->robot_radius_m_, world.robot_spec(i).chassis_radius_m);
  }
  return match;
}

Match::Match(const MatchConfig& config, std::vector<TeamColor> team, std::vector<int> number,
             std::unique_ptr<strategy::StrategyHost> blue, std::unique_ptr<strategy::StrategyHost> yellow)
    : config_(config),
      team_(team),
      number_(number),
      referee_(config.referee, team, number),
      monitor_(config.monitor, team, number),
      blue_(std::move(blue)),
      yellow_(std::move(yellow)) {
  previous_.resize(team_.size());
  frames_.resize(static_cast<std::size_t>(std::max(0, config.vision_latency_frames)) + 1);
  vision_rng_.seed(config.seed * 0x9e3779b97f4a7c15ull + 17);  // its own stream, from the match seed
}

void Match::capture(const field::World& world) {
  newest_ = (newest_ + 1) % frames_.size();
  ++captured_;
  Frame& f = frames_[newest_];
  std::normal_distribution<double> position(0.0, 1.0);
  auto noise = [&](double sigma) { return sigma > 0.0 ? sigma * position(vision_rng_) : 0.0; };
  f.poses.resize(static_cast<std::size_t>(world.robot_count()));
  f.velocities.resize(f.poses.size());
  for (int i = 0; i < world.robot_count(); ++i) {
    const field::RobotState& r = world.robot(i);
    f.poses[static_cast<std::size_t>(i)] = {r.pose_field.x_m + noise(config_.vision_noise_m),
                                            r.pose_field.y_m + noise(config_.vision_noise_m),
                                            r.pose_field.orientation_rad + noise(config_.vision_noise_rad)};
    f.velocities[static_cast<std::size_t>(i)] = r.velocity_field;
  }
  const field::BallState b = world.ball();
  f.ball = {b.position_field.x + noise(config_.vision_noise_m), b.position_field.y + noise(config_.vision_noise_m)};
  f.ball_velocity = b.velocity_field;
}

void Match::record(std::vector<MatchEvent> events, Requests& requests) {
  for (MatchEvent& e : events) {
    if (config_.print_events) {
      std::fprintf(stderr, "[%7.2f s] %-13s %s%s%s %s\n", e.time_s, to_string(e.kind), e.team.c_str(),
                   e.robot >= 0 ? " " : "", e.robot >= 0 ? std::to_string(e.robot).c_str() : "", e.detail.c_str());
    }
    requests.report(e);
    events_.push_back(std::move(e));
  }
}

void Match::record_outside_orders(TeamColor team, const std::vector<strategy::RobotOrder>& orders, double now_s,
                                  Requests& requests) {
  std::vector<std::optional<strategy::RobotOrder>>& recorded = recorded_orders_[team == TeamColor::blue ? 0 : 1];
  recorded.resize(orders.size());
  for (std::size_t k = 0; k < orders.size(); ++k) {
    const strategy::RobotOrder& o = orders[k];
    if (recorded[k] == o) continue;  // unchanged (exactly: the log holds every change)
    recorded[k] = o;
    // Straight into the tick's record (the log), not the match's own history: a closed-loop
    // AI changes its orders at every vision tick.
    MatchEvent e;
    e.time_s = now_s;
    e.kind = EventKind::outside_order;
    e.team = to_string(team);
    e.robot = static_cast<int>(k);
    e.values = {o.vx_mps, o.vy_mps, o.omega_radps, o.kick_speed_mps, o.dribbler_on ? 1.0 : 0.0};
    requests.report(std::move(e));
  }
}

Status Match::set_replayed_order(TeamColor team, int number, const strategy::RobotOrder& order) {
  if (number < 0 || number >= config_.robots_per_team) {
    return Error{"robot " + std::to_string(number) + ": the " + to_string(team) + " team has robots 0 … " +
                 std::to_string(config_.robots_per_team - 1)};
  }
  std::vector<strategy::RobotOrder>& orders = replayed_orders_[team == TeamColor::blue ? 0 : 1];
  orders.resize(static_cast<std::size_t>(config_.robots_per_team));
  orders[static_cast<std::size_t>(number)] = order;
  return Status::success();
}

const strategy::WorldSnapshot& Match::snapshot(const field::World& world, TeamColor team) {
  strategy::WorldSnapshot& s = snapshots_[team == TeamColor::blue ? 0 : 1];
  s.ours.clear();
  s.theirs.clear();
  s.time_s = world.time_s();
  s.state = referee_.state();
  s.we_kick = referee_.kicking_team() == team;
  s.our_goals = referee_.goals(team);
  s.their_goals = referee_.goals(team == TeamColor::blue ? TeamColor::yellow : TeamColor::blue);
  const field::FieldSpec& f = world.field();
  s.field = {f.length_m, f.width_m, f.goal_width_m, f.defense_area_depth_m, f.defense_area_width_m, robot_radius_m_,
             world.ball_spec().radius_m};
  // The frame vision delivered `latency` frames ago (the oldest one kept, early on).
  const std::size_t delay = std::min<std::size_t>(frames_.size() - 1, captured_ - 1);
  const Frame& frame = frames_[(newest_ + frames_.size() - delay) % frames_.size()];
  s.ball = {frame.ball.x, frame.ball.y, frame.ball_velocity.x, frame.ball_velocity.y};
  for (int i = 0; i < world.robot_count(); ++i) {
    const field::RobotState& r = world.robot(i);
    const auto k = static_cast<std::size_t>(i);
    strategy::RobotView view;
    view.number = number_[k];
    view.present = r.present && !monitor_.records()[k].removed;
    view.x_m = frame.poses[k].x_m;
    view.y_m = frame.poses[k].y_m;
    view.orientation_rad = frame.poses[k].orientation_rad;
    view.vx_team_mps = frame.velocities[k].x;
    view.vy_team_mps = frame.velocities[k].y;
    view.omega_radps = r.omega_radps;
    if (team_[static_cast<std::size_t>(i)] == team) {
      strategy::OwnRobotView own;
      static_cast<strategy::RobotView&>(own) = view;
      const RobotHealthRecord& record = monitor_.records()[static_cast<std::size_t>(i)];
      own.health = record.state;
      own.speed_scale = record.speed_scale;
      own.omnidirectional = record.omnidirectional;
      s.ours.push_back(own);
    } else {
      s.theirs.push_back(view);
    }
  }
  return s;
}

void Match::command(const field::World& world, const ScenarioContext& context, Requests& requests,
                    std::span<HighLevelCommand> commands) {
  referee_.update(world, requests);
  record(referee_.take_events(), requests);
  monitor_.observe(world, requests, context.outputs, context.last_answer_time_s, context.consecutive_missed, previous_,
                   context.link_given_up, referee_.state() == strategy::GameState::stopped);
  record(monitor_.take_events(), requests);
  capture(world);
  for (strategy::StrategyHost* host : {blue_.get(), yellow_.get()}) {
    const TeamColor team = host == blue_.get() ? TeamColor::blue : TeamColor::yellow;
    const int side = team == TeamColor::blue ? 0 : 1;
    const std::vector<strategy::RobotOrder>& orders =
        replayed_[side] ? replayed_orders_[side] : host->tick(snapshot(world, team), context.vision_period_s);
    for (const strategy::StrategyError& error : host->take_new_errors()) {
      record({{error.time_s, EventKind::strategy_error, to_string(team), -1, error.message}}, requests);
    }
    if (replayed_[side] || strategy_name(team) == kExternalStrategy) record_outside_orders(team, orders, world.time_s(), requests);
    int k = 0;
    for (std::size_t i = 0; i < team_.size(); ++i) {
      if (team_[i] != team) continue;
      const strategy::RobotOrder& o = orders[static_cast<std::size_t>(k++)];
      HighLevelCommand wanted = o;
      if (referee_.state() == strategy::GameState::stopped || referee_.finished()) wanted = {};
      commands[i] = monitor_.adapt(static_cast<int>(i), wanted, previous_[i], context.vision_period_s,
                                   world.robot(static_cast<int>(i)));
      previous_[i] = commands[i];
    }
  }
}

}  // namespace omni::server
