// The built-in strategies: idle, formation and basic. All positions are in the team
// frame (own goal at −x, see strategy.hpp).

#include <algorithm>
#include <cmath>

#include "kinematics/frames.hpp"
#include "strategy/registry.hpp"

namespace omni::strategy {
namespace {

double angle_to(double fx, double fy, double tx, double ty) { return std::atan2(ty - fy, tx - fx); }

// ---- idle: stands still ------------------------------------------------------------
class Idle final : public Strategy {
 public:
  void tick(const WorldSnapshot&, std::span<Command>) override {}
};

// ---- formation: holds positions, faces the ball --------------------------------------
// Slots as fractions of the half-length and half-width, own goal at −1.
constexpr double kSlots[][2] = {{-0.95, 0.0}, {-0.6, 0.35}, {-0.6, -0.35}, {-0.3, 0.6},
                                {-0.3, -0.6}, {-0.15, 0.0}, {-0.75, 0.0},  {-0.45, 0.0},
                                {-0.2, 0.35}, {-0.2, -0.35}, {-0.8, 0.6}};

class Formation final : public Strategy {
 public:
  void tick(const WorldSnapshot& s, std::span<Command> commands) override {
    const double hl = s.field.length_m / 2;
    const double hw = s.field.width_m / 2;
    for (std::size_t i = 0; i < s.ours.size(); ++i) {
      const auto& slot = kSlots[i % std::size(kSlots)];
      const double x = slot[0] * hl;
      const double y = slot[1] * hw;
      commands[i] = Command::go_to(x, y, angle_to(x, y, s.ball.x_m, s.ball.y_m), 1.5);
    }
  }
};

// ---- basic: a real little team ---------------------------------------------------------
// A goalkeeper between ball and goal; defenders on the ball–goal line; one attacker who
// gets behind the ball, dribbles into it with the kicker armed and shoots at the goal, or
// passes to a teammate further up when the shot is blocked; supporters up the field;
// everybody keeps clear of teammates. Degraded robots are never the main attacker;
// non-omnidirectional ones leave the goal mouth and park by the touch line.
class Basic final : public Strategy {
 public:
  void configure(const TeamInfo& info) override { aim_.assign(static_cast<std::size_t>(info.robots), 0); }

  void tick(const WorldSnapshot& s, std::span<Command> commands) override {
    if (aim_.size() != s.ours.size()) aim_.assign(s.ours.size(), 0);
    const FieldView& f = s.field;
    contact_m_ = f.robot_radius_m + f.ball_radius_m;  // centre to centre, robot touching the ball
    const double hl = f.length_m / 2;
    const double hw = f.width_m / 2;
    const BallView& b = s.ball;
    if (s.state == GameState::stopped) return;  // everybody stands still

    // Roles (usable_ keeps its storage: a tick allocates nothing).
    std::vector<int>& usable = usable_;
    usable.clear();
    for (std::size_t i = 0; i < s.ours.size(); ++i) {
      const OwnRobotView& r = s.ours[i];
      if (r.present && r.health != RobotHealth::unresponsive) usable.push_back(static_cast<int>(i));
    }
    int keeper = -1;
    for (int i : usable) {
      if (s.ours[static_cast<std::size_t>(i)].omnidirectional) {
        keeper = i;
        break;
      }
    }
    const bool our_restart = s.we_kick && (s.state == GameState::kickoff || s.state == GameState::free_kick);
    const bool their_restart = !s.we_kick && (s.state == GameState::kickoff || s.state == GameState::free_kick);
    int attacker = -1;
    double best = 1e9;
    for (int i : usable) {
      const OwnRobotView& r = s.ours[static_cast<std::size_t>(i)];
      if (i == keeper || !r.omnidirectional) continue;
      // Time to the ball, slower robots later; a degraded robot only if nobody else can go.
      double cost = std::hypot(r.x_m - b.x_m, r.y_m - b.y_m) / std::max(r.speed_scale, 0.2);
      if (r.health == RobotHealth::degraded) cost += 100.0;
      if (i == attacker_) cost -= 0.3;  // a little hysteresis
      if (cost < best) {
        best = cost;
        attacker = i;
      }
    }
    attacker_ = attacker;

    int defender_rank = 0;
    int supporter_rank = 0;
    for (int i : usable) {
      const auto k = static_cast<std::size_t>(i);
      const OwnRobotView& r = s.ours[k];
      if (!r.omnidirectional) {
        // Out of the way: the touch line on our half.
        const double y = (k % 2 ? 1 : -1) * (hw - 0.25);
        commands[k] = Command::go_to(-hl / 2, y, 0.0, 1.0);
        continue;
      }
      if (i == keeper) {
        commands[k] = keeper_command(s, r);
        continue;
      }
      if (i == attacker && !their_restart) {
        commands[k] = attack(s, r, k);
        continue;
      }
      if (i == attacker) {  // their restart: wait 0.7 m from the ball, on the goal side
        const double a = angle_to(b.x_m, b.y_m, -hl, 0.0);
        commands[k] = Command::go_to(b.x_m + 0.7 * std::cos(a), b.y_m + 0.7 * std::sin(a),
                                     angle_to(r.x_m, r.y_m, b.x_m, b.y_m), 2.0);
        continue;
      }
      // Defenders: on the line from our goal to the ball, outside the defense area.
      if (defender_rank < 2 && b.x_m < hl / 3) {
        const double along = 1.4 + 0.8 * defender_rank + f.defense_area_depth_m - 1.0;
        const double a = angle_to(-hl, 0.0, b.x_m, b.y_m);
        double x = -hl + along * std::cos(a);
        double y = along * std::sin(a) + (defender_rank == 0 ? 0.25 : -0.25);
        x = std::max(x, -hl + f.defense_area_depth_m + 0.2);
        commands[k] = Command::go_to(x, y, angle_to(x, y, b.x_m, b.y_m), 2.0);
        ++defender_rank;
        continue;
      }
      // Supporters: up the field, spread across, ready for a pass.
      const double spots[][2] = {{0.45, 0.5}, {0.45, -0.5}, {0.1, 0.0}, {0.7, 0.0}, {0.25, 0.75}, {0.25, -0.75}};
      const auto& spot = spots[supporter_rank++ % 6];
      double x = spot[0] * hl;
      double y = spot[1] * hw;
      if (s.state == GameState::kickoff) x = std::min(x, -0.3);  // our half at kick-off
      commands[k] = Command::go_to(x, y, angle_to(x, y, b.x_m, b.y_m), 2.0);
    }
    // During their restart, nobody closer than 0.6 m to the ball.
    if (their_restart) {
      for (int i : usable) {
        Command& c = commands[static_cast<std::size_t>(i)];
        if (c.mode != Command::Mode::target_pose) continue;
        const double dx = c.target_x_m - b.x_m;
        const double dy = c.target_y_m - b.y_m;
        const double d = std::hypot(dx, dy);
        if (d < 0.6) {
          c.target_x_m = b.x_m + (d > 1e-6 ? dx / d : -1.0) * 0.6;
          c.target_y_m = b.y_m + (d > 1e-6 ? dy / d : 0.0) * 0.6;
        }
      }
    }
    keep_clear(s, commands, attacker);
    (void)our_restart;
  }

