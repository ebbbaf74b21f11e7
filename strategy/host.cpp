#include "strategy/host.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <numbers>

#include "kinematics/frames.hpp"

namespace omni::strategy {
namespace {

constexpr double kHeadingGain_per_s = 6.0;
constexpr double kPositionGain_per_s = 4.0;

bool finite(std::initializer_list<double> values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

void mirror(RobotView& r) {
  r.x_m = -r.x_m;
  r.y_m = -r.y_m;
  r.vx_team_mps = -r.vx_team_mps;
  r.vy_team_mps = -r.vy_team_mps;
  r.orientation_rad = kinematics::wrap_angle(r.orientation_rad + std::numbers::pi);
}

}  // namespace

const char* to_string(RobotHealth health) {
  switch (health) {
    case RobotHealth::healthy: return "healthy";
    case RobotHealth::slipping: return "slipping";
    case RobotHealth::degraded: return "degraded";
    case RobotHealth::non_omnidirectional: return "non_omnidirectional";
    case RobotHealth::unresponsive: return "unresponsive";
  }
  return "unknown";
}

StrategyHost::StrategyHost(std::unique_ptr<Strategy> strategy, TeamInfo info, bool plays_towards_positive_x,
                           HostLimits limits)
    : strategy_(std::move(strategy)), info_(std::move(info)), positive_(plays_towards_positive_x), limits_(limits) {
  commands_.resize(static_cast<std::size_t>(info_.robots));
  orders_.resize(static_cast<std::size_t>(info_.robots));
  last_target_velocity_team_.assign(static_cast<std::size_t>(info_.robots), {0.0, 0.0});
  try {
    strategy_->configure(info_);
  } catch (const std::exception& error) {
    fail(0.0, std::string("configure threw: ") + error.what());
  } catch (...) {
    fail(0.0, "configure threw a non-standard exception");
  }
}

void StrategyHost::to_team_frame(const WorldSnapshot& field) {
  WorldSnapshot& team = team_snapshot_;
  team = field;  // copy-assignment keeps the vectors' storage
  if (positive_) return;
  team.ball.x_m = -team.ball.x_m;
  team.ball.y_m = -team.ball.y_m;
  team.ball.vx_mps = -team.ball.vx_mps;
  team.ball.vy_mps = -team.ball.vy_mps;
  for (OwnRobotView& r : team.ours) mirror(r);
  for (RobotView& r : team.theirs) mirror(r);
}

void StrategyHost::fail(double time_s, const std::string& message) {
  if (errors_.size() < 1000) errors_.push_back({time_s, info_.team + " strategy: " + message});
  for (RobotOrder& order : orders_) order = {};  // safe stop
  for (auto& v : last_target_velocity_team_) v = {0.0, 0.0};
}

std::vector<StrategyError> StrategyHost::take_new_errors() {
  std::vector<StrategyError> fresh(errors_.begin() + static_cast<std::ptrdiff_t>(reported_errors_), errors_.end());
  reported_errors_ = errors_.size();
  return fresh;
}

bool StrategyHost::validate(const Command& c, std::string* problem) const {
  if (!finite({c.vx_robot_mps, c.vy_robot_mps, c.omega_radps, c.target_x_m, c.target_y_m, c.target_orientation_rad,
               c.max_speed_mps, c.kick_speed_mps})) {
    *problem = "a command holds a NaN or infinite number";
    return false;
  }
  if (c.mode == Command::Mode::velocity) {
    if (std::hypot(c.vx_robot_mps, c.vy_robot_mps) > limits_.absurd_speed_mps) {
      *problem = "a commanded speed of " + std::to_string(std::hypot(c.vx_robot_mps, c.vy_robot_mps)) + " m/s is absurd";
      return false;
    }
    if (std::abs(c.omega_radps) > limits_.absurd_angular_speed_radps) {
      *problem = "a commanded turn rate of " + std::to_string(c.omega_radps) + " rad/s is absurd";
      return false;
    }
  }
  if (c.kick_speed_mps < 0.0 || c.kick_speed_mps > limits_.absurd_kick_mps) {
    *problem = "a kick speed of " + std::to_string(c.kick_speed_mps) + " m/s is not allowed";
    return false;
  }
  return true;
}

RobotOrder StrategyHost::order_for(const Command& c, const OwnRobotView& r, std::size_t index, double dt_s) {
  RobotOrder order;
  order.kick_speed_mps = c.kick_speed_mps;
  order.dribbler_on = c.dribbler_on;
  if (c.mode == Command::Mode::velocity) {
    order.vx_mps = c.vx_robot_mps;
    order.vy_mps = c.vy_robot_mps;
    order.omega_radps = c.omega_radps;
    last_target_velocity_team_[index] = {0.0, 0.0};
    return order;
  }
  // Target pose → velocity (team frame): cruise, brake in time, then a proportional
  // approach; velocity changes limited to the host's acceleration.
  const double ex = c.target_x_m - r.x_m;
  const double ey = c.target_y_m - r.y_m;
  const double distance = std::hypot(ex, ey);
  const double a = limits_.max_acceleration_mps2;
  const double speed = std::min({c.max_speed_mps, limits_.max_speed_mps, std::sqrt(2.0 * a * 0.8 * distance),
                                 kPositionGain_per_s * distance});
  double vx = distance > 1e-9 ? ex / distance * speed : 0.0;
  double vy = distance > 1e-9 ? ey / distance * speed : 0.0;
  auto& last = last_target_velocity_team_[index];
  const double dvx = vx - last.first;
  const double dvy = vy - last.second;
  const double dv = std::hypot(dvx, dvy);
  const double max_dv = a * dt_s;
  if (dv > max_dv) {
    vx = last.first + dvx * max_dv / dv;
    vy = last.second + dvy * max_dv / dv;
  }
  last = {vx, vy};
  const double omega = std::clamp(kHeadingGain_per_s * kinematics::wrap_angle(c.target_orientation_rad - r.orientation_rad),
                                  -limits_.max_angular_speed_radps, limits_.max_angular_speed_radps);
  // Team frame → frame R: R's x axis points along ψ − π/2, its y axis along ψ (both in the
  // team frame, so mirroring does not matter here).
  const double psi = r.orientation_rad;
  const kinematics::PlanarVector v_robot = kinematics::field_to_robot(vx, vy, psi);
  order.vx_mps = v_robot.x;
  order.vy_mps = v_robot.y;
  order.omega_radps = omega;
  return order;
}

const std::vector<RobotOrder>& StrategyHost::tick(const WorldSnapshot& field_snapshot, double vision_period_s) {
  to_team_frame(field_snapshot);
  const WorldSnapshot& snapshot = team_snapshot_;
  if (snapshot.ours.size() != commands_.size()) {
    fail(snapshot.time_s, "the snapshot has " + std::to_string(snapshot.ours.size()) + " robots, the team " +
                              std::to_string(commands_.size()));
    return orders_;
  }
  for (Command& c : commands_) c = Command::stop();
  const auto start = std::chrono::steady_clock::now();
  try {
    strategy_->tick(snapshot, commands_);
  } catch (const std::exception& error) {
    fail(snapshot.time_s, std::string("tick threw: ") + error.what());
    return orders_;
  } catch (...) {
    fail(snapshot.time_s, "tick threw a non-standard exception");
    return orders_;
  }
  last_tick_wall_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (last_tick_wall_s_ > limits_.tick_budget_s) {
    fail(snapshot.time_s, "tick took " + std::to_string(last_tick_wall_s_ * 1000) + " ms, over its budget of " +
                              std::to_string(limits_.tick_budget_s * 1000) + " ms");
    return orders_;
  }
  for (std::size_t i = 0; i < commands_.size(); ++i) {
    std::string problem;
    if (!validate(commands_[i], &problem)) {
      fail(snapshot.time_s, "robot " + std::to_string(snapshot.ours[i].number) + ": " + problem);
      return orders_;
    }
  }
  for (std::size_t i = 0; i < commands_.size(); ++i) {
    orders_[i] = order_for(commands_[i], snapshot.ours[i], i, vision_period_s);
  }
  return orders_;
}

}  // namespace omni::strategy
