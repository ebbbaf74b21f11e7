#include "server/ssl/grsim_port.hpp"

#include <arpa/inet.h>
#include <google/protobuf/unknown_field_set.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <numbers>

#include "proto/ssl/grsim.pb.h"

namespace omni::server::ssl {
namespace {

constexpr int kMaxDatagramsPerTick = 256;
constexpr int kMaxEntriesPerPacket = 64;

bool same(const std::optional<UdpAddress>& a, const UdpAddress& b) { return a && a->ipv4 == b.ipv4 && a->port == b.port; }

// The classic numbering has a float (fixed32) at field 4, the current one an enum (varint).
bool classic_layout(const std::string& bytes) {
  google::protobuf::UnknownFieldSet fields;
  if (!fields.ParseFromString(bytes)) return false;
  for (int i = 0; i < fields.field_count(); ++i) {
    if (fields.field(i).number() == 4) return fields.field(i).type() == google::protobuf::UnknownField::TYPE_FIXED32;
  }
  return false;
}

}  // namespace

Result<std::unique_ptr<GrSimPort>> GrSimPort::open(const GrSimOptions& options, std::vector<RobotIdentity> robots,
                                                   ExternalTeam* blue, ExternalTeam* yellow) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return Error{std::string("cannot make a UDP socket: ") + std::strerror(errno)};
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(options.listen.ipv4);
  a.sin_port = htons(options.listen.port);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int e = errno;
    ::close(fd);
    return Error{"grSim port " + options.listen.text() + ": cannot bind: " + std::strerror(e)};
  }
  socklen_t size = sizeof a;
  (void)::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &size);
  return std::unique_ptr<GrSimPort>(new GrSimPort(fd, ntohs(a.sin_port), std::move(robots), blue, yellow));
}

GrSimPort::~GrSimPort() {
  if (fd_ >= 0) ::close(fd_);
}

void GrSimPort::drain(const field::World& world, Requests& requests) {
  const field::FieldSpec& f = world.field();
  const double wall_x = f.length_m / 2 + f.boundary_width_m;
  const double wall_y = f.width_m / 2 + f.boundary_width_m;
  const auto on_floor = [&](double x, double y) {
    return std::isfinite(x) && std::isfinite(y) && std::abs(x) < wall_x && std::abs(y) < wall_y;
  };
  for (int k = 0; k < kMaxDatagramsPerTick; ++k) {
    sockaddr_in from{};
    socklen_t from_size = sizeof from;
    const ssize_t n = ::recvfrom(fd_, buffer_.data(), buffer_.size(), MSG_TRUNC, reinterpret_cast<sockaddr*>(&from), &from_size);
    if (n < 0) break;
    const UdpAddress peer{ntohl(from.sin_addr.s_addr), ntohs(from.sin_port)};
    proto::ssl::grSim_Packet packet;
    if (static_cast<std::size_t>(n) > buffer_.size() || !packet.ParseFromArray(buffer_.data(), static_cast<int>(n)) ||
        packet.commands().robot_commands_size() > kMaxEntriesPerPacket ||
        packet.replacement().robots_size() > kMaxEntriesPerPacket) {
      ++stats_.malformed;
      continue;
    }
    ++stats_.packets;
    if (packet.has_commands()) {
      const bool yellow = packet.commands().isteamyellow();
      std::optional<UdpAddress>& owner = yellow ? yellow_peer_ : blue_peer_;
      if (owner && !same(owner, peer)) {
        ++stats_.refused_peers;
      } else {
        if (!owner) owner = peer;
        for (const std::string& bytes : packet.commands().robot_commands()) command(bytes, yellow, world.time_s());
      }
    }
    if (packet.has_replacement()) {
      if (replacement_peer_ && !same(replacement_peer_, peer)) {
        ++stats_.refused_peers;
        continue;
      }
      if (!replacement_peer_) replacement_peer_ = peer;
      const proto::ssl::grSim_Replacement& r = packet.replacement();
      if (r.has_ball()) {
        const field::BallState now = world.ball();
        const double x = r.ball().has_pos() ? r.ball().pos().x() : now.position_field.x;
        const double y = r.ball().has_pos() ? r.ball().pos().y() : now.position_field.y;
        const double vx = r.ball().vel().x();
        const double vy = r.ball().vel().y();
        if (on_floor(x, y) && std::isfinite(vx) && std::isfinite(vy) && std::hypot(vx, vy) <= 20) {
          requests.place_ball({x, y}, {vx, vy});
          ++stats_.replacements;
        } else {
          ++stats_.refused_commands;
        }
      }
      for (const proto::ssl::grSim_RobotReplacement& rr : r.robots()) {
        int index = -1;
        for (std::size_t i = 0; i < robots_.size(); ++i) {
          if (robots_[i].blue == !rr.yellowteam() && robots_[i].number == static_cast<int>(rr.id())) index = static_cast<int>(i);
        }
        const double orientation = rr.dir() * std::numbers::pi / 180.0;
        if (index < 0 || index >= world.robot_count() || !on_floor(rr.x(), rr.y()) || !std::isfinite(orientation)) {
          ++stats_.refused_commands;
          continue;
        }
        const field::Pose pose{rr.x(), rr.y(), orientation};
        if (rr.has_turnon() && !rr.turnon()) {
          if (world.robot(index).present) requests.take_out(index, false);
        } else if (!world.robot(index).present) {
          requests.put_back(index, pose);
        } else {
          requests.place_robot(index, pose);
        }
        ++stats_.replacements;
      }
    }
  }
}

