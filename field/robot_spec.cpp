#include "field/robot_spec.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "core/checks.hpp"
#include "core/exact_math.hpp"
#include "kinematics/static_loads.hpp"

namespace omni::field {
namespace {

std::string format(const char* pattern, const char* name, double value) {
  char message[200];
  std::snprintf(message, sizeof message, pattern, name, value);
  return message;
}

Status positive(const char* owner, const char* name, double value) { return require_positive(owner, name, value); }
Status non_negative(const char* owner, const char* name, double value) { return require_non_negative(owner, name, value); }

}  // namespace

Status MotorSpec::validate() const {
  const std::pair<const char*, double> values[] = {
      {"torque_constant_nm_per_a", torque_constant_nm_per_a},
      {"back_emf_constant_v_s_per_rad", back_emf_constant_v_s_per_rad},
      {"winding_resistance_ohm", winding_resistance_ohm},
      {"supply_voltage_v", supply_voltage_v},
      {"gear_ratio", gear_ratio},
      {"current_limit_a", current_limit_a},
      {"rotor_inertia_kg_m2", rotor_inertia_kg_m2},
  };
  for (const auto& [name, value] : values) {
    if (Status s = positive("motor spec", name, value); !s) return s;
  }
  if (pwm_steps < 1 || pwm_steps > 1 << 20) {
    return Error{"motor spec: pwm_steps must be 1 … 1048576 (got " + std::to_string(pwm_steps) + ")"};
  }
  return Status::success();
}

Status EncoderSpec::validate() const {
  if (Status s = positive("encoder spec", "counts_per_motor_rev", counts_per_motor_rev); !s) return s;
  return non_negative("encoder spec", "noise_counts", noise_counts);
}

Status BallSpec::validate() const {
  if (Status s = positive("ball spec", "radius_m", radius_m); !s) return s;
  if (Status s = positive("ball spec", "mass_kg", mass_kg); !s) return s;
  if (Status s = non_negative("ball spec", "sliding_deceleration_mps2", sliding_deceleration_mps2); !s) return s;
  if (Status s = non_negative("ball spec", "rolling_deceleration_mps2", rolling_deceleration_mps2); !s) return s;
  for (const auto& [name, value] : {std::pair{"wall_restitution", wall_restitution},
                                    std::pair{"robot_restitution", robot_restitution}}) {
    if (Status s = non_negative("ball spec", name, value); !s) return s;
    if (value > 1.0) return Error{format("ball spec: %s = %g, must be at most 1", name, value)};
  }
  return Status::success();
}

Status RobotSpec::validate() const {
  if (Status s = layout.validate(); !s) return Error{"robot spec: " + s.error().message};
  if (Status s = motor.validate(); !s) return s;
  if (Status s = encoder.validate(); !s) return s;
  const std::pair<const char*, double> positives[] = {
      {"chassis_radius_m", chassis_radius_m},
      {"front_distance_m", front_distance_m},
      {"wheel_inertia_kg_m2", wheel_inertia_kg_m2},
      {"max_kick_speed_mps", max_kick_speed_mps},
      {"dribbler_capture_distance_m", dribbler_capture_distance_m},
  };
  for (const auto& [name, value] : positives) {
    if (Status s = positive("robot spec", name, value); !s) return s;
  }
  const std::pair<const char*, double> non_negatives[] = {
      {"bearing_damping_nm_s_per_rad", bearing_damping_nm_s_per_rad},
      {"drive_friction", drive_friction},
      {"roller_friction", roller_friction},
      {"centre_of_mass_height_m", centre_of_mass_height_m},
      {"gyro_noise_radps", gyro_noise_radps},
      {"accelerometer_noise_mps2", accelerometer_noise_mps2},
      {"accelerometer_bias_mps2", accelerometer_bias_mps2},
      {"current_noise_a", current_noise_a},
      {"kicker_recharge_s", kicker_recharge_s},
      {"dribbler_max_force_n", dribbler_max_force_n},
  };
  for (const auto& [name, value] : non_negatives) {
    if (Status s = non_negative("robot spec", name, value); !s) return s;
  }
  if (layout.contact_radius_m > chassis_radius_m) {
    char message[220];
    std::snprintf(message, sizeof message,
                  "robot spec: wheel contact radius %g m lies outside the chassis (radius %g m)",
                  layout.contact_radius_m, chassis_radius_m);
    return Error{message};
  }
  if (front_distance_m >= chassis_radius_m) {
    char message[200];
    std::snprintf(message, sizeof message, "robot spec: front_distance_m = %g m must be below the chassis radius %g m",
                  front_distance_m, chassis_radius_m);
    return Error{message};
  }
  // The centre of mass must be inside the wheels' support polygon: all static loads > 0.
  const Eigen::VectorXd static_loads = kinematics::static_load_distribution(layout) * Eigen::Vector3d(1.0, 0.0, 0.0);
  for (Eigen::Index i = 0; i < static_loads.size(); ++i) {
    if (static_loads(i) <= 1e-6) {
      return Error{"robot spec: the centre of mass is outside the wheels' support polygon (wheel " +
                   std::to_string(i + 1) + " would carry no load); motor axes {" +
                   kinematics::format_axis_angles_deg(layout.axis_angles_rad) + "} deg"};
    }
  }
  return Status::success();
}

}  // namespace omni::field
