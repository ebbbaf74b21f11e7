#include "server/match/referee.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace omni::server {
namespace {

constexpr double kTouchMargin_m = 0.02;  // a robot this close to the ball (edge to edge) touches it
constexpr double kMovedDistance_m = 0.05;

double distance(field::Vec2 a, field::Vec2 b) { return std::hypot(a.x - b.x, a.y - b.y); }

}  // namespace

const char* to_string(TeamColor team) { return team == TeamColor::blue ? "blue" : "yellow"; }

Referee::Referee(RefereeConfig config, std::vector<TeamColor> robot_team, std::vector<int> robot_number)
    : config_(config), team_(std::move(robot_team)), number_(std::move(robot_number)) {}

void Referee::event(double time_s, EventKind kind, const std::string& team, int robot, const std::string& detail) {
  MatchEvent e{time_s, kind, team, robot, detail};
  if (kind == EventKind::goal) goal_events_.push_back(e);
  events_.push_back(std::move(e));
}

std::vector<MatchEvent> Referee::take_events() {
  std::vector<MatchEvent> out;
  out.swap(events_);
  return out;
}

void Referee::place_robots_for_kickoff(const field::World& world, Requests& requests) {
  // Each team in its own half, in a fixed formation; the kicking team's first field
  // player just behind the ball.
  const field::FieldSpec& f = world.field();
  const double hl = f.length_m / 2;
  int index_in_team[2] = {0, 0};
  for (int r = 0; r < world.robot_count(); ++r) {
    if (!world.robot(r).present) continue;
    const TeamColor team = team_[static_cast<std::size_t>(r)];
    const double side = team == TeamColor::blue ? -1.0 : 1.0;  // own half
    const int k = index_in_team[team == TeamColor::blue ? 0 : 1]++;
    double x = side * (hl - 0.15);  // k == 0: the goalkeeper, on the goal line
    double y = 0.0;
    if (k > 0) {
      const int field_index = k - 1;
      if (team == kicking_ && field_index == 0) {
        // The kick-off taker, just behind the ball.
        x = side * (world.robot_spec(r).chassis_radius_m + world.ball_spec().radius_m + 0.05);
      } else {
        const int j = team == kicking_ ? field_index - 1 : field_index;
        x = side * (0.9 + 0.9 * (j / 3));
        y = (j % 3 - 1) * 1.2;
      }
    }
    const double facing = team == TeamColor::blue ? 0.0 : std::numbers::pi;
    requests.place_robot(r, {x, y, facing});
  }
  requests.place_ball({0.0, 0.0});
}

void Referee::start_kickoff(const field::World& world, Requests& requests, TeamColor team) {
  kicking_ = team;
  place_robots_for_kickoff(world, requests);
  state_ = strategy::GameState::stopped;
  pause_until_s_ = world.time_s() + config_.restart_pause_s;
  after_pause_ = strategy::GameState::kickoff;
  restart_spot_ = {0.0, 0.0};
  event(world.time_s(), EventKind::kickoff, to_string(team), -1, "");
}

void Referee::start_free_kick(const field::World& world, Requests& requests, TeamColor team, field::Vec2 spot,
                              const std::string& reason) {
  kicking_ = team;
  requests.place_ball(spot);
  state_ = strategy::GameState::stopped;
  pause_until_s_ = world.time_s() + config_.restart_pause_s;
  after_pause_ = strategy::GameState::free_kick;
  restart_spot_ = spot;
  event(world.time_s(), EventKind::free_kick, to_string(team), -1, reason);
}

void Referee::follow(const RefereeCall& call, double now_s) {
  if (!config_.external || finished_) return;
  for (const TeamColor team : {TeamColor::blue, TeamColor::yellow}) {
    int& goals = team == TeamColor::blue ? blue_goals_ : yellow_goals_;
    const int called = team == TeamColor::blue ? call.blue_goals : call.yellow_goals;
    const int target = std::clamp(called, 0, 1000);
    while (goals < target) {
      ++goals;
      event(now_s, EventKind::goal, to_string(team), -1,
            "called by the game controller; blue " + std::to_string(blue_goals_) + " : " + std::to_string(yellow_goals_) + " yellow");
    }
    goals = target;  // a score the game controller corrected downwards is taken as called
  }
  if (call.state != state_ || call.kicking != kicking_) state_since_s_ = now_s;
  state_ = call.state;
  kicking_ = call.kicking;
  if (call.finished) {
    finished_ = true;
    state_ = strategy::GameState::stopped;
    event(now_s, EventKind::final_whistle, "", -1,
          "called by the game controller; blue " + std::to_string(blue_goals_) + " : " + std::to_string(yellow_goals_) + " yellow");
  }
}