 private:
  Command keeper_command(const WorldSnapshot& s, const OwnRobotView& r) {
    const FieldView& f = s.field;
    const double hl = f.length_m / 2;
    const BallView& b = s.ball;
    // The ball rests in our defense area: clear it up the field.
    if (b.x_m < -hl + f.defense_area_depth_m && std::abs(b.y_m) < f.defense_area_width_m / 2 &&
        std::hypot(b.vx_mps, b.vy_mps) < 0.5 && s.state == GameState::running) {
      return kick_towards(r, b, hl, b.y_m > 0 ? 1.0 : -1.0, 4.0);
    }
    double y = b.y_m;
    if (b.vx_mps < -0.3) {  // coming at us: where it crosses our goal line
      y = b.y_m + b.vy_mps * (-hl - b.x_m) / b.vx_mps;
    }
    y = std::clamp(y, -(f.goal_width_m / 2 - 0.05), f.goal_width_m / 2 - 0.05);
    const double x = -hl + 0.12;
    return Command::go_to(x, y, angle_to(x, y, b.x_m, b.y_m), 3.0);
  }

  // Get behind the ball on the line to (tx, ty) and drive through it with the kicker armed.
  Command kick_towards(const OwnRobotView& r, const BallView& b, double tx, double ty, double kick_mps) const {
    const double a = angle_to(b.x_m, b.y_m, tx, ty);
    const double ux = std::cos(a);
    const double uy = std::sin(a);
    // Robot position relative to the ball, along and across the kick line.
    const double rx = r.x_m - b.x_m;
    const double ry = r.y_m - b.y_m;
    const double along = rx * ux + ry * uy;
    const double across = -rx * uy + ry * ux;
    const double heading_error = std::abs(kinematics::wrap_angle(a - r.orientation_rad));
    const double contact = contact_m_;
    if (along < -0.05 && std::abs(across) < 0.04 && heading_error < 0.15) {
      // Lined up: drive through the ball, dribbler on, kicker armed.
      Command c = Command::go_to(b.x_m + ux * 0.1, b.y_m + uy * 0.1, a, 1.2);
      c.dribbler_on = true;
      c.kick_speed_mps = kick_mps;
      return c;
    }
    // Go behind the ball; if we are on the wrong side, swing round it, not through it.
    double px = b.x_m - ux * (contact + 0.1);
    double py = b.y_m - uy * (contact + 0.1);
    if (along > -0.1 && std::abs(across) < 0.25) {
      const double side = across >= 0 ? 1.0 : -1.0;
      px = b.x_m - ux * 0.05 - uy * side * 0.3;
      py = b.y_m - uy * 0.05 + ux * side * 0.3;
    }
    return Command::go_to(px, py, a, 2.5);
  }

