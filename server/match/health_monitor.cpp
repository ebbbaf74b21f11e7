#include "server/match/health_monitor.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>

#include "proto/agent_link_checks.hpp"

namespace omni::server {

HealthMonitor::HealthMonitor(HealthMonitorConfig config, std::vector<TeamColor> team, std::vector<int> number)
    : config_(config), team_(std::move(team)), number_(std::move(number)) {
  records_.resize(team_.size());
  last_slip_s_.assign(team_.size(), -1e9);
  not_moving_since_s_.assign(team_.size(), -1.0);
}

std::vector<MatchEvent> HealthMonitor::take_events() {
  std::vector<MatchEvent> out;
  out.swap(events_);
  return out;
}

void HealthMonitor::change(int robot, strategy::RobotHealth state, std::string_view reason, double time_s) {
  RobotHealthRecord& r = records_[static_cast<std::size_t>(robot)];
  if (r.state == state && r.reason == reason) return;
  r.state = state;
  r.reason.assign(reason);
  r.max_commanded_speed_mps_since_change = 0.0;
  r.history.push_back({time_s, state, r.reason});
  events_.push_back({time_s, EventKind::health, to_string(team_[static_cast<std::size_t>(robot)]),
                     number_[static_cast<std::size_t>(robot)], std::string(strategy::to_string(state)) + ": " + r.reason,
                     state});
}

void HealthMonitor::observe(const field::World& world, Requests& requests, std::span<const proto::WheelOutput> outputs,
                            std::span<const double> last_answer_time_s,
                            std::span<const std::uint64_t> consecutive_missed,
                            std::span<const HighLevelCommand> commanded, std::span<const std::string> link_given_up,
                            bool stoppage) {
  const double now = world.time_s();
  for (int i = 0; i < world.robot_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    RobotHealthRecord& record = records_[k];
    record.contact_radius_m = world.robot_spec(i).layout.contact_radius_m;
    if (record.removed) {
      // Back: its link does not give up on it, and it has answered since it was taken out,
      // lately and without a miss in between.
      const bool given_up = k < link_given_up.size() && !link_given_up[k].empty();
      const bool answering = last_answer_time_s[k] > record.removed_at_s && now - last_answer_time_s[k] <= config_.unresponsive_s &&
                             (k >= consecutive_missed.size() || consecutive_missed[k] == 0);
      if (stoppage && answering && !given_up) {
        requests.put_back(i, entry_pose(world, i, team_[k], number_[k]));
        record.removed = false;
        record.speed_scale = 1.0;
        record.omnidirectional = true;
        record.achievable = kinematics::BodyBasis::Identity(3, 3);
        last_slip_s_[k] = -1e9;
        not_moving_since_s_[k] = -1.0;
        change(i, strategy::RobotHealth::healthy, "its agent rejoined", now);
        events_.push_back({now, EventKind::adaptation, to_string(team_[k]), number_[k], "back in play at the touch line"});
      }
      continue;
    }
    // Unresponsive: no answer for too long (a crashed agent, a lost radio). In lockstep every
    // missed answer already cost a wall-clock deadline, so a few in a row are enough.
    const bool silent = now - last_answer_time_s[k] > config_.unresponsive_s;
    const bool missing = config_.max_consecutive_missed > 0 && k < consecutive_missed.size() &&
                         consecutive_missed[k] >= static_cast<std::uint64_t>(config_.max_consecutive_missed);
    const bool given_up = k < link_given_up.size() && !link_given_up[k].empty();
    if (silent || missing || given_up) {
      change(i, strategy::RobotHealth::unresponsive,
             given_up ? link_given_up[k]
             : silent ? "no answer from its agent for " + std::to_string(static_cast<int>((now - last_answer_time_s[k]) * 1000)) + " ms"
                      : "its agent missed " + std::to_string(consecutive_missed[k]) + " lockstep deadlines in a row",
             now);
      record.removed = true;
      record.removed_at_s = now;
      requests.take_out(i);
      events_.push_back({now, EventKind::adaptation, to_string(team_[k]), number_[k], "stopped and taken out of play"});
      continue;
    }
    const proto::AgentStatus& status = outputs[k].status();
    // "motor 1, 3 failed (agent report)", written into a fixed buffer: this runs at every
    // vision tick for a degraded robot, and must not allocate.
    int failed = 0;
    char failed_reason[160];
    int length = 0;
    bool slipping = false;
    for (int w = 0; w < status.wheel_health_size(); ++w) {
      if (status.wheel_health(w) == proto::WHEEL_HEALTH_FAILED) {
        ++failed;
        const int room = static_cast<int>(sizeof failed_reason) - length;
        if (room > 0) length += std::snprintf(failed_reason + length, static_cast<std::size_t>(room), failed == 1 ? "motor %d" : ", %d", w + 1);
      }
      if (status.wheel_health(w) == proto::WHEEL_HEALTH_SLIPPING) slipping = true;
    }
    if (failed > 0 && length < static_cast<int>(sizeof failed_reason)) {
      length += std::snprintf(failed_reason + length, sizeof failed_reason - static_cast<std::size_t>(length),
                              " failed (agent report)");
    }
    const std::string_view failed_text(failed_reason, static_cast<std::size_t>(
                                                          std::clamp(length, 0, static_cast<int>(sizeof failed_reason) - 1)));
    const proto::Capability& capability = status.capability();
    if (status.has_capability()) {
      record.omnidirectional = capability.omnidirectional();
      record.speed_scale = std::clamp(capability.speed_scale(), 0.0, 1.0);
      // Bounded at the decode boundary (proto::capability_problem); the basis holds at most 3.
      assert(proto::capability_problem(capability) == nullptr);
      const int vectors = std::min(capability.achievable_motions_size() / 3, proto::kMaxAchievableMotions);
      record.achievable = kinematics::BodyBasis::Zero(3, vectors);
      for (int c = 0; c < vectors; ++c) {
        for (int r = 0; r < 3; ++r) record.achievable(r, c) = capability.achievable_motions(3 * c + r);
      }
    }
    // The server's own observation, as a vision-based team makes it: commanded to move,
    // but not moving (a motor the agent has not noticed, a robot wedged against a wall).
    const field::RobotState& state = world.robot(i);
    const double wanted = k < commanded.size() ? std::hypot(commanded[k].vx_mps, commanded[k].vy_mps) : 0.0;
    const double actual = std::hypot(state.velocity_field.x, state.velocity_field.y);
    if (wanted >= 0.3 && actual < 0.1 * wanted) {
      if (not_moving_since_s_[k] < 0) not_moving_since_s_[k] = now;
    } else if (wanted < 0.3 || actual > 0.5 * wanted) {
      not_moving_since_s_[k] = -1.0;
    }
    const bool stuck = not_moving_since_s_[k] >= 0 && now - not_moving_since_s_[k] >= config_.stuck_s;
    if (failed > 0 && !record.omnidirectional) {
      change(i, strategy::RobotHealth::non_omnidirectional, failed_text, now);
    } else if (failed > 0) {
      change(i, strategy::RobotHealth::degraded, failed_text, now);
    } else if (stuck) {
      char reason[160];
      std::snprintf(reason, sizeof reason, "commanded %.1f m/s for %.1f s but moving at %.2f m/s (server observation)",
                    wanted, now - not_moving_since_s_[k], actual);
      if (record.state != strategy::RobotHealth::degraded) change(i, strategy::RobotHealth::degraded, reason, now);
    } else if (slipping) {
      last_slip_s_[k] = now;
      change(i, strategy::RobotHealth::slipping, "a wheel slips (agent report)", now);
    } else if (record.state == strategy::RobotHealth::slipping && now - last_slip_s_[k] < config_.slip_hold_s) {
      // Hysteresis: a slip is over only after slip_hold_s without one.
    } else if (record.state != strategy::RobotHealth::unresponsive) {
      change(i, strategy::RobotHealth::healthy, "all motors respond", now);
    }
  }
}

field::Pose HealthMonitor::entry_pose(const field::World& world, int robot, TeamColor team, int number) {
  (void)robot;
  const field::FieldSpec& f = world.field();
  const double side = team == TeamColor::blue ? -1.0 : 1.0;  // own half
  const double x = side * std::min(0.3 + 0.3 * number, f.length_m / 2 - 0.3);
  return {x, -f.width_m / 2 + 0.1, 3.141592653589793 / 2};
}

HighLevelCommand HealthMonitor::adapt(int robot, const HighLevelCommand& wanted, const HighLevelCommand& previous,
                                      double dt_s, const field::RobotState& state) {
  const RobotHealthRecord& record = records_[static_cast<std::size_t>(robot)];
  if (record.removed) return {};
  HighLevelCommand c = wanted;
  // Non-omnidirectional: keep only what the remaining motors can do. If the wanted
  // translation is not achievable, turn so that an achievable translation direction
  // points where the robot should go, and drive along it once roughly aligned.
  if (!record.omnidirectional) {
    const double radius = record.contact_radius_m;  // the basis scales ω by the robot's own R
    const kinematics::BodyVector v(c.vx_mps, c.vy_mps, radius * c.omega_radps);
    const kinematics::BodyVector reachable = record.achievable * (record.achievable.transpose() * v);
    const double speed = std::hypot(c.vx_mps, c.vy_mps);
    if (speed > 0.05 && std::hypot(reachable.x(), reachable.y()) < 0.7 * speed && record.achievable.cols() > 0) {
      // Find the achievable direction with the least rotation in it.
      int best = -1;
      double best_z = 1e9;
      for (Eigen::Index k = 0; k < record.achievable.cols(); ++k) {
        const double planar = std::hypot(record.achievable(0, k), record.achievable(1, k));
        if (planar > 0.5 && std::abs(record.achievable(2, k)) < best_z) {
          best_z = std::abs(record.achievable(2, k));
          best = static_cast<int>(k);
        }
      }
      if (best >= 0) {
        const double dx = record.achievable(0, best);
        const double dy = record.achievable(1, best);
        // Angle (in R) from the achievable direction to the wanted direction.
        const double error = std::remainder(std::atan2(c.vy_mps, c.vx_mps) - std::atan2(dy, dx), 3.141592653589793);
        const double sign = std::cos(std::atan2(c.vy_mps, c.vx_mps) - std::atan2(dy, dx)) >= 0 ? 1.0 : -1.0;
        const double along = std::abs(error) < 0.35 ? sign * speed * std::cos(error) : 0.0;
        c.vx_mps = along * dx / std::hypot(dx, dy);
        c.vy_mps = along * dy / std::hypot(dx, dy);
        c.omega_radps = std::clamp(4.0 * error, -3.0, 3.0);
      }
    }
    // Whatever the manoeuvre, only its achievable part reaches the robot.
    const kinematics::BodyVector planned(c.vx_mps, c.vy_mps, radius * c.omega_radps);
    const kinematics::BodyVector sent = record.achievable * (record.achievable.transpose() * planned);
    c.vx_mps = sent.x();
    c.vy_mps = sent.y();
    c.omega_radps = sent.z() / radius;
  }
  // Speed and acceleration scaled to what the remaining motors can deliver.
  const double scale = record.state == strategy::RobotHealth::healthy || record.state == strategy::RobotHealth::slipping
                           ? 1.0
                           : std::max(record.speed_scale, 0.1);
  const double max_speed = config_.max_speed_mps * scale;
  const double speed = std::hypot(c.vx_mps, c.vy_mps);
  if (speed > max_speed) {
    c.vx_mps *= max_speed / speed;
    c.vy_mps *= max_speed / speed;
    // A non-omnidirectional robot's motion is a fixed mix of translation and turning:
    // scale all of it, so it stays a motion the robot can make.
    if (!record.omnidirectional) c.omega_radps *= max_speed / speed;
  }
  const double max_dv = config_.max_acceleration_mps2 * scale * dt_s;
  const double dvx = c.vx_mps - previous.vx_mps;
  const double dvy = c.vy_mps - previous.vy_mps;
  const double dv = std::hypot(dvx, dvy);
  if (dv > max_dv && scale < 1.0 && record.omnidirectional) {
    c.vx_mps = previous.vx_mps + dvx * max_dv / dv;
    c.vy_mps = previous.vy_mps + dvy * max_dv / dv;
    // The speed limit is hard: slowing down from an earlier, faster command is not
    // spread out over time.
    const double limited = std::hypot(c.vx_mps, c.vy_mps);
    if (limited > max_speed) {
      c.vx_mps *= max_speed / limited;
      c.vy_mps *= max_speed / limited;
    }
  }
  (void)state;
  RobotHealthRecord& mutable_record = records_[static_cast<std::size_t>(robot)];
  mutable_record.max_commanded_speed_mps_since_change =
      std::max(mutable_record.max_commanded_speed_mps_since_change, std::hypot(c.vx_mps, c.vy_mps));
  return c;
}

}  // namespace omni::server
