#include "server/runtime/tick_loop.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <string>

namespace omni::server {

Status TickLoopConfig::validate(double physics_step_s) const {
  if (Result<int> steps = control_period.steps_of(physics_step_s); !steps) return steps.error();
  if (!std::isfinite(vision_period_s) || vision_period_s < control_period.seconds()) {
    return Error{"vision period must be at least one control period"};
  }
  return Status::success();
}

Result<TickLoop> TickLoop::create(field::World& world, AgentLink& link, Scenario& scenario,
                                  const TickLoopConfig& config) {
  if (Status s = config.validate(world.step_s()); !s) return s.error();
  return TickLoop(world, link, scenario, config, config.control_period.steps_of(world.step_s()).value());
}

TickLoop::TickLoop(field::World& world, AgentLink& link, Scenario& scenario, const TickLoopConfig& config,
                   int steps_per_tick)
    : world_(world), link_(link), scenario_(scenario), config_(config), steps_per_tick_(steps_per_tick) {
  ticks_per_vision_ =
      std::max(1, static_cast<int>(std::lround(config.vision_period_s / config.control_period.seconds())));
  const auto robots = static_cast<std::size_t>(world.robot_count());
  commands_.resize(robots);
  ticks_.resize(robots);
  outputs_.resize(robots);
  received_ = std::make_unique<bool[]>(robots);
  fates_.assign(robots, OutputFate::missed);
  stats_.resize(robots);
  applied_output_tick_plus_one_.assign(robots, 0);
  last_answer_time_s_.assign(robots, 0.0);
  consecutive_missed_.assign(robots, 0);
  requests_ = std::make_unique<Requests>(world, link);
  field_events_.reserve(64 + 4 * robots * static_cast<std::size_t>(steps_per_tick));
}

bool TickLoop::halted() const {
  return std::any_of(observers_.begin(), observers_.end(), [](const TickObserver* o) { return o->halted(); });
}

bool TickLoop::finished() const { return scenario_.finished() || halted(); }

void TickLoop::tick() {
  const int robots = world_.robot_count();
  TickRecord record;
  record.tick = tick_;
  record.time_s = world_.time_s();
  // Command: the scenario (or the match) at vision rate; it changes the world only through
  // the requests, which are applied as they are made.
  if (tick_ % static_cast<std::uint64_t>(ticks_per_vision_) == 0) {
    given_up_ = link_.given_up_at(tick_);
    requests_->clear();
    const ScenarioContext context{outputs_, last_answer_time_s_, consecutive_missed_, given_up_,
                                  ticks_per_vision_ * config_.control_period.seconds()};
    for (RequestSource* source : sources_) {
      // What each outside source placed is reported as it came, so that the log holds it.
      const std::size_t first = requests_->placements().size();
      source->drain(world_, *requests_);
      requests_->report_outside_placements(first);
    }
    scenario_.command(world_, context, *requests_, commands_);
    command_issued_tick_ = tick_;
    record.vision = true;
    record.placements = requests_->placements();
    record.events = requests_->events();
  }
  record.link_given_up = given_up_;
  record.commands_issued_tick = command_issued_tick_;
  record.commands = commands_;
  record.outputs = outputs_;
  record.fates = fates_;
  if (record.vision) {
    for (TickObserver* observer : observers_) observer->at_vision(record, world_);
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
    t.set_accelerometer_x_mps2(sensors.accelerometer_mps2.x);
    t.set_accelerometer_y_mps2(sensors.accelerometer_mps2.y);
    t.set_ball_in_dribbler(sensors.ball_in_dribbler);
    t.set_applied_output_tick_plus_one(applied_output_tick_plus_one_[i]);
  }
  // Exchange.
  const std::span<bool> received(received_.get(), static_cast<std::size_t>(robots));
  std::fill(received.begin(), received.end(), false);
  link_.exchange(ticks_, outputs_, received);
  const std::span<const bool> refused_upstream = link_.refused_upstream();
  // Actuate: a robot that did not answer keeps its last voltages, as a real motor driver
  // would; an answer that cannot be applied is refused (the last command stays).
  for (int r = 0; r < robots; ++r) {
    const auto i = static_cast<std::size_t>(r);
    if (!received[i]) {
      fates_[i] = OutputFate::missed;
      ++stats_[i].missing;
      ++consecutive_missed_[i];
      continue;
    }
    consecutive_missed_[i] = 0;
    ++stats_[i].answered;
    last_answer_time_s_[i] = world_.time_s();
    const proto::WheelOutput& out = outputs_[i];
    if (i < refused_upstream.size() && refused_upstream[i]) {
      fates_[i] = OutputFate::refused;
      continue;
    }
    field::RobotCommand command;
    const int wheels = std::min(out.voltage_v_size(), world_.robot(r).wheel_count);
    for (int w = 0; w < wheels; ++w) command.voltages_v[static_cast<std::size_t>(w)] = out.voltage_v(w);
    command.kick_speed_mps = out.kick_speed_mps();
    command.dribbler_on = out.dribbler_on();
    if (world_.set_command(r, command).ok()) {
      applied_output_tick_plus_one_[i] = out.tick() + 1;
      fates_[i] = out.tick() < tick_ ? OutputFate::late : OutputFate::answered;
    } else {
      fates_[i] = OutputFate::refused;
    }
  }
  // Step, keeping what happened in every step.
  field_events_.clear();
  for (int s = 0; s < steps_per_tick_; ++s) {
    world_.step();
    for (const field::FieldEvent& e : world_.events()) {
      field_events_.push_back(e);
      if (e.kind == field::FieldEvent::Kind::motor_timeout && e.robot >= 0 && e.robot < robots) {
        ++stats_[static_cast<std::size_t>(e.robot)].motor_timeouts;
      }
    }
  }
  record.field_events = field_events_;
  for (TickObserver* observer : observers_) observer->after_tick(record, world_);
  ++tick_;
}

void TickLoop::run(double max_sim_s) {
  const std::uint64_t max_ticks = config_.control_period.ticks_in(max_sim_s);
  while (tick_ < max_ticks && !finished()) tick();
}

}  // namespace omni::server