void Referee::update(const field::World& world, Requests& requests) {
  const double now = world.time_s();
  if (finished_) return;
  if (config_.external) return;  // the outside game controller decides (follow)
  if (!started_) {
    started_ = true;
    start_kickoff(world, requests, TeamColor::blue);
  }
  // Halves and the final whistle.
  if (now >= config_.half_s * half_) {
    if (half_ == 2) {
      finished_ = true;
      state_ = strategy::GameState::stopped;
      event(now, EventKind::final_whistle, "", -1,
            "blue " + std::to_string(blue_goals_) + " : " + std::to_string(yellow_goals_) + " yellow");
      return;
    }
    half_ = 2;
    event(now, EventKind::half_time, "", -1, "");
    start_kickoff(world, requests, TeamColor::yellow);
    return;
  }
  // Robots that left the field (pushed over the boundary) are put back at its edge.
  const field::FieldSpec& f = world.field();
  for (int r = 0; r < world.robot_count(); ++r) {
    const field::RobotState& robot = world.robot(r);
    if (!robot.present) continue;
    const double lx = f.length_m / 2 + f.boundary_width_m - 0.1;
    const double ly = f.width_m / 2 + f.boundary_width_m - 0.1;
    if (std::abs(robot.pose_field.x_m) > lx || std::abs(robot.pose_field.y_m) > ly) {
      requests.place_robot(r, {std::clamp(robot.pose_field.x_m, -lx + 0.2, lx - 0.2),
                                  std::clamp(robot.pose_field.y_m, -ly + 0.2, ly - 0.2), robot.pose_field.orientation_rad});
      event(now, EventKind::robot_placed, to_string(team_[static_cast<std::size_t>(r)]), number_[static_cast<std::size_t>(r)],
            "left the field");
    }
  }
  if (state_ == strategy::GameState::stopped) {
    if (now >= pause_until_s_) {
      state_ = after_pause_;
      state_since_s_ = now;
      progress_spot_ = world.ball().position_field;
      progress_since_s_ = now;
    }
    return;
  }
  const field::BallState ball = world.ball();
  // Who touched the ball last (for ball out).
  for (int r = 0; r < world.robot_count(); ++r) {
    const field::RobotState& robot = world.robot(r);
    const double touch_m = world.robot_spec(r).chassis_radius_m + world.ball_spec().radius_m + kTouchMargin_m;
    if (robot.present && distance({robot.pose_field.x_m, robot.pose_field.y_m}, ball.position_field) < touch_m) {
      last_touch_ = r;
    }
  }
  // Restarts end when the ball has moved, or after their timeout.
  if (state_ == strategy::GameState::kickoff || state_ == strategy::GameState::free_kick) {
    const double timeout = state_ == strategy::GameState::kickoff ? config_.kickoff_timeout_s : config_.free_kick_timeout_s;
    if (distance(ball.position_field, restart_spot_) > kMovedDistance_m || now - state_since_s_ > timeout) {
      state_ = strategy::GameState::running;
      state_since_s_ = now;
    }
  }
  // Goals.
  const int goal = f.goal_scored(ball.position_field, world.ball_spec().radius_m);
  if (goal != 0) {
    // The ball in the +x goal is a goal for blue (blue attacks +x).
    const TeamColor scorer = goal > 0 ? TeamColor::blue : TeamColor::yellow;
    (scorer == TeamColor::blue ? blue_goals_ : yellow_goals_) += 1;
    std::string by;
    if (last_touch_ >= 0) {
      by = std::string(to_string(team_[static_cast<std::size_t>(last_touch_)])) + " " +
           std::to_string(number_[static_cast<std::size_t>(last_touch_)]);
    }
    event(now, EventKind::goal, to_string(scorer), last_touch_ >= 0 && team_[static_cast<std::size_t>(last_touch_)] == scorer
                                               ? number_[static_cast<std::size_t>(last_touch_)]
                                               : -1,
          "last touch: " + (by.empty() ? std::string("nobody") : by) + "; blue " + std::to_string(blue_goals_) + " : " +
              std::to_string(yellow_goals_) + " yellow");
    start_kickoff(world, requests, scorer == TeamColor::blue ? TeamColor::yellow : TeamColor::blue);
    return;
  }
  // Out of the field (not a goal): free kick for the other team, 0.2 m inside.
  if (!f.inside_playing_area(ball.position_field)) {
    const double mx = f.length_m / 2 - 0.2;
    const double my = f.width_m / 2 - 0.2;
    const field::Vec2 spot{std::clamp(ball.position_field.x, -mx, mx), std::clamp(ball.position_field.y, -my, my)};
    const TeamColor toucher = last_touch_ >= 0 ? team_[static_cast<std::size_t>(last_touch_)] : kicking_;
    event(now, EventKind::ball_out, to_string(toucher), -1, "");
    start_free_kick(world, requests, toucher == TeamColor::blue ? TeamColor::yellow : TeamColor::blue, spot, "ball out");
    return;
  }
  // No progress: the ball stuck (in a pile, between robots): drop it where it is, for the
  // team that did not touch it last.
  if (distance(ball.position_field, progress_spot_) > 0.1) {
    progress_spot_ = ball.position_field;
    progress_since_s_ = now;
  } else if (now - progress_since_s_ > config_.no_progress_s) {
    event(now, EventKind::no_progress, "", -1, "ball did not move for " + std::to_string(config_.no_progress_s) + " s");
    const TeamColor toucher = last_touch_ >= 0 ? team_[static_cast<std::size_t>(last_touch_)] : kicking_;
    // Move robots that crowd the spot out of the way, as a referee would.
    for (int r = 0; r < world.robot_count(); ++r) {
      const field::RobotState& robot = world.robot(r);
      const field::Vec2 p{robot.pose_field.x_m, robot.pose_field.y_m};
      const double d = distance(p, ball.position_field);
      if (robot.present && d < 0.5) {
        const double ax = d > 1e-6 ? (p.x - ball.position_field.x) / d : 1.0;
        const double ay = d > 1e-6 ? (p.y - ball.position_field.y) / d : 0.0;
        requests.place_robot(r, {ball.position_field.x + 0.6 * ax, ball.position_field.y + 0.6 * ay,
                                    robot.pose_field.orientation_rad});
      }
    }
    const double mx = f.length_m / 2 - 0.3;
    const double my = f.width_m / 2 - 0.3;
    start_free_kick(world, requests, toucher == TeamColor::blue ? TeamColor::yellow : TeamColor::blue,
                    {std::clamp(ball.position_field.x, -mx, mx), std::clamp(ball.position_field.y, -my, my)}, "no progress");
  }
}

