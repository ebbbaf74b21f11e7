#include "server/runtime/tick_record.hpp"

#include "server/runtime/agent_link.hpp"
#include "core/checks.hpp"

namespace omni::server {

const char* to_string(OutputFate fate) {
  switch (fate) {
    case OutputFate::missed: return "missed";
    case OutputFate::answered: return "answered";
    case OutputFate::late: return "late";
    case OutputFate::refused: return "refused";
  }
  return "unknown";
}

void Requests::place_robot(int robot, const field::Pose& pose) {
  Placement p;
  p.kind = Placement::Kind::robot;
  p.robot = robot;
  p.pose = pose;
  p.applied = world_.place_robot(robot, pose).ok();
  placements_.push_back(p);
}

void Requests::place_ball(field::Vec2 position, field::Vec2 velocity, bool rolling) {
  Placement p;
  p.kind = Placement::Kind::ball;
  p.ball = position;
  p.ball_velocity = velocity;
  p.rolling = rolling;
  world_.place_ball(position, velocity, rolling);
  placements_.push_back(p);
}

void Requests::take_out(int robot, bool release_agent) {
  Placement p;
  p.kind = Placement::Kind::take_out;
  p.robot = robot;
  p.release_agent = release_agent;
  p.applied = world_.set_robot_present(robot, false).ok();
  placements_.push_back(p);
  if (release_agent) link_.release(robot);
}

void Requests::put_back(int robot, const field::Pose& pose) {
  Placement p;
  p.kind = Placement::Kind::put_back;
  p.robot = robot;
  p.pose = pose;
  p.applied = world_.set_robot_present(robot, true, pose).ok();
  placements_.push_back(p);
}

namespace {

const char* placement_name(Placement::Kind kind) {
  switch (kind) {
    case Placement::Kind::robot: return "robot";
    case Placement::Kind::ball: return "ball";
    case Placement::Kind::take_out: return "take_out";
    case Placement::Kind::put_back: return "put_back";
  }
  return "unknown";
}

}  // namespace

MatchEvent outside_placement_event(const Placement& p, double time_s) {
  MatchEvent e;
  e.time_s = time_s;
  e.kind = EventKind::outside_placement;
  e.detail = placement_name(p.kind);
  switch (p.kind) {
    case Placement::Kind::robot:
    case Placement::Kind::put_back:
      e.values = {static_cast<double>(p.robot), p.pose.x_m, p.pose.y_m, p.pose.orientation_rad};
      break;
    case Placement::Kind::ball:
      e.values = {p.ball.x, p.ball.y, p.ball_velocity.x, p.ball_velocity.y, p.rolling ? 1.0 : 0.0};
      break;
    case Placement::Kind::take_out: e.values = {static_cast<double>(p.robot), p.release_agent ? 1.0 : 0.0}; break;
  }
  return e;
}

Status apply_outside_placement(const MatchEvent& e, Requests& requests) {
  if (e.kind != EventKind::outside_placement) return Error{"not an outside placement"};
  const std::vector<double>& v = e.values;
  const auto robot = [&]() { return static_cast<int>(v[0]); };
  const bool index_ok = !v.empty() && v[0] >= 0 && v[0] < 4096 && v[0] == static_cast<double>(static_cast<int>(v[0]));
  if (e.detail == "robot" || e.detail == "put_back") {
    if (v.size() != 4 || !index_ok) return Error{"an outside " + e.detail + " placement needs a robot index and x, y, orientation"};
    const field::Pose pose{v[1], v[2], v[3]};
    if (e.detail == "robot") {
      requests.place_robot(robot(), pose);
    } else {
      requests.put_back(robot(), pose);
    }
  } else if (e.detail == "ball") {
    if (v.size() != 5) return Error{"an outside ball placement needs x, y, vx, vy and rolling"};
    requests.place_ball({v[0], v[1]}, {v[2], v[3]}, v[4] != 0.0);
  } else if (e.detail == "take_out") {
    if (v.size() != 2 || !index_ok) return Error{"an outside take_out needs a robot index and release_agent"};
    requests.take_out(robot(), v[1] != 0.0);
  } else {
    return Error{"'" + e.detail + "' is not an outside placement's kind (robot, ball, take_out, put_back)"};
  }
  return Status::success();
}

MatchEvent outside_fault_event(const field::Fault& fault, std::string team, int number, double time_s) {
  MatchEvent e;
  e.time_s = time_s;
  e.kind = EventKind::outside_fault;
  e.team = std::move(team);
  e.robot = number;
  e.detail = "wheel " + std::to_string(fault.wheel + 1) + ": " + field::to_string(fault.kind);
  if (fault.kind == field::FaultKind::motor_weak) e.detail += " (torque × " + number_text(fault.torque_scale) + ")";
  e.values = {static_cast<double>(fault.robot), static_cast<double>(fault.wheel), static_cast<double>(fault.kind),
              fault.torque_scale};
  return e;
}

Status apply_outside_fault(const MatchEvent& e, Requests& requests) {
  if (e.kind != EventKind::outside_fault) return Error{"not an outside fault"};
  const std::vector<double>& v = e.values;
  const auto whole = [](double x, double most) { return x >= 0 && x <= most && x == static_cast<double>(static_cast<int>(x)); };
  if (v.size() != 4 || !whole(v[0], 4095) || !whole(v[1], 63) || !whole(v[2], static_cast<double>(field::FaultKind::clear))) {
    return Error{"an outside fault needs a robot index, a wheel, a fault kind and a torque scale"};
  }
  field::Fault fault;
  fault.robot = static_cast<int>(v[0]);
  fault.wheel = static_cast<int>(v[1]);
  fault.kind = static_cast<field::FaultKind>(static_cast<int>(v[2]));
  fault.torque_scale = v[3];
  return requests.inject_fault(fault, e.team, e.robot);
}

Status Requests::inject_fault(const field::Fault& fault, const std::string& team, int number) {
  if (Status s = world_.apply_fault(fault); !s) return s;
  report(outside_fault_event(fault, team, number, world_.time_s()));
  return Status::success();
}

void Requests::report_outside_placements(std::size_t first) {
  for (std::size_t i = first; i < placements_.size(); ++i) report(outside_placement_event(placements_[i], world_.time_s()));
}

}  // namespace omni::server
