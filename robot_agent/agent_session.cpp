#include "robot_agent/agent_session.hpp"

#include <cmath>
#include <string>

#include "proto/agent_link_checks.hpp"

namespace omni::agent {

Result<RobotModel> model_from_description(const proto::RobotDescription& d) {
  RobotModel model;
  if (d.axis_angles_rad_size() > kMaxWheels) {
    return Error{"robot description: " + std::to_string(d.axis_angles_rad_size()) + " wheels, at most " +
                 std::to_string(kMaxWheels)};
  }
  model.layout.axis_angles_rad.assign(d.axis_angles_rad().begin(), d.axis_angles_rad().end());
  model.layout.contact_radius_m = d.contact_radius_m();
  model.layout.wheel_radius_m = d.wheel_radius_m();
  model.layout.mass_kg = d.mass_kg();
  model.layout.inertia_factor = d.inertia_factor();
  model.torque_constant_nm_per_a = d.torque_constant_nm_per_a();
  model.back_emf_constant_v_s_per_rad = d.back_emf_constant_v_s_per_rad();
  model.winding_resistance_ohm = d.winding_resistance_ohm();
  model.supply_voltage_v = d.supply_voltage_v();
  model.gear_ratio = d.gear_ratio();
  model.current_limit_a = d.current_limit_a();
  model.wheel_inertia_kg_m2 = d.wheel_inertia_kg_m2();
  model.encoder_counts_per_motor_rev = d.encoder_counts_per_motor_rev();
  model.encoder_noise_counts = d.encoder_noise_counts();
  model.gyro_noise_radps = d.gyro_noise_radps();
  model.accelerometer_noise_mps2 = d.accelerometer_noise_mps2();
  model.accelerometer_bias_mps2 = d.accelerometer_bias_mps2();
  model.current_noise_a = d.current_noise_a();
  model.critical_force_n = d.critical_force_n();
  model.floor_friction = d.floor_friction();
  model.centre_of_mass_height_m = d.centre_of_mass_height_m();
  if (Status s = model.validate(); !s) return Error{"robot description: " + s.error().message};
  return model;
}

Result<AgentSession> AgentSession::create(const proto::Welcome& welcome, const ControllerTuning& tuning) {
  if (!welcome.accepted()) return Error{"registration refused: " + welcome.reason()};
  Result<RobotModel> model = model_from_description(welcome.robot());
  if (!model) return model.error();
  Result<Controller> controller = Controller::create(model.value(), welcome.control_period_s(), tuning);
  if (!controller) return controller.error();
  return AgentSession(std::move(controller).value());
}

Status AgentSession::handle(const proto::ControlTick& tick, proto::WheelOutput* output) {
  const int n = controller_.kinematics().wheel_count();
  // The decode boundary: nothing below reads a field this check has not bounded.
  if (const char* problem = proto::control_tick_problem(tick, n)) {
    return Error{"control tick " + std::to_string(tick.tick()) + " for " + std::to_string(n) + " wheels: " + problem};
  }
  ControllerInput& in = input_;
  in.tick = tick.tick();
  in.vx_mps = tick.command().vx_mps();
  in.vy_mps = tick.command().vy_mps();
  in.omega_radps = tick.command().omega_radps();
  in.kick_speed_mps = tick.command().kick_speed_mps();
  in.dribbler_on = tick.command().dribbler_on();
  in.command_issued_tick = tick.command().issued_tick();
  for (int i = 0; i < n; ++i) {
    in.encoder_counts[static_cast<std::size_t>(i)] = tick.encoder_counts(i);
    in.motor_current_a[static_cast<std::size_t>(i)] = tick.motor_current_a(i);
  }
  in.gyro_radps = tick.gyro_radps();
  in.accelerometer_mps2 = {tick.accelerometer_x_mps2(), tick.accelerometer_y_mps2()};
  in.applied_output_tick_plus_one = tick.applied_output_tick_plus_one();

  const ControllerOutput& out = controller_.tick(in);
  output->set_tick(tick.tick());
  output->mutable_voltage_v()->Clear();
  for (int i = 0; i < n; ++i) output->add_voltage_v(out.voltages_v[static_cast<std::size_t>(i)]);
  output->set_kick_speed_mps(out.kick_speed_mps);
  output->set_dribbler_on(out.dribbler_on);
  proto::AgentStatus* status = output->mutable_status();
  status->mutable_wheel_health()->Clear();
  for (int i = 0; i < n; ++i) {
    status->add_wheel_health(static_cast<proto::WheelHealth>(out.wheel_health[static_cast<std::size_t>(i)]));
  }
  status->set_slip_residual_mps(out.slip_residual_mps);
  status->set_estimated_vx_mps(out.estimated_vx_mps);
  status->set_estimated_vy_mps(out.estimated_vy_mps);
  status->set_estimated_omega_radps(out.estimated_omega_radps);
  status->set_watchdog_braking(out.watchdog_braking);
  proto::Capability* capability = status->mutable_capability();
  capability->set_omnidirectional(out.capability.omnidirectional);
  capability->set_speed_scale(out.capability.speed_scale);
  capability->mutable_achievable_motions()->Clear();
  for (Eigen::Index c = 0; c < out.capability.achievable_motions.cols(); ++c) {
    for (int r = 0; r < 3; ++r) capability->add_achievable_motions(out.capability.achievable_motions(r, c));
  }
  return Status::success();
}

}  // namespace omni::agent
