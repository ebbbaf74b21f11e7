#include "server/ssl/grsim_port.hpp"

#include <google/protobuf/unknown_field_set.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "proto/ssl/grsim.pb.h"
#include "server/ssl/teleports.hpp"

namespace omni::server::ssl {
namespace {

constexpr int kMaxGrsimDatagramsPerTick = 256;
constexpr int kMaxEntriesPerPacket = 64;

// The classic numbering has a float (fixed32) at field 4, the current one an enum (varint).
bool classic_layout(const std::string& bytes) {
  google::protobuf::UnknownFieldSet fields;
  if (!fields.ParseFromString(bytes)) return false;
  for (int i = 0; i < fields.field_count(); ++i) {
    if (fields.field(i).number() == 4) return fields.field(i).type() == google::protobuf::UnknownField::TYPE_FIXED32;
  }
  return false;
}

// One robot's command, as both numberings of grSim's message carry it (the same fields
// under the same names).
struct GrSimCommand {
  std::uint32_t id = 0;
  ExternalCommand command;
  float kick_z = 0;
  bool wheels = false;
  float wheel[4] = {0, 0, 0, 0};
};

template <typename Message>
bool decode_command(const std::string& bytes, GrSimCommand& out) {
  Message m;
  if (!m.ParseFromString(bytes)) return false;
  out.id = m.id();
  out.command = {-m.velnormal(), m.veltangent(), m.velangular(), std::max(0.0f, m.kickspeedx()), m.spinner()};
  out.kick_z = m.kickspeedz();
  out.wheels = m.wheelsspeed();
  out.wheel[0] = m.wheel1(), out.wheel[1] = m.wheel2(), out.wheel[2] = m.wheel3(), out.wheel[3] = m.wheel4();
  return true;
}

}  // namespace

Result<std::unique_ptr<GrSimPort>> GrSimPort::open(const GrSimOptions& options, std::vector<RobotIdentity> robots,
                                                   ExternalTeam* blue, ExternalTeam* yellow) {
  Result<UdpListener> listener = UdpListener::open(options.listen, "grSim port");
  if (!listener) return listener.error();
  return std::unique_ptr<GrSimPort>(new GrSimPort(std::move(listener).value(), std::move(robots), blue, yellow));
}

void GrSimPort::drain(const field::World& world, Requests& requests) {
  const field::FieldSpec& f = world.field();
  for (int k = 0; k < kMaxGrsimDatagramsPerTick; ++k) {
    const std::optional<Datagram> d = listener_.receive();
    if (!d) break;
    const UdpAddress peer = d->from;
    proto::ssl::grSim_Packet packet;
    if (d->truncated || !packet.ParseFromArray(d->bytes.data(), static_cast<int>(d->bytes.size())) ||
        packet.commands().robot_commands_size() > kMaxEntriesPerPacket ||
        packet.replacement().robots_size() > kMaxEntriesPerPacket) {
      ++stats_.malformed;
      continue;
    }
    ++stats_.packets;
    if (packet.has_commands()) {
      const bool yellow = packet.commands().isteamyellow();
      PeerLock& owner = yellow ? yellow_peer_ : blue_peer_;
      if (!owner.admits(peer)) {
        ++stats_.refused_peers;
      } else {
        owner.claim(peer);
        for (const std::string& bytes : packet.commands().robot_commands()) command(bytes, yellow, world.time_s());
      }
    }
    if (packet.has_replacement()) {
      if (!replacement_peer_.admits(peer)) {
        ++stats_.refused_peers;
        continue;
      }
      replacement_peer_.claim(peer);
      const proto::ssl::grSim_Replacement& r = packet.replacement();
      if (r.has_ball()) {
        const field::BallState now = world.ball();
        const double x = r.ball().has_pos() ? r.ball().pos().x() : now.position_field.x;
        const double y = r.ball().has_pos() ? r.ball().pos().y() : now.position_field.y;
        const double vx = r.ball().vel().x();
        const double vy = r.ball().vel().y();
        if (on_floor(f, x, y) && std::isfinite(vx) && std::isfinite(vy) && std::hypot(vx, vy) <= 20) {
          requests.place_ball({x, y}, {vx, vy});
          ++stats_.replacements;
        } else {
          ++stats_.refused_commands;
        }
      }
      for (const proto::ssl::grSim_RobotReplacement& rr : r.robots()) {
        const int index = robot_index(robots_, !rr.yellowteam(), rr.id());
        const double orientation = rr.dir() * std::numbers::pi / 180.0;
        if (index < 0 || index >= world.robot_count() || !on_floor(f, rr.x(), rr.y()) || !std::isfinite(orientation)) {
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
  GrSimCommand decoded;
  if (!(classic ? decode_command<proto::ssl::grSim_Robot_Command_Classic>(bytes, decoded)
                : decode_command<proto::ssl::grSim_Robot_Command>(bytes, decoded))) {
    ++stats_.malformed;
    return;
  }
  const int id = static_cast<int>(decoded.id);
  ExternalCommand& c = decoded.command;
  if (team == nullptr || decoded.id > 15) {
    ++stats_.refused_commands;  // a team not played from outside, or no such robot
    return;
  }
  if (decoded.kick_z > 0) {
    c.kick_speed_mps = 0;  // a chip: not kicked
    ++stats_.refused_commands;
  }
  if (decoded.wheels) {
    const kinematics::Kinematics* k = team->kinematics_of(id);
    const std::optional<std::array<int, 4>> q = team->quadrant_wheels(id);
    if (k == nullptr || !q) {
      ++stats_.refused_commands;
      return;
    }
    // grSim's wheel1 … 4 counter-clockwise from the front right one; q is (front right,
    // back right, back left, front left).
    const int wheel_of[4] = {(*q)[0], (*q)[3], (*q)[2], (*q)[1]};
    kinematics::WheelVector rim(4);
    for (int i = 0; i < 4; ++i) rim(wheel_of[i]) = decoded.wheel[i] * k->layout().wheel_radius_m;
    const kinematics::BodyVector body = k->body_velocity(rim);
    c.vx_robot_mps = body.x();
    c.vy_robot_mps = body.y();
    c.omega_radps = k->omega_radps(body);
  }
  if (Status s = team->command_robot(id, c, now_s); !s) {
    ++stats_.refused_commands;
    return;
  }
  ++stats_.robot_commands;
  if (classic) ++stats_.classic_commands;
}

}  // namespace omni::server::ssl
