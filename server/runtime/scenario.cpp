#include "server/runtime/scenario.hpp"

#include <algorithm>
#include <cmath>

#include "kinematics/frames.hpp"

namespace omni::server {
namespace {

// Position controller of the scenarios: braking at 2 m/s² (well inside what the agents
// allow), a proportional gain near the target, and heading held with its own gain.
constexpr double kBraking_mps2 = 2.0;
constexpr double kPositionGain_per_s = 4.0;
constexpr double kHeadingGain_per_s = 6.0;
constexpr double kMaxTurn_radps = 4.0;

class IdleScenario final : public Scenario {
 public:
  void command(const field::World& world, const ScenarioContext& context, Requests& requests,
               std::span<HighLevelCommand> commands) override {
    (void)world;
    for (HighLevelCommand& c : commands) c = {};
    take_out_given_up(context, requests, commands);
  }
  bool finished() const override { return false; }
};

HighLevelCommand go_to(const field::RobotState& robot, const field::Pose& target, double speed_mps) {
  const double ex = target.x_m - robot.pose_field.x_m;
  const double ey = target.y_m - robot.pose_field.y_m;
  const double distance = std::hypot(ex, ey);
  const double speed =
      std::min({speed_mps, std::sqrt(2.0 * kBraking_mps2 * distance), kPositionGain_per_s * distance});
  const double vx = distance > 1e-9 ? ex / distance * speed : 0.0;
  const double vy = distance > 1e-9 ? ey / distance * speed : 0.0;
  const double omega = std::clamp(kHeadingGain_per_s * kinematics::wrap_angle(target.orientation_rad - robot.pose_field.orientation_rad),
                                  -kMaxTurn_radps, kMaxTurn_radps);
  return to_robot_frame(vx, vy, omega, robot.pose_field.orientation_rad);
}

}  // namespace

void take_out_given_up(const ScenarioContext& context, Requests& requests, std::span<HighLevelCommand> commands) {
  for (std::size_t i = 0; i < context.link_given_up.size() && i < commands.size(); ++i) {
    if (context.link_given_up[i].empty()) continue;
    commands[i] = {};
    requests.take_out(static_cast<int>(i), /*release_agent=*/false);  // the link has let it go already
  }
}

HighLevelCommand to_robot_frame(double vx_field, double vy_field, double omega, double orientation) {
  const kinematics::PlanarVector v_robot = kinematics::field_to_robot(vx_field, vy_field, orientation);
  HighLevelCommand c;
  c.vx_mps = v_robot.x;
  c.vy_mps = v_robot.y;
  c.omega_radps = omega;
  return c;
}

WaypointScenario::WaypointScenario(std::vector<std::vector<Leg>> legs, double dwell_s)
    : legs_(std::move(legs)), dwell_s_(dwell_s) {}

std::unique_ptr<WaypointScenario> WaypointScenario::square(const field::World& world, double side_m, double speed_mps) {
  std::vector<std::vector<Leg>> legs(static_cast<std::size_t>(world.robot_count()));
  if (world.robot_count() > 0) {
    const field::Pose start = world.robot(0).pose_field;
    const double offsets[4][2] = {{side_m, 0.0}, {side_m, side_m}, {0.0, side_m}, {0.0, 0.0}};
    for (const auto& offset : offsets) {
      legs[0].push_back({{start.x_m + offset[0], start.y_m + offset[1], start.orientation_rad}, speed_mps});
    }
  }
  return std::make_unique<WaypointScenario>(std::move(legs));
}

void WaypointScenario::command(const field::World& world, const ScenarioContext& context, Requests& requests,
                               std::span<HighLevelCommand> commands) {
  const auto robots = static_cast<std::size_t>(world.robot_count());
  const double now = world.time_s();
  if (!initialised_) {
    initialised_ = true;
    legs_.resize(robots);
    current_.assign(robots, 0);
    leg_started_s_.assign(robots, now);
    leg_budget_s_.assign(robots, 0.0);
    leg_arrived_s_.assign(robots, -1.0);
    hold_.resize(robots);
    for (std::size_t r = 0; r < robots; ++r) {
      hold_[r] = world.robot(static_cast<int>(r)).pose_field;
      if (!legs_[r].empty()) {
        const field::Pose& p = world.robot(static_cast<int>(r)).pose_field;
        const Leg& leg = legs_[r][0];
        leg_budget_s_[r] = std::hypot(leg.target.x_m - p.x_m, leg.target.y_m - p.y_m) / leg.speed_mps + 1.5;
      }
    }
  }
  for (std::size_t r = 0; r < robots && r < commands.size(); ++r) {
    const field::RobotState& robot = world.robot(static_cast<int>(r));
    const std::size_t leg_index = static_cast<std::size_t>(current_[r]);
    if (leg_index >= legs_[r].size()) {
      const field::Pose& rest = legs_[r].empty() ? hold_[r] : legs_[r].back().target;
      commands[r] = go_to(robot, rest, 0.5);
      continue;
    }
    const Leg& leg = legs_[r][leg_index];
    commands[r] = go_to(robot, leg.target, leg.speed_mps);
    if (leg_arrived_s_[r] < 0 &&
        std::hypot(leg.target.x_m - robot.pose_field.x_m, leg.target.y_m - robot.pose_field.y_m) <= kArrivedM) {
      leg_arrived_s_[r] = now;
    }
    if (now - leg_started_s_[r] >= leg_budget_s_[r] + dwell_s_) {
      Arrival arrival;
      arrival.robot = static_cast<int>(r);
      arrival.leg = current_[r];
      arrival.time_s = now;
      arrival.arrived_s = leg_arrived_s_[r];
      leg_arrived_s_[r] = -1.0;
      arrival.position_error_m =
          std::hypot(leg.target.x_m - robot.pose_field.x_m, leg.target.y_m - robot.pose_field.y_m);
      arrival.heading_error_rad = std::abs(kinematics::wrap_angle(leg.target.orientation_rad - robot.pose_field.orientation_rad));
      arrivals_.push_back(arrival);
      ++current_[r];
      leg_started_s_[r] = now;
      if (static_cast<std::size_t>(current_[r]) < legs_[r].size()) {
        const Leg& next = legs_[r][static_cast<std::size_t>(current_[r])];
        leg_budget_s_[r] = std::hypot(next.target.x_m - leg.target.x_m, next.target.y_m - leg.target.y_m) /
                               next.speed_mps + 1.5;
      }
    }
  }
  take_out_given_up(context, requests, commands);
}

bool WaypointScenario::finished() const {
  if (!initialised_) return false;
  for (std::size_t r = 0; r < legs_.size(); ++r) {
    if (static_cast<std::size_t>(current_[r]) < legs_[r].size()) return false;
  }
  return true;
}

Result<std::unique_ptr<Scenario>> make_scenario(const std::string& name, const field::World& world) {
  if (name == "square") return std::unique_ptr<Scenario>(WaypointScenario::square(world));
  if (name == "idle") return std::unique_ptr<Scenario>(std::make_unique<IdleScenario>());
  return Error{"unknown scenario '" + name + "'; known: square, idle"};
}

}  // namespace omni::server
