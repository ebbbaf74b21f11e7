#include "server/ssl/simulation_control_port.hpp"

#include <cmath>

#include "server/ssl/teleports.hpp"

namespace omni::server::ssl {
namespace {

constexpr int kMaxControlDatagramsPerTick = 64;

using Errors = google::protobuf::RepeatedPtrField<proto::ssl::SimulatorError>;

void add_error(Errors& errors, const std::string& code, const std::string& message) {
  proto::ssl::SimulatorError& e = *errors.Add();
  e.set_code(code);
  e.set_message(message);
}

}  // namespace

Result<std::unique_ptr<SimulationControlPort>> SimulationControlPort::open(const SimulationControlOptions& options,
                                                                           std::vector<RobotIdentity> robots, SimulatorTargets targets) {
  Result<UdpListener> listener = UdpListener::open(options.listen, "simulation control port");
  if (!listener) return listener.error();
  return std::unique_ptr<SimulationControlPort>(
      new SimulationControlPort(std::move(listener).value(), std::move(robots), options.controller, targets));
}

void SimulationControlPort::drain(const field::World& world, Requests& requests) {
  for (int k = 0; k < kMaxControlDatagramsPerTick; ++k) {
    const std::optional<Datagram> d = listener_.receive();
    if (!d) break;
    if (!controller_.admits(d->from)) {
      ++stats_.refused_peers;
      continue;
    }
    proto::ssl::SimulatorCommand command;
    if (d->truncated || !command.ParseFromArray(d->bytes.data(), static_cast<int>(d->bytes.size())) ||
        command.control().teleport_robot_size() > kMaxTeleportsPerMessage) {
      ++stats_.malformed;
      continue;
    }
    controller_.claim(d->from);
    ++stats_.commands;
    proto::ssl::SimulatorResponse response;
    stats_.teleports += static_cast<std::uint64_t>(
        apply_simulator_command(command, world, robots_, requests, *response.mutable_errors(), targets_));
    stats_.errors += static_cast<std::uint64_t>(response.errors_size());
    if (listener_.send_to(d->from, response.SerializeAsString())) ++stats_.responses;
  }
}

int apply_simulator_command(const proto::ssl::SimulatorCommand& command, const field::World& world,
                            std::span<const RobotIdentity> robots, Requests& requests, Errors& response,
                            const SimulatorTargets& targets) {
  ClockPace* pace = targets.pace;
  int teleports = 0;
  const field::FieldSpec& f = world.field();
  const double wall_x = f.length_m / 2 + f.boundary_width_m;
  const double wall_y = f.width_m / 2 + f.boundary_width_m;
  if (command.has_config()) {
    const proto::ssl::SimulatorConfig& config = command.config();
    const char* fixed = ": the match configuration's, fixed when the match starts";
    if (config.has_geometry()) add_error(response, "CONFIG_GEOMETRY_UNSUPPORTED", std::string("the field") + fixed + " (field.*)");
    if (config.robot_specs_size() > 0) {
      add_error(response, "CONFIG_ROBOT_SPECS_UNSUPPORTED", std::string("the robots") + fixed + " (blue.robot, yellow.robot)");
    }
    if (config.has_realism_config()) {
      add_error(response, "CONFIG_REALISM_UNSUPPORTED",
                std::string("the realism") + fixed + " (realism.*: one vision, whoever looks at it)");
    }
    if (config.has_vision_port()) {
      if (targets.vision == nullptr) {
        add_error(response, "VISION_OFF", "vision output is off (--vision unicast or multicast turns it on): no vision port to set");
      } else if (Status s = targets.vision->set_port(config.vision_port()); !s) {
        add_error(response, "BAD_VALUE", s.error().message);
      }
    }
  }
  const proto::ssl::SimulatorControl& control = command.control();
  if (control.has_simulation_speed()) {
    const float speed = control.simulation_speed();
    if (pace == nullptr) {
      add_error(response, "SIMULATION_SPEED_UNSUPPORTED", targets.no_pace);
    } else if (!(speed >= ClockPace::kMin && speed <= ClockPace::kMax)) {
      add_error(response, "BAD_VALUE", "simulation speed " + std::to_string(speed) + " is not 0.05 … 10 (sim seconds per wall second)");
    } else {
      pace->speed = speed;
    }
  }
  if (control.has_teleport_ball()) {
    const proto::ssl::TeleportBall& b = control.teleport_ball();
    const field::BallState now = world.ball();
    const double x = b.has_x() ? b.x() : now.position_field.x;
    const double y = b.has_y() ? b.y() : now.position_field.y;
    if ((b.has_z() && b.z() != 0) || (b.has_vz() && b.vz() != 0)) {
      add_error(response, "BALL_HEIGHT_UNSUPPORTED", "the ball stays on the floor (no chip kicks yet): z and vz ignored");
    }
    if (b.teleport_safely()) add_error(response, "TELEPORT_SAFELY_UNSUPPORTED", "teleported as asked, robots not moved away");
    if (b.by_force()) {
      add_error(response, "BY_FORCE_UNSUPPORTED", "the ball is teleported, never pushed: not moved");
    } else if (!on_floor(f, x, y) || !std::isfinite(b.vx()) || !std::isfinite(b.vy()) || std::hypot(b.vx(), b.vy()) > 20) {
      add_error(response, "BAD_VALUE", "ball: a position off the floor (inside the walls at ±" + std::to_string(wall_x) + ", ±" +
                                           std::to_string(wall_y) + " m) or a speed not finite or over 20 m/s: not moved");
    } else {
      requests.place_ball({x, y}, {b.vx(), b.vy()}, b.roll());
      ++teleports;
    }
  }
  for (const proto::ssl::TeleportRobot& t : control.teleport_robot()) {
    const bool blue = t.id().team() == proto::ssl::BLUE;
    const int index = t.id().team() == proto::ssl::BLUE || t.id().team() == proto::ssl::YELLOW
                          ? robot_index(robots, blue, t.id().id())
                          : -1;
    const std::string who = std::string(t.id().team() == proto::ssl::YELLOW ? "yellow " : blue ? "blue " : "(no team) ") +
                            std::to_string(t.id().id());
    if (index < 0 || index >= world.robot_count()) {
      add_error(response, "UNKNOWN_ROBOT", who + ": no such robot in this match");
      continue;
    }
    if (t.by_force()) {
      add_error(response, "BY_FORCE_UNSUPPORTED", who + ": robots are teleported, never pushed: not moved");
      continue;
    }
    if (t.v_x() != 0 || t.v_y() != 0 || t.v_angular() != 0) {
      add_error(response, "ROBOT_VELOCITY_UNSUPPORTED", who + ": placed at rest");
    }
    const field::RobotState& r = world.robot(index);
    const field::Pose pose{t.has_x() ? t.x() : r.pose_field.x_m, t.has_y() ? t.y() : r.pose_field.y_m,
                           t.has_orientation() ? t.orientation() : r.pose_field.orientation_rad};
    if (t.has_present() && !t.present()) {
      if (r.present) {
        requests.take_out(index, false);  // its agent stays connected: it may come back
        ++teleports;
      }
      continue;
    }
    if (!on_floor(f, pose.x_m, pose.y_m) || !std::isfinite(pose.orientation_rad)) {
      add_error(response, "BAD_VALUE", who + ": a pose off the floor or not finite: not moved");
      continue;
    }
    if (!r.present) {
      requests.put_back(index, pose);
    } else {
      requests.place_robot(index, pose);
    }
    ++teleports;
  }
  return teleports;
}

}  // namespace omni::server::ssl
