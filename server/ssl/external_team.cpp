#include "server/ssl/external_team.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "server/ssl/simulator_error.hpp"

namespace omni::server::ssl {
namespace {

constexpr double kHoldS = 0.1;              // a command holds this long (sim time)
constexpr int kMaxTeamDatagramsPerTick = 256;  // bounded work per vision tick
constexpr int kMaxCommandsPerMessage = 64;
constexpr double kMaxSpeedMps = 10.0;       // beyond: refused (the host would stop the team)
constexpr double kMaxAngularRadps = 60.0;
constexpr double kMaxDribblerRpm = 1e5;

bool finite_all(std::initializer_list<double> values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

const char* wheel_health_name(proto::WheelHealth h) {
  switch (h) {
    case proto::WHEEL_HEALTH_OK: return "ok";
    case proto::WHEEL_HEALTH_SLIPPING: return "slipping";
    case proto::WHEEL_HEALTH_FAILED: return "failed";
    case proto::WHEEL_HEALTH_ENCODER_FAILED: return "encoder_fault";
    default: return "unknown";
  }
}

// The wheels of a 4-wheel robot by the simulation protocol's names: front_right,
// back_right, back_left, front_left are the wheels whose axis angle lies in R's first,
// fourth, third and second quadrant. Empty if the robot's wheels are not one per quadrant.
std::optional<std::array<int, 4>> protocol_wheels(const kinematics::WheelLayout& layout) {
  if (layout.axis_angles_rad.size() != 4) return std::nullopt;
  std::array<int, 4> by_quadrant{-1, -1, -1, -1};  // quadrant 0 … 3 counter-clockwise from R's x
  for (int w = 0; w < 4; ++w) {
    const double a = std::fmod(std::fmod(layout.axis_angles_rad[static_cast<std::size_t>(w)], 2 * std::numbers::pi) +
                                   2 * std::numbers::pi,
                               2 * std::numbers::pi);
    const int q = static_cast<int>(a / (std::numbers::pi / 2)) % 4;
    if (by_quadrant[static_cast<std::size_t>(q)] >= 0) return std::nullopt;
    by_quadrant[static_cast<std::size_t>(q)] = w;
  }
  // front_right: quadrant 0; back_right: 3; back_left: 2; front_left: 1.
  return std::array<int, 4>{by_quadrant[0], by_quadrant[3], by_quadrant[2], by_quadrant[1]};
}

// Per robot, its kinematics if its wheels are one per quadrant of 4 (wheel velocities).
std::vector<std::optional<kinematics::Kinematics>> quadrant_kinematics(const std::vector<kinematics::WheelLayout>& robots) {
  std::vector<std::optional<kinematics::Kinematics>> kinematics;
  for (const kinematics::WheelLayout& layout : robots) {
    std::optional<kinematics::Kinematics> k;
    if (protocol_wheels(layout)) {
      if (Result<kinematics::Kinematics> made = kinematics::Kinematics::create(layout)) k = made.value();
    }
    kinematics.push_back(k);
  }
  return kinematics;
}

}  // namespace

Result<std::unique_ptr<ExternalTeam>> ExternalTeam::open(const ExternalTeamOptions& options, bool blue,
                                                         const std::vector<kinematics::WheelLayout>& robots) {
  Result<UdpListener> listener =
      UdpListener::open(options.listen, std::string(blue ? "blue" : "yellow") + " robot control port");
  if (!listener) return listener.error();
  return std::unique_ptr<ExternalTeam>(
      new ExternalTeam(std::move(listener).value(), blue, quadrant_kinematics(robots), options.controller));
}

std::unique_ptr<ExternalTeam> ExternalTeam::synchronous(bool blue, const std::vector<kinematics::WheelLayout>& robots) {
  return std::unique_ptr<ExternalTeam>(new ExternalTeam(std::nullopt, blue, quadrant_kinematics(robots), std::nullopt));
}

ExternalTeam::ExternalTeam(std::optional<UdpListener> listener, bool blue, std::vector<std::optional<kinematics::Kinematics>> robots,
                           std::optional<UdpAddress> controller)
    : listener_(std::move(listener)),
      blue_(blue),
      robots_(std::move(robots)),
      controller_(controller),
      held_(robots_.size()),
      seen_(robots_.size()) {}

void ExternalTeam::observe(const field::World& world, int first_robot, std::span<const proto::WheelOutput> outputs) {
  for (std::size_t n = 0; n < seen_.size(); ++n) {
    const int index = first_robot + static_cast<int>(n);
    if (index < 0 || index >= world.robot_count()) continue;
    seen_[n].ball_contact = world.robot(index).ball_in_dribbler;
    if (static_cast<std::size_t>(index) < outputs.size()) {
      const proto::AgentStatus& status = outputs[static_cast<std::size_t>(index)].status();
      seen_[n].wheels.resize(static_cast<std::size_t>(status.wheel_health_size()));
      for (int w = 0; w < status.wheel_health_size(); ++w) seen_[n].wheels[static_cast<std::size_t>(w)] = wheel_health_name(status.wheel_health(w));
    }
  }
}

void ExternalTeam::tick(const strategy::WorldSnapshot& snapshot, std::span<strategy::Command> commands) {
  for (std::size_t n = 0; n < seen_.size() && n < snapshot.ours.size(); ++n) {
    seen_[n].health = strategy::to_string(snapshot.ours[n].health);
    seen_[n].speed_scale = snapshot.ours[n].speed_scale;
    seen_[n].omnidirectional = snapshot.ours[n].omnidirectional;
  }
  for (int k = 0; listener_ && k < kMaxTeamDatagramsPerTick; ++k) {
    const std::optional<Datagram> d = listener_->receive();
    if (!d) break;
    if (!controller_.admits(d->from)) {
      ++stats_.refused_peers;
      continue;
    }
    proto::ssl::RobotControl control;
    if (d->truncated || !control.ParseFromArray(d->bytes.data(), static_cast<int>(d->bytes.size())) ||
        control.robot_commands_size() > kMaxCommandsPerMessage) {
      ++stats_.malformed;
      continue;
    }
    controller_.claim(d->from);  // the first peer with a RobotControl controls the team
    ++stats_.messages;
    proto::ssl::RobotControlResponse response;
    handle(control, snapshot.time_s, kHoldS, response);
    reply(d->from, response);
  }
  // The commands in force, global velocities turned into each robot's frame now.
  for (std::size_t n = 0; n < commands.size() && n < held_.size() && n < snapshot.ours.size(); ++n) {
    Held& h = held_[n];
    if (h.until_s < snapshot.time_s) {
      commands[n] = strategy::Command::stop();
      continue;
    }
    strategy::Command c = h.command;
    if (h.global) {
      // The snapshot is in the team frame: yellow's is the field turned by π.
      const double vx_team = blue_ ? h.vx_field : -h.vx_field;
      const double vy_team = blue_ ? h.vy_field : -h.vy_field;
      const double theta = snapshot.ours[n].orientation_rad;  // forward axis = R's y
      c.vx_robot_mps = vx_team * std::sin(theta) - vy_team * std::cos(theta);
      c.vy_robot_mps = vx_team * std::cos(theta) + vy_team * std::sin(theta);
    }
    commands[n] = c;
  }
}

void ExternalTeam::apply(const proto::ssl::RobotControl& control, double now_s, double hold_s,
                         proto::ssl::RobotControlResponse& response) {
  ++stats_.messages;
  const int errors_before = response.errors_size();
  if (control.robot_commands_size() > kMaxCommandsPerMessage) {
    add_simulator_error(response, "BAD_VALUE", std::to_string(control.robot_commands_size()) + " robot commands in one message: at most " +
                                         std::to_string(kMaxCommandsPerMessage) + "; none applied");
  } else {
    handle(control, now_s, std::max(kHoldS, hold_s), response);
  }
  stats_.errors += static_cast<std::uint64_t>(response.errors_size() - errors_before);
}

void ExternalTeam::handle(const proto::ssl::RobotControl& control, double now_s, double hold_s,
                          proto::ssl::RobotControlResponse& response) {
  for (const proto::ssl::RobotCommand& rc : control.robot_commands()) {
    if (!rc.has_id() || rc.id() >= held_.size()) {
      add_simulator_error(response, "UNKNOWN_ROBOT", "robot id " + (rc.has_id() ? std::to_string(rc.id()) : std::string("missing")) +
                                               ": the team has robots 0 … " + std::to_string(held_.size() - 1));
      continue;
    }
    const std::size_t n = rc.id();
    Held next = held_[n];
    if (next.until_s < now_s) next = Held{};  // an expired command is not kept
    if (rc.has_move_command()) {
      const proto::ssl::RobotMoveCommand& move = rc.move_command();
      next.global = false;
      if (move.has_local_velocity()) {
        const auto& v = move.local_velocity();
        next.command.vx_robot_mps = -v.left();
        next.command.vy_robot_mps = v.forward();
        next.command.omega_radps = v.angular();
      } else if (move.has_global_velocity()) {
        const auto& v = move.global_velocity();
        next.global = true;
        next.vx_field = v.vel_x();
        next.vy_field = v.vel_y();
        next.command.omega_radps = v.vel_angular();
      } else if (move.has_wheel_velocity()) {
        const auto& k = robots_[n];
        if (!k) {
          add_simulator_error(response, "WHEEL_VELOCITY_UNSUPPORTED",
                    "robot " + std::to_string(n) + " has not one wheel per quadrant of 4: command its body velocity",
                    proto::ssl::SIMULATOR_CAPABILITY_MOVE_WHEEL_VELOCITY);
          continue;
        }
        const std::array<int, 4> wheels = *protocol_wheels(k->layout());
        const auto& v = move.wheel_velocity();
        kinematics::WheelVector m(4);
        const float speeds[4] = {v.front_right(), v.back_right(), v.back_left(), v.front_left()};
        for (int i = 0; i < 4; ++i) m(wheels[static_cast<std::size_t>(i)]) = speeds[i];
        const kinematics::BodyVector body = k->body_velocity(m);
        next.command.vx_robot_mps = body.x();
        next.command.vy_robot_mps = body.y();
        next.command.omega_radps = k->omega_radps(body);
      } else {
        add_simulator_error(response, "EMPTY_MOVE_COMMAND", "robot " + std::to_string(n) + ": a move command with no velocity");
        continue;
      }
    }
    if (rc.has_kick_speed()) {
      if (rc.kick_angle() != 0.0f && rc.kick_speed() > 0.0f) {
        add_simulator_error(response, "CHIP_KICK_UNSUPPORTED",
                  "robot " + std::to_string(n) + ": kick angle " + std::to_string(rc.kick_angle()) +
                      "°: omniteam's robots kick straight (chip kicks do not exist yet); not kicked");
        next.command.kick_speed_mps = 0;
      } else {
        next.command.kick_speed_mps = std::max(0.0f, rc.kick_speed());
      }
    }
    if (rc.has_dribbler_speed()) {
      if (!std::isfinite(rc.dribbler_speed()) || std::abs(rc.dribbler_speed()) > kMaxDribblerRpm) {
        add_simulator_error(response, "BAD_VALUE", "robot " + std::to_string(n) + ": dribbler speed not finite or over 1e5 rpm; command ignored");
        continue;
      }
      next.command.dribbler_on = rc.dribbler_speed() > 0.0f;
    }
    if (!hold(n, next, now_s, hold_s)) {
      add_simulator_error(response, "BAD_VALUE", "robot " + std::to_string(n) +
                                           ": a number is not finite or beyond reason (speed ≤ 10 m/s, ω ≤ 60 rad/s, kick ≤ 20 m/s); "
                                           "command ignored");
      continue;
    }
  }
}

bool ExternalTeam::hold(std::size_t n, Held next, double now_s, double hold_s) {
  const strategy::Command& c = next.command;
  if (!finite_all({c.vx_robot_mps, c.vy_robot_mps, c.omega_radps, next.vx_field, next.vy_field, c.kick_speed_mps}) ||
      std::hypot(next.global ? next.vx_field : c.vx_robot_mps, next.global ? next.vy_field : c.vy_robot_mps) > kMaxSpeedMps ||
      std::abs(c.omega_radps) > kMaxAngularRadps || c.kick_speed_mps > kMaxSpeedMps * 2) {
    return false;
  }
  next.until_s = now_s + hold_s;
  held_[n] = next;
  ++stats_.robot_commands;
  return true;
}

Status ExternalTeam::command_robot(int number, const ExternalCommand& command, double now_s) {
  if (number < 0 || static_cast<std::size_t>(number) >= held_.size()) {
    return Error{"robot " + std::to_string(number) + ": the team has robots 0 … " + std::to_string(held_.size() - 1)};
  }
  Held next;
  next.command.vx_robot_mps = command.vx_robot_mps;
  next.command.vy_robot_mps = command.vy_robot_mps;
  next.command.omega_radps = command.omega_radps;
  next.command.kick_speed_mps = command.kick_speed_mps;
  next.command.dribbler_on = command.dribbler_on;
  if (!hold(static_cast<std::size_t>(number), next, now_s, kHoldS)) {
    return Error{"robot " + std::to_string(number) + ": a number is not finite or beyond reason"};
  }
  return Status::success();
}

std::optional<std::array<int, 4>> ExternalTeam::quadrant_wheels(int number) const {
  const kinematics::Kinematics* k = kinematics_of(number);
  return k ? protocol_wheels(k->layout()) : std::nullopt;
}

const kinematics::Kinematics* ExternalTeam::kinematics_of(int number) const {
  if (number < 0 || static_cast<std::size_t>(number) >= robots_.size() || !robots_[static_cast<std::size_t>(number)]) return nullptr;
  return &*robots_[static_cast<std::size_t>(number)];
}

void ExternalTeam::reply(const UdpAddress& to, proto::ssl::RobotControlResponse& response) {
  stats_.errors += static_cast<std::uint64_t>(response.errors_size());
  add_feedback(response);
  if (listener_->send_to(to, response.SerializeAsString())) ++stats_.responses;
}

void ExternalTeam::add_feedback(proto::ssl::RobotControlResponse& response) const {
  for (std::size_t n = 0; n < seen_.size(); ++n) {
    proto::ssl::RobotFeedback& f = *response.add_feedback();
    f.mutable_id()->set_id(static_cast<std::uint32_t>(n));
    f.mutable_id()->set_team(blue_ ? proto::ssl::BLUE : proto::ssl::YELLOW);
    f.set_dribbler_ball_contact(seen_[n].ball_contact);
    proto::ssl::OmniteamRobotFeedback custom;
    custom.set_health(seen_[n].health);
    custom.set_speed_scale(static_cast<float>(seen_[n].speed_scale));
    custom.set_omnidirectional(seen_[n].omnidirectional);
    for (const std::string& w : seen_[n].wheels) custom.add_wheel_health(w);
    f.mutable_custom()->PackFrom(custom);
  }
}

}  // namespace omni::server::ssl