MatchEvent referee_call_event(const RefereeCall& call, double time_s) {
  MatchEvent e;
  e.time_s = time_s;
  e.kind = EventKind::referee_call;
  switch (call.state) {
    case strategy::GameState::stopped: e.detail = "stopped"; break;
    case strategy::GameState::kickoff: e.detail = "kickoff"; break;
    case strategy::GameState::running: e.detail = "running"; break;
    case strategy::GameState::free_kick: e.detail = "free_kick"; break;
  }
  if (call.finished) e.detail = "finished";
  e.values = {static_cast<double>(call.state), call.kicking == TeamColor::blue ? 0.0 : 1.0, static_cast<double>(call.blue_goals),
              static_cast<double>(call.yellow_goals), call.finished ? 1.0 : 0.0};
  return e;
}

Result<RefereeCall> referee_call_of(const MatchEvent& e) {
  const std::vector<double>& v = e.values;
  const auto whole = [](double x, double lo, double hi) { return x >= lo && x <= hi && x == static_cast<double>(static_cast<int>(x)); };
  if (e.kind != EventKind::referee_call || v.size() != 5 || !whole(v[0], 0, static_cast<double>(strategy::GameState::free_kick)) ||
      !whole(v[1], 0, 1) || !whole(v[2], 0, 1000) || !whole(v[3], 0, 1000) || !whole(v[4], 0, 1)) {
    return Error{"a referee call needs a game state, the kicking team, both scores (0 … 1000) and whether the game is over"};
  }
  RefereeCall c;
  c.state = static_cast<strategy::GameState>(static_cast<int>(v[0]));
  c.kicking = v[1] == 0 ? TeamColor::blue : TeamColor::yellow;
  c.blue_goals = static_cast<int>(v[2]);
  c.yellow_goals = static_cast<int>(v[3]);
  c.finished = v[4] != 0;
  return c;
}

}  // namespace omni::server
