#include "proto/agent_link_checks.hpp"

#include <cmath>

namespace omni::proto {

const char* capability_problem(const Capability& capability) {
  const int numbers = capability.achievable_motions_size();
  if (numbers % 3 != 0) return "achievable_motions does not hold whole 3-vectors";
  if (numbers > 3 * kMaxAchievableMotions) return "achievable_motions holds more than 3 vectors";
  for (double value : capability.achievable_motions()) {
    if (!std::isfinite(value) || std::abs(value) > 1e6) return "achievable_motions holds a non-finite or absurd number";
  }
  if (!std::isfinite(capability.speed_scale())) return "speed_scale is not finite";
  return nullptr;
}

const char* agent_status_problem(const AgentStatus& status, int wheels) {
  if (status.wheel_health_size() != 0 && status.wheel_health_size() != wheels) {
    return "wheel_health does not hold one value per wheel";
  }
  for (int h : status.wheel_health()) {
    if (!WheelHealth_IsValid(h)) return "wheel_health holds an unknown value";
  }
  if (!std::isfinite(status.slip_residual_mps()) || !std::isfinite(status.estimated_vx_mps()) ||
      !std::isfinite(status.estimated_vy_mps()) || !std::isfinite(status.estimated_omega_radps())) {
    return "a status estimate is not finite";
  }
  return status.has_capability() ? capability_problem(status.capability()) : nullptr;
}

const char* wheel_output_problem(const WheelOutput& output, int wheels) {
  if (output.voltage_v_size() != wheels) return "voltage_v does not hold one voltage per wheel";
  for (double v : output.voltage_v()) {
    if (!std::isfinite(v)) return "a voltage is not finite";
  }
  if (!std::isfinite(output.kick_speed_mps()) || output.kick_speed_mps() < 0.0) return "kick_speed_mps is not a finite number >= 0";
  return agent_status_problem(output.status(), wheels);
}

const char* control_tick_problem(const ControlTick& tick, int wheels) {
  if (tick.encoder_counts_size() != wheels || tick.motor_current_a_size() != wheels) {
    return "encoder_counts and motor_current_a must hold one value per wheel";
  }
  const VelocityCommand& c = tick.command();
  if (!std::isfinite(c.vx_mps()) || !std::isfinite(c.vy_mps()) || !std::isfinite(c.omega_radps()) ||
      !std::isfinite(c.kick_speed_mps()) || !std::isfinite(tick.gyro_radps()) || !std::isfinite(tick.sim_time_s()) ||
      !std::isfinite(tick.accelerometer_x_mps2()) || !std::isfinite(tick.accelerometer_y_mps2())) {
    return "a command, gyro, accelerometer or time value is not finite";
  }
  for (double a : tick.motor_current_a()) {
    if (!std::isfinite(a)) return "a motor current is not finite";
  }
  return nullptr;
}

}  // namespace omni::proto
