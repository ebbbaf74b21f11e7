#include "server/harness/rig.hpp"

#include <algorithm>
#include <cmath>

#include "kinematics/wheel_layout.hpp"
#include "server/runtime/robot_description.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::server {

Result<AgentRig> make_agent_rig(std::span<const RigRobot> robots, const RigOptions& options) {
  field::WorldSpec spec;
  spec.seed = options.seed;
  spec.ball_position_field = options.ball;
  std::vector<proto::Welcome> welcomes;
  for (const RigRobot& robot : robots) {
    spec.robots.push_back({robot.spec, robot.start, true});
    welcomes.push_back(robot.welcome.accepted() ? robot.welcome
                                                : make_welcome(robot.spec, options.control_period.seconds()));
  }
  Result<field::World> world = field::World::create(spec);
  if (!world) return world.error();
  Result<InprocLink> link = InprocLink::create(welcomes, options.tuning);
  if (!link) return link.error();
  return AgentRig{std::move(world).value(), std::move(link).value()};
}

Result<AgentRig> make_agent_rig(const field::WorldSpec& spec, ControlPeriod control_period) {
  Result<field::World> world = field::World::create(spec);
  if (!world) return world.error();
  Result<InprocLink> link = inproc_agents_for(spec, control_period);
  if (!link) return link.error();
  return AgentRig{std::move(world).value(), std::move(link).value()};
}

Result<InprocLink> inproc_agents_for(const field::WorldSpec& spec, ControlPeriod control_period,
                                     const agent::ControllerTuning& tuning, HelperThread* helper) {
  std::vector<proto::Welcome> welcomes;
  for (const field::RobotSetup& robot : spec.robots) welcomes.push_back(make_welcome(robot.spec, control_period.seconds()));
  return InprocLink::create(welcomes, tuning, helper);
}

std::vector<RigRobot> robots_in_a_row(std::span<const field::RobotSpec> specs) {
  std::vector<RigRobot> robots;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    RigRobot robot;
    robot.spec = specs[i];
    robot.start = {-1.0 + 2.0 * static_cast<double>(i), -0.5, 0.3};
    robots.push_back(robot);
  }
  return robots;
}

void DriveThenStop::command(const field::World& world, const ScenarioContext& context, Requests& requests,
                            std::span<HighLevelCommand> commands) {
  (void)context;
  (void)requests;
  const HighLevelCommand command{0.0, world.time_s() < stop_s_ ? speed_mps_ : 0.0, 0.0, 0.0, false};
  for (HighLevelCommand& c : commands) c = command;
}

std::vector<NamedRobot> benchmark_robots() {
  NamedRobot three{"3 wheels", {}};
  three.spec.layout = kinematics::regular_layout(3, kinematics::deg_to_rad(30));
  three.spec.layout.contact_radius_m = 0.075;
  three.spec.layout.mass_kg = 2.2;
  NamedRobot four{"4 wheels", {}};
  NamedRobot five{"5 wheels", {}};
  five.spec.layout = kinematics::regular_layout(5, kinematics::deg_to_rad(18));
  five.spec.layout.mass_kg = 2.8;
  return {three, four, five};
}

Result<LiftedWheelSquare> lifted_wheel_square(const field::RobotSpec& spec, int lifted, ControlPeriod control_period,
                                              double time_limit_s, std::uint64_t seed) {
  const RigRobot robots[] = {{spec, {0.0, 0.0, 0.0}, {}}};
  RigOptions options;
  options.control_period = control_period;
  options.seed = seed;
  Result<AgentRig> made = make_agent_rig(robots, options);
  if (!made) return made.error();
  AgentRig& rig = made.value();
  if (Status lift = rig.world.schedule_fault(0.3, {field::FaultKind::wheel_lifted, 0, lifted}); !lift.ok()) return lift.error();
  auto square = WaypointScenario::square(rig.world);
  TickLoopConfig config;
  config.control_period = control_period;
  TickLoop loop = TickLoop::create(rig.world, rig.link, *square, config).value();
  LiftedWheelSquare outcome;
  while (!square->finished() && rig.world.time_s() < time_limit_s) {
    loop.tick();
    const proto::AgentStatus& status = loop.outputs()[0].status();
    int named = -1;
    for (int w = 0; w < status.wheel_health_size(); ++w) {
      if (status.wheel_health(w) == proto::WHEEL_HEALTH_SLIPPING) named = w;
    }
    outcome.report_ticks += named >= 0;
    outcome.right_ticks += named == lifted;
    const field::RobotState& s = rig.world.robot(0);
    for (int w = 0; w < s.wheel_count; ++w) {
      if (w != lifted) outcome.worst_other_slip_mps = std::max(outcome.worst_other_slip_mps, std::abs(s.wheels[static_cast<std::size_t>(w)].slip_mps));
    }
  }
  outcome.finished = square->finished();
  for (const auto& arrival : square->arrivals()) outcome.worst_corner_m = std::max(outcome.worst_corner_m, arrival.position_error_m);
  return outcome;
}

void ConstantScenario::command(const field::World& world, const ScenarioContext& context, Requests& requests,
                               std::span<HighLevelCommand> commands) {
  (void)world;
  (void)context;
  (void)requests;
  for (HighLevelCommand& c : commands) c = command_;
}

}  // namespace omni::server
