#include "server/runtime/tick_record.hpp"

#include "server/runtime/agent_link.hpp"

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
  world_.place_ball(position, velocity, rolling);
  placements_.push_back(p);
}

void Requests::take_out(int robot, bool release_agent) {
  Placement p;
  p.kind = Placement::Kind::take_out;
  p.robot = robot;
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

}  // namespace omni::server