void GrSimPort::command(const std::string& bytes, bool yellow, double now_s) {
  ExternalTeam* team = yellow ? yellow_ : blue_;
  const bool classic = classic_layout(bytes);
  ExternalCommand c;
  std::uint32_t id = 0;
  bool wheels = false;
  float w[4] = {0, 0, 0, 0};
  float kick_z = 0;
  if (classic) {
    proto::ssl::grSim_Robot_Command_Classic m;
    if (!m.ParseFromString(bytes)) {
      ++stats_.malformed;
      return;
    }
    id = m.id();
    c = {-m.velnormal(), m.veltangent(), m.velangular(), std::max(0.0f, m.kickspeedx()), m.spinner()};
    kick_z = m.kickspeedz();
    wheels = m.wheelsspeed();
    w[0] = m.wheel1(), w[1] = m.wheel2(), w[2] = m.wheel3(), w[3] = m.wheel4();
  } else {
    proto::ssl::grSim_Robot_Command m;
    if (!m.ParseFromString(bytes)) {
      ++stats_.malformed;
      return;
    }
    id = m.id();
    c = {-m.velnormal(), m.veltangent(), m.velangular(), std::max(0.0f, m.kickspeedx()), m.spinner()};
    kick_z = m.kickspeedz();
    wheels = m.wheelsspeed();
    w[0] = m.wheel1(), w[1] = m.wheel2(), w[2] = m.wheel3(), w[3] = m.wheel4();
  }
  if (team == nullptr || id > 15) {
    ++stats_.refused_commands;  // a team not played from outside, or no such robot
    return;
  }
  if (kick_z > 0) {
    c.kick_speed_mps = 0;  // a chip: not kicked
    ++stats_.refused_commands;
  }
  if (wheels) {
    const kinematics::Kinematics* k = team->kinematics_of(static_cast<int>(id));
    const std::optional<std::array<int, 4>> q = team->quadrant_wheels(static_cast<int>(id));
    if (k == nullptr || !q) {
      ++stats_.refused_commands;
      return;
    }
    // grSim's wheel1 … 4 counter-clockwise from the front right one; q is (front right,
    // back right, back left, front left).
    const int wheel_of[4] = {(*q)[0], (*q)[3], (*q)[2], (*q)[1]};
    kinematics::WheelVector rim(4);
    for (int i = 0; i < 4; ++i) rim(wheel_of[i]) = w[i] * k->layout().wheel_radius_m;
    const kinematics::BodyVector body = k->body_velocity(rim);
    c.vx_robot_mps = body.x();
    c.vy_robot_mps = body.y();
    c.omega_radps = k->omega_radps(body);
  }
  if (Status s = team->command_robot(static_cast<int>(id), c, now_s); !s) {
    ++stats_.refused_commands;
    return;
  }
  ++stats_.robot_commands;
  if (classic) ++stats_.classic_commands;
}

}  // namespace omni::server::ssl