  Command attack(const WorldSnapshot& s, const OwnRobotView& r, std::size_t index) {
    const double hl = s.field.length_m / 2;
    const BallView& b = s.ball;
    // Aim at the goal corner farther from their nearest robot to the goal; pass if a
    // defender blocks the shot and a teammate up the field has a clear line.
    double tx = hl;
    double ty = 0.0;
    double keeper_y = 0.0;
    double nearest = 1e9;
    for (const RobotView& o : s.theirs) {
      if (!o.present) continue;
      const double d = std::hypot(o.x_m - hl, o.y_m);
      if (d < nearest) {
        nearest = d;
        keeper_y = o.y_m;
      }
    }
    if (nearest < 1.0) ty = (keeper_y > 0 ? -1 : 1) * (s.field.goal_width_m / 2 - 0.12);
    const bool blocked = line_blocked(s, b.x_m, b.y_m, tx, ty);
    const double distance = std::hypot(tx - b.x_m, ty - b.y_m);
    if (blocked || distance > 5.0) {
      int mate = -1;
      double best = 0.0;
      for (std::size_t j = 0; j < s.ours.size(); ++j) {
        const OwnRobotView& m = s.ours[j];
        if (j == index || !m.present || m.health == RobotHealth::unresponsive) continue;
        const double gain = m.x_m - b.x_m;
        if (gain > 0.5 && gain > best && !line_blocked(s, b.x_m, b.y_m, m.x_m, m.y_m)) {
          best = gain;
          mate = static_cast<int>(j);
        }
      }
      if (mate >= 0 && blocked) {
        const OwnRobotView& m = s.ours[static_cast<std::size_t>(mate)];
        aim_[index] = 1;
        return kick_towards(r, b, m.x_m, m.y_m, 3.0);
      }
    }
    aim_[index] = 0;
    // Far from goal: a softer kick that keeps the ball in play; close: full power.
    return kick_towards(r, b, tx, ty, distance > 4.0 ? 4.0 : 6.0);
  }

  static bool line_blocked(const WorldSnapshot& s, double fx, double fy, double tx, double ty) {
    const double dx = tx - fx;
    const double dy = ty - fy;
    const double length = std::hypot(dx, dy);
    if (length < 1e-6) return false;
    for (const RobotView& o : s.theirs) {
      if (!o.present) continue;
      const double t = ((o.x_m - fx) * dx + (o.y_m - fy) * dy) / (length * length);
      if (t <= 0.05 || t >= 1.0) continue;
      const double cx = fx + t * dx - o.x_m;
      const double cy = fy + t * dy - o.y_m;
      if (std::hypot(cx, cy) < 0.15) return true;
    }
    return false;
  }

  static void keep_clear(const WorldSnapshot& s, std::span<Command> commands, int attacker) {
    // Teammates' targets at least 0.4 m apart: nudge the later one sideways.
    for (std::size_t i = 0; i < commands.size(); ++i) {
      if (commands[i].mode != Command::Mode::target_pose || static_cast<int>(i) == attacker) continue;
      for (std::size_t j = 0; j < i; ++j) {
        if (commands[j].mode != Command::Mode::target_pose) continue;
        const double dx = commands[i].target_x_m - commands[j].target_x_m;
        const double dy = commands[i].target_y_m - commands[j].target_y_m;
        if (std::hypot(dx, dy) < 0.4) commands[i].target_y_m += (commands[i].target_y_m >= 0 ? -0.45 : 0.45);
      }
      commands[i].target_y_m = std::clamp(commands[i].target_y_m, -s.field.width_m / 2 + 0.1, s.field.width_m / 2 - 0.1);
    }
  }

  std::vector<int> aim_;
  std::vector<int> usable_;
  double contact_m_ = 0.0;
  int attacker_ = -1;
};

}  // namespace

std::vector<std::string> builtin_names() { return {"idle", "formation", "basic"}; }

Result<std::unique_ptr<Strategy>> make_builtin(const std::string& name) {
  if (name == "idle") return std::unique_ptr<Strategy>(std::make_unique<Idle>());
  if (name == "formation") return std::unique_ptr<Strategy>(std::make_unique<Formation>());
  if (name == "basic") return std::unique_ptr<Strategy>(std::make_unique<Basic>());
  std::string known;
  for (const std::string& n : builtin_names()) known += (known.empty() ? "" : ", ") + n;
  return Error{"unknown strategy '" + name + "'; built-in strategies: " + known +
               " (or a path to a strategy library, lib*.so)"};
}

}  // namespace omni::strategy
