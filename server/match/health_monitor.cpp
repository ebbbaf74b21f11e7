#include "server/match/health_monitor.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include "proto/agent_link_checks.hpp"

namespace omni::server {

HealthMonitor::HealthMonitor(HealthMonitorConfig config, std::vector<TeamColor> team, std::vector<int> number)
    : config_(config), team_(std::move(team)), number_(std::move(number)) {
  records_.resize(team_.size());
  last_slip_s_.assign(team_.size(), -1e9);
  not_moving_since_s_.assign(team_.size(), -1.0);
  manoeuvre_.assign(team_.size(), Manoeuvre::drive);
  stop_since_s_.assign(team_.size(), 0.0);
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
  observed_s_ = now;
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
        manoeuvre_[k] = Manoeuvre::drive;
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
  if (!record.omnidirectional) c = manoeuvre(robot, wanted, state);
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
  RobotHealthRecord& mutable_record = records_[static_cast<std::size_t>(robot)];
  mutable_record.max_commanded_speed_mps_since_change =
      std::max(mutable_record.max_commanded_speed_mps_since_change, std::hypot(c.vx_mps, c.vy_mps));
  return c;
}

HighLevelCommand HealthMonitor::manoeuvre(int robot, const HighLevelCommand& wanted, const field::RobotState& state) {
  constexpr double kPi = 3.141592653589793;
  const auto k = static_cast<std::size_t>(robot);
  const RobotHealthRecord& record = records_[k];
  const double radius = record.contact_radius_m;  // the basis scales ω by the robot's own R
  const kinematics::BodyBasis& basis = record.achievable;
  // Only the achievable part of any motion reaches the robot.
  auto achievable = [&](double vx, double vy, double omega) {
    const kinematics::BodyVector v(vx, vy, radius * omega);
    const kinematics::BodyVector sent = basis * (basis.transpose() * v);
    return HighLevelCommand{sent.x(), sent.y(), sent.z() / radius, wanted.kick_speed_mps, wanted.dribbler_on};
  };
  const double speed = std::hypot(wanted.vx_mps, wanted.vy_mps);
  // Two motors left: the achievable motions are a plane in (vx, vy, R·ω) with normal n.
  // Its line in the translation plane (n × ẑ) is the one direction the robot drives in
  // without turning; n × that direction turns it (about a point beside the robot).
  kinematics::BodyVector normal = kinematics::BodyVector::Zero();
  if (basis.cols() == 2) normal = basis.col(0).cross(basis.col(1)).normalized();
  const double planar_normal = std::hypot(normal.x(), normal.y());
  if (speed <= 0.05 || basis.cols() != 2 || planar_normal < 0.05) {
    // Standing (only a turn is wanted), a single motion left, or one that cannot turn but
    // translates every way: whatever is achievable of the wish.
    manoeuvre_[k] = Manoeuvre::drive;
    return achievable(wanted.vx_mps, wanted.vy_mps, wanted.omega_radps);
  }
  const kinematics::BodyVector along(-normal.y() / planar_normal, normal.x() / planar_normal, 0.0);
  const kinematics::BodyVector turning = normal.cross(along);  // unit, in the plane, ⟂ along
  // How far the robot must turn for `along` (either way round) to point where it should go.
  double error = std::remainder(std::atan2(wanted.vy_mps, wanted.vx_mps) - std::atan2(along.y(), along.x()), kPi);
  const double sign = std::cos(std::atan2(wanted.vy_mps, wanted.vx_mps) - std::atan2(along.y(), along.x())) >= 0 ? 1.0 : -1.0;
  // A turn of the robot at ω through the turning motion (it cannot turn without it).
  auto turn_at = [&](double omega) {
    if (std::abs(turning.z()) < 1e-6) return kinematics::BodyVector(kinematics::BodyVector::Zero());
    return kinematics::BodyVector(turning * (radius * omega / turning.z()));
  };
  const double moving = std::hypot(state.velocity_field.x, state.velocity_field.y);
  const double now = observed_s_;
  switch (manoeuvre_[k]) {
    case Manoeuvre::drive:
      if (std::abs(error) > 0.3) {
        manoeuvre_[k] = Manoeuvre::stop;
        stop_since_s_[k] = now;
      }
      break;
    case Manoeuvre::stop:
      // Its motion across `along` is not controlled any more: let it die away before
      // turning, or the turn carries it off sideways. (At most a second.)
      if ((moving < 0.05 && std::abs(state.omega_radps) < 0.3) || now - stop_since_s_[k] > 1.0) {
        manoeuvre_[k] = Manoeuvre::turn;
      }
      break;
    case Manoeuvre::turn:
      if (std::abs(error) < 0.05) manoeuvre_[k] = Manoeuvre::drive;
      break;
  }
  kinematics::BodyVector motion = kinematics::BodyVector::Zero();
  if (manoeuvre_[k] == Manoeuvre::turn) {
    const double omega = std::clamp(3.0 * error, -2.0, 2.0);
    motion = turn_at(std::abs(omega) < 0.4 ? std::copysign(0.4, error) : omega);
  } else if (manoeuvre_[k] == Manoeuvre::drive) {
    // Along the line, with small heading corrections as it goes.
    motion = sign * speed * std::cos(error) * along + turn_at(std::clamp(2.0 * error, -1.0, 1.0));
  }
  return achievable(motion.x(), motion.y(), motion.z() / radius);
}

}  // namespace omni::server
