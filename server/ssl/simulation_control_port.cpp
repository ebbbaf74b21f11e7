#include "server/ssl/simulation_control_port.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

namespace omni::server::ssl {
namespace {

constexpr int kMaxDatagramsPerTick = 64;
constexpr int kMaxTeleportsPerMessage = 64;

void add_error(proto::ssl::SimulatorResponse& response, const std::string& code, const std::string& message) {
  proto::ssl::SimulatorError& e = *response.add_errors();
  e.set_code(code);
  e.set_message(message);
}

}  // namespace

Result<std::unique_ptr<SimulationControlPort>> SimulationControlPort::open(const SimulationControlOptions& options,
                                                                           std::vector<RobotIdentity> robots) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return Error{std::string("cannot make a UDP socket: ") + std::strerror(errno)};
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(options.listen.ipv4);
  a.sin_port = htons(options.listen.port);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int e = errno;
    ::close(fd);
    return Error{"simulation control port " + options.listen.text() + ": cannot bind: " + std::strerror(e)};
  }
  socklen_t size = sizeof a;
  (void)::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &size);
  return std::unique_ptr<SimulationControlPort>(
      new SimulationControlPort(fd, ntohs(a.sin_port), std::move(robots), options.controller));
}

SimulationControlPort::~SimulationControlPort() {
  if (fd_ >= 0) ::close(fd_);
}

void SimulationControlPort::drain(const field::World& world, Requests& requests) {
  for (int k = 0; k < kMaxDatagramsPerTick; ++k) {
    sockaddr_in from{};
    socklen_t from_size = sizeof from;
    const ssize_t n = ::recvfrom(fd_, buffer_.data(), buffer_.size(), MSG_TRUNC, reinterpret_cast<sockaddr*>(&from), &from_size);
    if (n < 0) break;
    const UdpAddress peer{ntohl(from.sin_addr.s_addr), ntohs(from.sin_port)};
    if (controller_ && (controller_->ipv4 != peer.ipv4 || controller_->port != peer.port)) {
      ++stats_.refused_peers;
      continue;
    }
    proto::ssl::SimulatorCommand command;
    if (static_cast<std::size_t>(n) > buffer_.size() || !command.ParseFromArray(buffer_.data(), static_cast<int>(n)) ||
        command.control().teleport_robot_size() > kMaxTeleportsPerMessage) {
      ++stats_.malformed;
      continue;
    }
    if (!controller_) controller_ = peer;
    ++stats_.commands;
    proto::ssl::SimulatorResponse response;
    handle(command, world, requests, response);
    stats_.errors += static_cast<std::uint64_t>(response.errors_size());
    const std::string bytes = response.SerializeAsString();
    if (::sendto(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&from),
                 sizeof from) == static_cast<ssize_t>(bytes.size())) {
      ++stats_.responses;
    }
  }
}

void SimulationControlPort::handle(const proto::ssl::SimulatorCommand& command, const field::World& world, Requests& requests,
                                   proto::ssl::SimulatorResponse& response) {
  const field::FieldSpec& f = world.field();
  const double wall_x = f.length_m / 2 + f.boundary_width_m;
  const double wall_y = f.width_m / 2 + f.boundary_width_m;
  const auto on_floor = [&](double x, double y) {
    return std::isfinite(x) && std::isfinite(y) && std::abs(x) < wall_x && std::abs(y) < wall_y;
  };
  if (command.has_config()) add_error(response, "CONFIG_UNSUPPORTED", "simulator configuration: set it in the match configuration");
  const proto::ssl::SimulatorControl& control = command.control();
  if (control.has_simulation_speed()) {
    add_error(response, "SIMULATION_SPEED_UNSUPPORTED", "the simulation speed is the match's clock (lockstep or realtime)");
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
    } else if (!on_floor(x, y) || !std::isfinite(b.vx()) || !std::isfinite(b.vy()) || std::hypot(b.vx(), b.vy()) > 20) {
      add_error(response, "BAD_VALUE", "ball: a position off the floor (inside the walls at ±" + std::to_string(wall_x) + ", ±" +
                                           std::to_string(wall_y) + " m) or a speed not finite or over 20 m/s: not moved");
    } else {
      requests.place_ball({x, y}, {b.vx(), b.vy()}, b.roll());
      ++stats_.teleports;
    }
  }
  for (const proto::ssl::TeleportRobot& t : control.teleport_robot()) {
    const bool blue = t.id().team() == proto::ssl::BLUE;
    int index = -1;
    if (t.id().team() == proto::ssl::BLUE || t.id().team() == proto::ssl::YELLOW) {
      for (std::size_t i = 0; i < robots_.size(); ++i) {
        if (robots_[i].blue == blue && robots_[i].number == static_cast<int>(t.id().id())) index = static_cast<int>(i);
      }
    }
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
        ++stats_.teleports;
      }
      continue;
    }
    if (!on_floor(pose.x_m, pose.y_m) || !std::isfinite(pose.orientation_rad)) {
      add_error(response, "BAD_VALUE", who + ": a pose off the floor or not finite: not moved");
      continue;
    }
    if (!r.present) {
      requests.put_back(index, pose);
    } else {
      requests.place_robot(index, pose);
    }
    ++stats_.teleports;
  }
}

}  // namespace omni::server::ssl
