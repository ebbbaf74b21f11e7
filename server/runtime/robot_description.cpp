#include "server/runtime/robot_description.hpp"

#include <cmath>
#include <limits>

#include "kinematics/static_loads.hpp"

namespace omni::server {

proto::RobotDescription describe(const field::RobotSpec& spec) {
  proto::RobotDescription d;
  for (double angle : spec.layout.axis_angles_rad) d.add_axis_angles_rad(angle);
  d.set_contact_radius_m(spec.layout.contact_radius_m);
  d.set_wheel_radius_m(spec.layout.wheel_radius_m);
  d.set_mass_kg(spec.layout.mass_kg);
  d.set_inertia_factor(spec.layout.inertia_factor);
  d.set_torque_constant_nm_per_a(spec.motor.torque_constant_nm_per_a);
  d.set_back_emf_constant_v_s_per_rad(spec.motor.back_emf_constant_v_s_per_rad);
  d.set_winding_resistance_ohm(spec.motor.winding_resistance_ohm);
  d.set_supply_voltage_v(spec.motor.supply_voltage_v);
  d.set_gear_ratio(spec.motor.gear_ratio);
  d.set_current_limit_a(spec.motor.current_limit_a);
  d.set_wheel_inertia_kg_m2(spec.wheel_inertia_kg_m2 +
                            spec.motor.rotor_inertia_kg_m2 * spec.motor.gear_ratio * spec.motor.gear_ratio);
  d.set_encoder_counts_per_motor_rev(spec.encoder.counts_per_motor_rev);
  d.set_encoder_noise_counts(spec.encoder.noise_counts);
  d.set_gyro_noise_radps(spec.gyro_noise_radps);
  d.set_accelerometer_noise_mps2(spec.accelerometer_noise_mps2);
  d.set_accelerometer_bias_mps2(spec.accelerometer_bias_mps2);
  d.set_current_noise_a(spec.current_noise_a);
  d.set_max_kick_speed_mps(spec.max_kick_speed_mps);

  // Static loads: the minimum-norm distribution the field uses too.
  const Eigen::VectorXd loads =
      kinematics::static_load_distribution(spec.layout) * Eigen::Vector3d(spec.layout.mass_kg * 9.81, 0, 0);
  d.set_critical_force_n(spec.drive_friction * loads.minCoeff());
  d.set_floor_friction(spec.drive_friction);
  d.set_centre_of_mass_height_m(spec.load_transfer ? spec.centre_of_mass_height_m : 0.0);
  return d;
}

proto::Welcome make_welcome(const field::RobotSpec& spec, double control_period_s) {
  proto::Welcome welcome;
  welcome.set_accepted(true);
  *welcome.mutable_robot() = describe(spec);
  welcome.set_control_period_s(control_period_s);
  return welcome;
}

}  // namespace omni::server
