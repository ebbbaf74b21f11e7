#include "server/runtime/tick_loop.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <string>

namespace omni::server {

Status TickLoopConfig::validate(double physics_step_s) const {
  if (!std::isfinite(control_period_s) || control_period_s <= 0.0) {
    return Error{"control period must be a finite number > 0 s"};
  }
  const double ratio = control_period_s / physics_step_s;
  if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6) {
    return Error{"control period " + std::to_string(control_period_s * 1000) +
                 " ms must be a whole number of physics steps (" + std::to_string(physics_step_s * 1000) + " ms)"};
  }
  if (!std::isfinite(vision_period_s) || vision_period_s < control_period_s) {
    return Error{"vision period must be at least one control period"};
  }
  return Status::success();
}

Result<TickLoop> TickLoop::create(field::World& world, AgentLink& link, Scenario& scenario,
                                  const TickLoopConfig& config) {
  if (Status s = config.validate(world.step_s()); !s) return s.error();
  return TickLoop(world, link, scenario, config);
}

TickLoop::TickLoop(field::World& world, AgentLink& link, Scenario& scenario, const TickLoopConfig& config)
    : world_(world), link_(link), scenario_(scenario), config_(config) {
  steps_per_tick_ = static_cast<int>(std::lround(config.control_period_s / world.step_s()));
  ticks_per_vision_ = std::max(1, static_cast<int>(std::lround(config.vision_period_s / config.control_period_s)));
  const auto robots = static_cast<std::size_t>(world.robot_count());
  commands_.resize(robots);
  ticks_.resize(robots);
  outputs_.resize(robots);
  received_ = std::make_unique<bool[]>(robots);
  stats_.resize(robots);
  applied_output_tick_plus_one_.assign(robots, 0);
  last_answer_time_s_.assign(robots, 0.0);
  consecutive_missed_.assign(robots, 0);
}

void TickLoop::tick() {
  const int robots = world_.robot_count();
  // Command: the scenario (or strategy) at vision rate.
  if (tick_ % static_cast<std::uint64_t>(ticks_per_vision_) == 0) {
    const ScenarioContext context{outputs_, last_answer_time_s_, consecutive_missed_, link_.given_up(),
                                  ticks_per_vision_ * config_.control_period_s};
    scenario_.command(world_, context, commands_);
    command_issued_tick_ = tick_;
  }
  // Sense: each robot's command and its own sensors.
  for (int r = 0; r < robots; ++r) {
    const auto i = static_cast<std::size_t>(r);
    proto::ControlTick& t = ticks_[i];
    const field::RobotSensors& sensors = world_.sensors(r);
    const int wheels = world_.robot(r).wheel_count;
    t.set_tick(tick_);
    t.set_sim_time_s(world_.time_s());
    proto::VelocityCommand* c = t.mutable_command();
    c->set_vx_mps(commands_[i].vx_mps);
    c->set_vy_mps(commands_[i].vy_mps);
    c->set_omega_radps(commands_[i].omega_radps);
    c->set_kick_speed_mps(commands_[i].kick_speed_mps);
    c->set_dribbler_on(commands_[i].dribbler_on);
    c->set_issued_tick(command_issued_tick_);
    t.mutable_encoder_counts()->Clear();
    t.mutable_motor_current_a()->Clear();
    for (int w = 0; w < wheels; ++w) {
      t.add_encoder_counts(sensors.encoder_counts[static_cast<std::size_t>(w)]);
      t.add_motor_current_a(sensors.motor_current_a[static_cast<std::size_t>(w)]);
    }
    t.set_gyro_radps(sensors.gyro_radps);
    t.set_ball_in_dribbler(sensors.ball_in_dribbler);
    t.set_applied_output_tick_plus_one(applied_output_tick_plus_one_[i]);
  }
  // Exchange.
  const std::span<bool> received(received_.get(), static_cast<std::size_t>(robots));
  std::fill(received.begin(), received.end(), false);
  link_.exchange(ticks_, outputs_, received);
  // Actuate: a robot that did not answer keeps its last voltages, as a real motor driver would.
  for (int r = 0; r < robots; ++r) {
    const auto i = static_cast<std::size_t>(r);
    if (!received[i]) {
      ++stats_[i].missing;
      ++consecutive_missed_[i];
      continue;
    }
    consecutive_missed_[i] = 0;
    ++stats_[i].answered;
    last_answer_time_s_[i] = world_.time_s();
    const proto::WheelOutput& out = outputs_[i];
    field::RobotCommand command;
    const int wheels = std::min(out.voltage_v_size(), world_.robot(r).wheel_count);
    for (int w = 0; w < wheels; ++w) command.voltages_v[static_cast<std::size_t>(w)] = out.voltage_v(w);
    command.kick_speed_mps = out.kick_speed_mps();
    command.dribbler_on = out.dribbler_on();
    // A non-finite output is refused (the last command stays).
    if (world_.set_command(r, command).ok()) applied_output_tick_plus_one_[i] = out.tick() + 1;
  }
  // Step.
  for (int s = 0; s < steps_per_tick_; ++s) world_.step();
  ++tick_;
}

void TickLoop::run(double max_sim_s) {
  const auto max_ticks = static_cast<std::uint64_t>(std::llround(max_sim_s / config_.control_period_s));
  while (tick_ < max_ticks && !scenario_.finished()) tick();
}

}  // namespace omni::server
