#include "robot_agent/controller.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/SVD>

#include "core/checks.hpp"
#include "kinematics/layout_analysis.hpp"
#include "kinematics/static_loads.hpp"

namespace omni::agent {
namespace {

constexpr double kPi = std::numbers::pi;
// A motor current this large is expected only if the motor really drives; below it the
// current sensor's noise and the driver's dead band say nothing about the motor.
constexpr double kMeaningfulCurrent_a = 0.3;
// The gyro is trusted this much in the fused yaw rate: it does not slip.
constexpr double kGyroWeight = 0.8;

Status positive(const char* name, double value) { return require_positive("robot model", name, value); }

Capability capability_for(const kinematics::Kinematics& k, const kinematics::DegradedAllocation& allocation) {
  Capability capability;
  capability.omnidirectional = allocation.omnidirectional();
  capability.achievable_motions = allocation.achievable_motions();
  // Speed scale: the degraded robot's force in a direction over the healthy robot's, in
  // the weakest direction (omnidirectional) or the best remaining one (not).
  double weakest = 1.0;
  double best = 0.0;
  for (int degree = 0; degree < 360; degree += 5) {
    const double direction = degree * kPi / 180.0;
    const double full = kinematics::effective_motor_count(k, direction);
    const double left = kinematics::effective_motor_count(k, direction, allocation.failed());
    const double ratio = full > 0.0 ? left / full : 0.0;
    weakest = std::min(weakest, ratio);
    best = std::max(best, ratio);
  }
  capability.speed_scale = capability.omnidirectional ? weakest : best;
  return capability;
}

}  // namespace

Status RobotModel::validate() const {
  if (Status s = layout.validate(); !s) return s;
  const std::pair<const char*, double> values[] = {
      {"torque_constant_nm_per_a", torque_constant_nm_per_a},
      {"back_emf_constant_v_s_per_rad", back_emf_constant_v_s_per_rad},
      {"winding_resistance_ohm", winding_resistance_ohm},
      {"supply_voltage_v", supply_voltage_v},
      {"gear_ratio", gear_ratio},
      {"current_limit_a", current_limit_a},
      {"wheel_inertia_kg_m2", wheel_inertia_kg_m2},
      {"encoder_counts_per_motor_rev", encoder_counts_per_motor_rev},
      {"critical_force_n", critical_force_n},
  };
  for (const auto& [name, value] : values) {
    if (Status s = positive(name, value); !s) return s;
  }
  for (const auto& [name, value] : {std::pair{"encoder_noise_counts", encoder_noise_counts},
                                    std::pair{"gyro_noise_radps", gyro_noise_radps},
                                    std::pair{"current_noise_a", current_noise_a}}) {
    if (!std::isfinite(value) || value < 0.0) {
      return Error{std::string("robot model: ") + name + " must be a finite number >= 0"};
    }
  }
  return Status::success();
}

Result<Controller> Controller::create(const RobotModel& model, double control_period_s, const ControllerTuning& tuning) {
  if (Status s = model.validate(); !s) return s.error();
  if (!std::isfinite(control_period_s) || control_period_s <= 0.0 || control_period_s > 0.05) {
    return Error{"control period " + std::to_string(control_period_s) + " s is outside (0, 0.05] s"};
  }
  if (tuning.speed_window_ticks < 1 || tuning.speed_window_ticks > 15) {
    return Error{"tuning: speed_window_ticks must be 1 … 15"};
  }
  Result<kinematics::Kinematics> k = kinematics::Kinematics::create(model.layout);
  if (!k) return k.error();
  return Controller(model, control_period_s, tuning, std::move(k).value());
}

Controller::Controller(const RobotModel& model, double period_s, const ControllerTuning& tuning,
                       kinematics::Kinematics kinematics)
    : model_(model), period_s_(period_s), tuning_(tuning), kinematics_(std::move(kinematics)) {
  n_ = kinematics_.wheel_count();
  counts_per_wheel_rad_ = model_.encoder_counts_per_motor_rev * model_.gear_ratio / (2.0 * kPi);
  wheel_torque_constant_ = model_.torque_constant_nm_per_a * model_.gear_ratio;
  wheel_back_emf_ = model_.back_emf_constant_v_s_per_rad * model_.gear_ratio;

  // Encoder noise on a speed over W ticks: each reading carries quantisation (1/12 count²)
  // and jitter (σ²); a difference of two readings has twice that variance.
  const double count_sigma = std::sqrt(2.0 * (1.0 / 12.0 + model_.encoder_noise_counts * model_.encoder_noise_counts));
  const double rim_sigma = count_sigma / counts_per_wheel_rad_ / (tuning_.speed_window_ticks * period_s_) *
                           model_.layout.wheel_radius_m;
  slip_threshold_mps_ = std::max(tuning_.slip_threshold_floor_mps,
                                 tuning_.slip_threshold_sigmas * rim_sigma * std::sqrt(std::max(1.0, n_ - 3.0)));

  // Every set of failed motors, precomputed: the tick never decomposes a matrix.
  const int subsets = 1 << n_;
  allocations_.reserve(static_cast<std::size_t>(subsets));
  capabilities_.reserve(static_cast<std::size_t>(subsets));
  for (int mask = 0; mask < subsets; ++mask) {
    std::vector<int> failed;
    for (int i = 0; i < n_; ++i) {
      if (mask & (1 << i)) failed.push_back(i);
    }
    allocations_.push_back(kinematics::DegradedAllocation::create(kinematics_, failed).value());
    capabilities_.push_back(capability_for(kinematics_, allocations_.back()));
  }

  // Estimates without each wheel, for isolating a slipping one (n ≥ 4: the rest still
  // determine the motion).
  const Eigen::MatrixXd d = kinematics_.velocity_coupling();
  for (int i = 0; i < n_; ++i) {
    estimate_without_[static_cast<std::size_t>(i)] = kinematics::BodyFromWheel::Zero(3, n_);
    residual_without_[static_cast<std::size_t>(i)] = kinematics::WheelFromWheel::Zero(n_, n_);
    if (n_ < 4) continue;
    Eigen::MatrixXd reduced(n_ - 1, 3);
    for (int r = 0, row = 0; r < n_; ++r) {
      if (r != i) reduced.row(row++) = d.row(r);
    }
    const Eigen::MatrixXd pinv = reduced.completeOrthogonalDecomposition().pseudoInverse();
    const Eigen::MatrixXd residual = Eigen::MatrixXd::Identity(n_ - 1, n_ - 1) - reduced * pinv;
    for (int c = 0, col = 0; c < n_; ++c) {
      if (c == i) continue;
      estimate_without_[static_cast<std::size_t>(i)].col(c) = pinv.col(col);
      for (int r2 = 0, row2 = 0; r2 < n_; ++r2) {
        if (r2 == i) continue;
        residual_without_[static_cast<std::size_t>(i)](r2, c) = residual(row2, col);
        ++row2;
      }
      ++col;
    }
  }

  load_distribution_ = kinematics::static_load_distribution(model_.layout);

  wheel_speed_radps_ = kinematics::WheelVector::Zero(n_);
  rim_speed_mps_ = kinematics::WheelVector::Zero(n_);
  grip_scale_.fill(1.0);
}

const ControllerOutput& Controller::tick(const ControllerInput& input) {
  if (!started_) {
    started_ = true;
    first_tick_ = input.tick;
  }
  measure(input);
  detect_failures(input);
  detect_slip(input);
  estimate(input);
  control(input);
  return output_;
}

void Controller::measure(const ControllerInput& input) {
  const int capacity = static_cast<int>(count_history_.size());
  history_head_ = (history_head_ + 1) % capacity;
  count_history_[static_cast<std::size_t>(history_head_)] = input.encoder_counts;
  history_size_ = std::min(history_size_ + 1, capacity);
  const int window = std::min(tuning_.speed_window_ticks, history_size_ - 1);
  if (window <= 0) {
    wheel_speed_radps_.setZero();
    rim_speed_mps_.setZero();
    return;
  }
  const auto& now = count_history_[static_cast<std::size_t>(history_head_)];
  const auto& then = count_history_[static_cast<std::size_t>((history_head_ - window + capacity) % capacity)];
  for (int i = 0; i < n_; ++i) {
    const auto w = static_cast<std::size_t>(i);
    wheel_speed_radps_(i) = static_cast<double>(now[w] - then[w]) / counts_per_wheel_rad_ / (window * period_s_);
    rim_speed_mps_(i) = wheel_speed_radps_(i) * model_.layout.wheel_radius_m;
  }
}

void Controller::detect_failures(const ControllerInput& input) {
  // §11: a dead motor rolls consistently, so the residual cannot see it; its current can.
  // The current to expect from the last voltage is (V − k_e ω)/R; an open motor gives none.
  // A locked motor does not turn while the rest of the robot says its wheel should.
  const kinematics::WheelVector consistent = kinematics_.wheel_speeds(velocity_estimate_);
  const std::uint64_t applied = input.applied_output_tick_plus_one;
  const std::size_t slot = applied > 0 ? static_cast<std::size_t>((applied - 1) % sent_ticks_.size()) : 0;
  const bool known = applied > 0 && sent_ticks_[slot] == applied;  // stored as tick + 1
  for (int i = 0; i < n_; ++i) {
    const auto w = static_cast<std::size_t>(i);
    const double applied_voltage = known ? sent_voltages_v_[slot][w] : 0.0;
    const double expected = std::clamp((applied_voltage - wheel_back_emf_ * wheel_speed_radps_(i)) /
                                           model_.winding_resistance_ohm,
                                       -model_.current_limit_a, model_.current_limit_a);
    const double measured = input.motor_current_a[w];
    const bool stuck = std::abs(wheel_speed_radps_(i)) < 0.5 &&
                       std::abs(consistent(i)) / model_.layout.wheel_radius_m > 8.0 && history_size_ > 8;
    bool failing = stuck;
    bool healthy = false;
    if (known && std::abs(expected) > kMeaningfulCurrent_a) {
      failing = failing || std::abs(measured) < 0.25 * std::abs(expected);
      healthy = !stuck && std::abs(measured - expected) < 0.35 * std::abs(expected) + 0.1;
    }
    if (failing) {
      failure_evidence_[w] = std::min(failure_evidence_[w] + 1, tuning_.failure_evidence_ticks);
      recovery_evidence_[w] = 0;
    } else if (healthy) {
      failure_evidence_[w] = std::max(failure_evidence_[w] - 2, 0);
      recovery_evidence_[w] = std::min(recovery_evidence_[w] + 1, tuning_.recovery_evidence_ticks);
    }
    // Hysteresis: a short burst of evidence cannot flip the state either way.
    if (!failed_.test(w) && failure_evidence_[w] >= tuning_.failure_evidence_ticks) {
      failed_.set(w);
      recovery_evidence_[w] = 0;
    } else if (failed_.test(w) && recovery_evidence_[w] >= tuning_.recovery_evidence_ticks) {
      failed_.reset(w);
      failure_evidence_[w] = 0;
    }
  }
}

void Controller::detect_slip(const ControllerInput& input) {
  // §9: consistent speeds satisfy (I − D D⁺) m = 0; a residual above the noise, for a few
  // ticks in a row, says a wheel slips. With 4 wheels it cannot say which (one residual
  // direction): the gyro can — the wheel whose removal makes the rest agree with it.
  const double radius = model_.layout.contact_radius_m;
  double evidence = 0.0;
  if (n_ >= 4) {
    residual_norm_ = kinematics_.slip_residual_norm(rim_speed_mps_);
    evidence = residual_norm_;
  } else {
    // Three wheels: no redundancy; only the gyro can disagree with them.
    residual_norm_ = 0.0;
    evidence = std::abs(kinematics_.body_velocity(rim_speed_mps_).z() - radius * input.gyro_radps);
  }
  const bool above = history_size_ > tuning_.speed_window_ticks && evidence > slip_threshold_mps_;
  if (above) {
    ++slip_ticks_;
    clear_ticks_ = 0;
  } else {
    ++clear_ticks_;
    slip_ticks_ = 0;
  }
  if (!slip_detected_ && slip_ticks_ >= tuning_.slip_persistence_ticks) slip_detected_ = true;
  if (slip_detected_ && clear_ticks_ >= tuning_.slip_clear_ticks) slip_detected_ = false;

  if (above && n_ >= 4) {
    // Blame the wheel whose removal best explains the measurements, smoothed over ticks.
    const double gyro_rim = radius * input.gyro_radps;
    const double gyro_sigma = radius * std::max(model_.gyro_noise_radps, 1e-3) + 0.5 * slip_threshold_mps_;
    const double residual_sigma = 0.5 * slip_threshold_mps_;
    double best = 0.0;
    int best_wheel = -1;
    for (int i = 0; i < n_; ++i) {
      const auto w = static_cast<std::size_t>(i);
      const double rest = (residual_without_[w] * rim_speed_mps_).norm() / residual_sigma;
      const double turn = ((estimate_without_[w] * rim_speed_mps_).z() - gyro_rim) / gyro_sigma;
      double& smoothed = isolation_score_[w];
      smoothed = 0.8 * smoothed + 0.2 * (rest * rest + turn * turn);
      if (best_wheel < 0 || smoothed < best) {
        best = smoothed;
        best_wheel = i;
      }
    }
    slipping_wheel_ = best_wheel;
  }
  if (!slip_detected_ && !above) {
    slipping_wheel_ = -1;
    isolation_score_.fill(0.0);
  }

  // §10: reduce the torque on the slipping wheel until it grips; restore it slowly after.
  for (int i = 0; i < n_; ++i) {
    double& scale = grip_scale_[static_cast<std::size_t>(i)];
    scale = (slip_detected_ && i == slipping_wheel_) ? std::max(0.0, scale - 0.2) : std::min(1.0, scale + 0.05);
  }
}

void Controller::estimate(const ControllerInput& input) {
  // v = D⁺ m, which already discards the inconsistent part of m (§10); with a slipping
  // wheel isolated, leave it out altogether. Rotation is fused with the gyro.
  kinematics::BodyVector v = (slip_detected_ && slipping_wheel_ >= 0)
                                 ? kinematics::BodyVector(estimate_without_[static_cast<std::size_t>(slipping_wheel_)] * rim_speed_mps_)
                                 : kinematics_.body_velocity(rim_speed_mps_);
  v.z() = kGyroWeight * model_.layout.contact_radius_m * input.gyro_radps + (1.0 - kGyroWeight) * v.z();
  velocity_estimate_ = v;
}

void Controller::control(const ControllerInput& input) {
  const double h = period_s_;
  const double radius = model_.layout.contact_radius_m;
  const auto mask = static_cast<std::size_t>(failed_.to_ulong());
  const Capability& capability = capabilities_[mask];
  // While a wheel slips, the others take over its share (§10/§11): allocate as if it were
  // out, if the rest is still omnidirectional.
  std::size_t drive_mask = mask;
  if (slip_detected_ && slipping_wheel_ >= 0) {
    const std::size_t without = mask | (std::size_t{1} << slipping_wheel_);
    if (allocations_[without].omnidirectional()) drive_mask = without;
  }
  const kinematics::DegradedAllocation& allocation = allocations_[drive_mask];

  // Watchdog: a command older than the limit is no command; brake to a stop.
  const double age_s = input.tick >= input.command_issued_tick
                           ? static_cast<double>(input.tick - input.command_issued_tick) * h
                           : 0.0;
  const bool braking = age_s > tuning_.watchdog_s;
  kinematics::BodyVector target =
      braking ? kinematics::BodyVector::Zero() : kinematics_.body_vector(input.vx_mps, input.vy_mps, input.omega_radps);
  if (!capability.omnidirectional) target = allocation.achievable_part(target);

  // Reference ramps: translation and rotation each with their own acceleration limit.
  const kinematics::BodyVector previous = reference_;
  const double ramp = braking ? tuning_.brake_deceleration_mps2 : tuning_.max_acceleration_mps2;
  const double max_step = ramp * std::max(capability.speed_scale, 0.2) * h;
  Eigen::Vector2d step_xy = target.head<2>() - reference_.head<2>();
  if (step_xy.norm() > max_step) step_xy *= max_step / step_xy.norm();
  reference_.head<2>() += step_xy;
  const double max_turn = tuning_.max_angular_acceleration_radps2 * radius * h * (braking ? 2.0 : 1.0);
  reference_.z() += std::clamp(target.z() - reference_.z(), -max_turn, max_turn);
  const kinematics::BodyVector feed_forward = (reference_ - previous) / h;

  // Two PI controllers, superposed (§5): translation without rotation, rotation without
  // translation, each through the (possibly degraded) minimum-norm allocation.
  const kinematics::BodyVector error = reference_ - velocity_estimate_;
  const kinematics::BodyVector a_translation(
      feed_forward.x() + tuning_.translation_kp_per_s * error.x() + tuning_.translation_ki_per_s2 * integral_.x(),
      feed_forward.y() + tuning_.translation_kp_per_s * error.y() + tuning_.translation_ki_per_s2 * integral_.y(), 0.0);
  const kinematics::BodyVector a_rotation(
      0.0, 0.0, feed_forward.z() + tuning_.rotation_kp_per_s * error.z() + tuning_.rotation_ki_per_s2 * integral_.z());
  kinematics::WheelVector forces = allocation.forces(a_translation) + allocation.forces(a_rotation);

  // Probing (§10): now and then, add forces along the kernel of C_α — they cancel through
  // the chassis, so the robot does not move, but every motor must draw current, so one
  // that cannot (open) is found even while the robot stands still. With a motor already
  // failed (or 3 wheels) there is no such null force; then only motion gives evidence.
  const bool probing =
      std::fmod(static_cast<double>(input.tick - first_tick_) * h, tuning_.probe_period_s) < tuning_.probe_duration_s;
  // Only while the motors are nearly idle: a motor that drives gives evidence anyway.
  if (probing && failed_.none() && kinematics_.force_kernel().cols() > 0 &&
      forces.cwiseAbs().maxCoeff() < tuning_.probe_force_n) {
    const kinematics::WheelVector null_force = kinematics_.force_kernel().col(0);
    forces += tuning_.probe_force_n / null_force.cwiseAbs().maxCoeff() * null_force;
  }

  // Traction limit (§7): no wheel is asked for more than its critical force μ·Nᵢ, less on
  // a wheel that slips; the whole force vector is scaled so the motion keeps its
  // direction. Nᵢ follows the acceleration (load shifts to the wheels behind it), and the
  // acceleration follows the scale: a few damped fixed-point steps from static loads find
  // the largest scale that is consistent with the loads it causes.
  const double margin = braking ? tuning_.brake_traction_margin : tuning_.traction_margin;
  const kinematics::BodyVector demanded = kinematics_.acceleration(forces);
  const double mass = model_.layout.mass_kg;
  auto scale_for = [&](const kinematics::BodyVector& acceleration) {
    const kinematics::WheelVector loads =
        load_distribution_ * Eigen::Vector3d(mass * 9.81, -mass * model_.centre_of_mass_height_m * acceleration.x(),
                                             -mass * model_.centre_of_mass_height_m * acceleration.y());
    double result = 1.0;
    for (int i = 0; i < n_; ++i) {
      if (forces(i) == 0.0) continue;
      const double critical = model_.floor_friction > 0.0 ? model_.floor_friction * std::max(loads(i), 0.0)
                                                          : model_.critical_force_n;
      const double limit = margin * critical * grip_scale_[static_cast<std::size_t>(i)];
      if (std::abs(forces(i)) > limit) result = std::min(result, limit / std::abs(forces(i)));
    }
    return result;
  };
  double scale = scale_for(kinematics::BodyVector::Zero());
  const double static_scale = scale;
  for (int iteration = 0; iteration < 4; ++iteration) scale = 0.5 * (scale + scale_for(scale * demanded));
  scale = std::min(scale, scale_for(scale * demanded));  // end on the safe side
  scale = std::max(scale, 0.3 * static_scale);
  forces *= scale;
  // Anti-windup: integrate only while the output is not limited.
  if (scale >= 1.0) {
    integral_ += error * h;
    integral_ = integral_.cwiseMax(-0.5).cwiseMin(0.5);
  }

  // Forces to voltages through the motor model (§8): the torque each wheel needs (its
  // traction plus its own inertia's share of the acceleration) as current, plus the
  // back-EMF of its present speed. A slipping wheel is driven towards the speed that
  // matches the robot's motion, so it grips again.
  const kinematics::WheelVector wheel_acceleration =
      kinematics_.speed_increment_coupling() * forces / model_.layout.wheel_radius_m;
  const kinematics::WheelVector consistent = kinematics_.wheel_speeds(velocity_estimate_) / model_.layout.wheel_radius_m;
  for (int i = 0; i < n_; ++i) {
    const auto w = static_cast<std::size_t>(i);
    const bool slipping = slip_detected_ && i == slipping_wheel_;
    const double speed = slipping ? consistent(i) : wheel_speed_radps_(i);
    double voltage = wheel_back_emf_ * speed;
    if (failed_.test(w)) {
      // No torque asked of a dead motor (its force is exactly zero); probe it now and then
      // so a motor that comes back is noticed.
      if (probing) voltage += tuning_.probe_voltage_v;
    } else {
      const double torque = model_.layout.wheel_radius_m * forces(i) + model_.wheel_inertia_kg_m2 * wheel_acceleration(i);
      const double current = std::clamp(torque / wheel_torque_constant_, -model_.current_limit_a, model_.current_limit_a);
      voltage += model_.winding_resistance_ohm * current;
    }
    voltage = std::clamp(voltage, -model_.supply_voltage_v, model_.supply_voltage_v);
    sent_voltages_v_[input.tick % sent_ticks_.size()][w] = voltage;
    output_.voltages_v[w] = voltage;
    output_.wheel_health[w] = failed_.test(w) ? WheelHealth::failed : slipping ? WheelHealth::slipping : WheelHealth::ok;
  }
  sent_ticks_[input.tick % sent_ticks_.size()] = input.tick + 1;
  output_.kick_speed_mps = braking ? 0.0 : std::max(0.0, input.kick_speed_mps);
  output_.dribbler_on = !braking && input.dribbler_on;
  output_.slip_residual_mps = residual_norm_;
  output_.estimated_vx_mps = velocity_estimate_.x();
  output_.estimated_vy_mps = velocity_estimate_.y();
  output_.estimated_omega_radps = velocity_estimate_.z() / radius;
  output_.capability = capability;
  output_.watchdog_braking = braking;
}

}  // namespace omni::agent
