#include "robot_agent/controller.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/Geometry>

#include "core/checks.hpp"
#include "core/exact_math.hpp"
#include "kinematics/layout_analysis.hpp"
#include "kinematics/least_squares.hpp"
#include "kinematics/static_loads.hpp"
#include "kinematics/traction_shares.hpp"

namespace omni::agent {
namespace {

constexpr double kPi = std::numbers::pi;
// Above this share of the driver's current limit the current is clamped and no longer
// follows the voltage: such ticks say nothing about the motor.
constexpr double kNearCurrentLimit = 0.85;
// Locked-motor evidence: the firmware asks the motor for at least this current, its wheel
// turns slower than the first figure and the robot moves faster than the others.
constexpr double kLockedCurrent_a = 0.15;
constexpr double kLockedWheelSpeed_radps = 0.5;
constexpr double kMovingSpeed_mps = 0.15;
// A wheel the other wheels say should turn this fast while it does not is dragged.
constexpr double kDraggedSpeed_radps = 2.0;
// … or the reference asks it to turn this fast.
constexpr double kAskedSpeed_radps = 2.0;
constexpr double kMovingYawRate_radps = 0.5;
// A wheel driven with at least this share of its static grip's current, whose speed rises
// at more than the second share of what that torque gives its own inertia, carries no load.
constexpr double kFreeSpinCurrentShare = 0.2;
constexpr double kFreeSpinShare = 0.7;
// The rotation PI integrates while the traction limit cuts the forces by less than this.
constexpr double kIntegrateTurnAboveScale = 0.98;
// A slipping wheel the others cannot stand in for keeps this share of its grip limit.
constexpr double kIrreplaceableGrip = 0.4;
// The gyro is trusted this much in the fused yaw rate: it does not slip.
constexpr double kGyroWeight = 0.8;
// The inertial witness (the accelerometer integrated) follows the wheels' estimate with
// this rate while they agree: a slip that builds up faster than the rate times the
// threshold below shows as a disagreement, a bias b as a steady b / rate only. The bias is
// learnt quickly while the robot stands (told to, and its wheels still), slowly otherwise;
// while a wheel slips the witness follows the estimate without the blamed wheel, slowly.
constexpr double kInertialGain_per_s = 5.0;
constexpr double kBiasGainStanding_per_s2 = 5.0;
constexpr double kBiasGain_per_s2 = 0.2;
constexpr double kInertialGainWhileSlipping_per_s = 0.3;
// A disagreement between the wheels' (vx, vy) and the inertial witness above this is a
// slip [m/s] (what the wheels cannot see themselves: all of them slipping together, or a
// wheel without load turned along with the rest).
constexpr double kInertialSlipThreshold_mps = 0.05;
// Naming a free-spinning wheel as the slipping one (4 wheels): a spin-up within the last
// kFreeSpinNaming_s, of a wheel with at least kFreeSpinDominance of the spin-ups of the
// last few seconds (each counts 1, forgotten over kFreeSpinMemory_s).
constexpr double kFreeSpinNaming_s = 0.3;
constexpr double kFreeSpinMemory_s = 2.0;
constexpr double kFreeSpinDominance = 0.8;
// … and on 3 wheels, the wheel with at least this many times the spin-ups of any other.
constexpr double kThreeWheelSpinUpLead = 2.0;

Status positive(const char* name, double value) { return require_positive("robot model", name, value); }

// The directions the speed scale is sampled in, and the healthy robot's effective motor
// count in each (the same for every subset of failed motors: worked out once).
constexpr int kScaleDirections = 72;  // every 5°
double scale_direction(int index) { return index * 5 * kPi / 180.0; }

std::array<double, kScaleDirections> healthy_counts(const kinematics::Kinematics& k) {
  std::array<double, kScaleDirections> counts{};
  for (int d = 0; d < kScaleDirections; ++d) {
    counts[static_cast<std::size_t>(d)] = kinematics::effective_motor_count(k, scale_direction(d));
  }
  return counts;
}

Capability capability_for(const kinematics::Kinematics& k, const kinematics::DegradedAllocation& allocation,
                          const std::array<double, kScaleDirections>& healthy) {
  Capability capability;
  capability.omnidirectional = allocation.omnidirectional();
  capability.achievable_motions = allocation.achievable_motions();
  // Speed scale: the degraded robot's force in a direction over the healthy robot's, in
  // the weakest direction (omnidirectional) or the best remaining one (not).
  auto ratio_with = [&](double direction, double full) {
    const double left = kinematics::effective_motor_count(k, direction, allocation.failed());
    return full > 0.0 ? left / full : 0.0;
  };
  auto ratio = [&](double direction) { return ratio_with(direction, kinematics::effective_motor_count(k, direction)); };
  double weakest = 1.0;
  double best = 0.0;
  for (int d = 0; d < kScaleDirections; ++d) {
    const double r = ratio_with(scale_direction(d), healthy[static_cast<std::size_t>(d)]);
    weakest = std::min(weakest, r);
    best = std::max(best, r);
  }
  if (!capability.omnidirectional) {
    // Without every direction, the translation the robot can still make without turning
    // is one line in closed form: the combination of the achievable motions whose
    // rotation cancels. Sampling would miss it (it is seldom a multiple of 5°).
    const kinematics::BodyBasis& a = capability.achievable_motions;
    Eigen::Vector3d line = Eigen::Vector3d::Zero();
    if (a.cols() >= 2) line = a.col(0) * a(2, 1) - a.col(1) * a(2, 0);
    if (a.cols() == 1 && std::abs(a(2, 0)) < 1e-9) line = a.col(0);
    const bool whole_plane = a.cols() >= 2 && std::abs(a(2, 0)) < 1e-9 && std::abs(a(2, 1)) < 1e-9;
    if (!whole_plane && std::hypot(line.x(), line.y()) > 1e-9) {
      const double direction = std::atan2(line.y(), line.x());
      best = std::max(ratio(direction), ratio(direction + kPi));
    }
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
                                    std::pair{"accelerometer_noise_mps2", accelerometer_noise_mps2},
                                    std::pair{"accelerometer_bias_mps2", accelerometer_bias_mps2},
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
  for (const auto& [name, value] : {std::pair{"failure_evidence_ticks", tuning.failure_evidence_ticks},
                                    std::pair{"recovery_evidence_ticks", tuning.recovery_evidence_ticks},
                                    std::pair{"locked_evidence_ticks", tuning.locked_evidence_ticks},
                                    std::pair{"locked_test_ticks", tuning.locked_test_ticks},
                                    std::pair{"locked_retest_ticks", tuning.locked_retest_ticks},
                                    std::pair{"encoder_evidence_ticks", tuning.encoder_evidence_ticks},
                                    std::pair{"encoder_recovery_ticks", tuning.encoder_recovery_ticks}}) {
    if (value < 1 || value > 100000) return Error{std::string("tuning: ") + name + " must be 1 … 100000"};
  }
  if (!std::isfinite(tuning.excitation_v) || tuning.excitation_v < 0.0 || tuning.excitation_v > 2.0) {
    return Error{"tuning: excitation_v must be 0 … 2 V"};
  }
  if (!std::isfinite(tuning.locked_test_grip_factor) || tuning.locked_test_grip_factor < 1.0 ||
      tuning.locked_test_grip_factor > 5.0) {
    return Error{"tuning: locked_test_grip_factor must be 1 … 5"};
  }
  if (!std::isfinite(tuning.encoder_disagreement_radps) || tuning.encoder_disagreement_radps <= 0.0) {
    return Error{"tuning: encoder_disagreement_radps must be a finite number > 0"};
  }
  Result<kinematics::Kinematics> k = kinematics::Kinematics::create(model.layout);
  if (!k) return k.error();
  return Controller(model, control_period_s, tuning, std::move(k).value());
}

Controller::Controller(const RobotModel& model, double period_s, const ControllerTuning& tuning,
                       kinematics::Kinematics kinematics)
    : model_(model), period_s_(period_s), tuning_(tuning), kinematics_(std::move(kinematics)) {
  n_ = kinematics_.wheel_count();
  for (Eigen::Vector2d& v : velocity_history_) v.setZero();  // (Eigen leaves its vectors uninitialised)
  velocity_history_tick_.fill(~std::uint64_t{0});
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
  const std::array<double, kScaleDirections> healthy = healthy_counts(kinematics_);
  for (int mask = 0; mask < subsets; ++mask) {
    std::vector<int> failed;
    for (int i = 0; i < n_; ++i) {
      if (mask & (1 << i)) failed.push_back(i);
    }
    allocations_.push_back(kinematics::DegradedAllocation::create(kinematics_, failed).value());
    capabilities_.push_back(capability_for(kinematics_, allocations_.back(), healthy));
  }

  // Estimates without each wheel, for isolating a slipping one (n ≥ 4: the rest still
  // determine the motion).
  const Eigen::MatrixXd d = kinematics_.velocity_coupling();
  for (int i = 0; i < n_; ++i) {
    estimate_without_[static_cast<std::size_t>(i)] = kinematics::BodyFromWheel::Zero(3, n_);
    residual_without_[static_cast<std::size_t>(i)] = kinematics::WheelFromWheel::Zero(n_, n_);
    if (n_ == 3) {
      // Three wheels: the other two give (vx, vy) once R·ω is known (from the gyro).
      Eigen::Matrix2d rows;
      for (int r = 0, row = 0; r < n_; ++r) {
        if (r != i) rows.row(row++) = d.row(r).head<2>();
      }
      two_wheel_ok_[static_cast<std::size_t>(i)] = std::abs(rows.determinant()) >= 1e-3;
      if (two_wheel_ok_[static_cast<std::size_t>(i)]) two_wheel_inverse_[static_cast<std::size_t>(i)] = rows.inverse();
    }
    if (n_ < 4) continue;
    Eigen::MatrixXd reduced(n_ - 1, 3);
    for (int r = 0, row = 0; r < n_; ++r) {
      if (r != i) reduced.row(row++) = d.row(r);
    }
    const Eigen::MatrixXd pinv = kinematics::least_squares_inverse(reduced);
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

  const double weight = model_.layout.mass_kg * 9.81;
  moment_per_mps2_ = -model_.layout.mass_kg * model_.centre_of_mass_height_m;
  auto rows_of = [&](const kinematics::WheelFromBody& distribution) {
    LoadRows rows;
    for (int i = 0; i < n_; ++i) {
      const auto w = static_cast<std::size_t>(i);
      rows.weight[w] = distribution(i, 0) * weight;
      rows.x[w] = distribution(i, 1);
      rows.y[w] = distribution(i, 2);
    }
    return rows;
  };
  const kinematics::WheelFromBody load_distribution = kinematics::static_load_distribution(model_.layout);
  load_rows_ = rows_of(load_distribution);
  for (int i = 0; i < n_ && n_ >= 4; ++i) {
    const auto w = static_cast<std::size_t>(i);
    kinematics::WheelMask lifted;
    lifted.set(w);
    const kinematics::WheelFromBody without = kinematics::static_load_distribution(model_.layout, lifted);
    load_rows_without_[w] = rows_of(without);
    const kinematics::WheelVector standing = without.col(0);
    stands_without_[w] = true;
    for (int j = 0; j < n_; ++j) {
      if (j != i && standing(j) <= 0.0) stands_without_[w] = false;
    }
  }

  // The excitation's current step 2V/R must stand 8 current-noise deviations of a
  // difference (√2 σ) clear of zero; raise the tuned amplitude if the sensor needs it.
  const double noise_step_a = std::sqrt(2.0) * model_.current_noise_a;
  excitation_gate_a_ = std::max(6.0 * noise_step_a, 0.02);
  excitation_v_ = std::max(tuning_.excitation_v, 0.5 * 8.0 * noise_step_a * model_.winding_resistance_ohm);
  excitation_v_ = std::min(excitation_v_, 0.1 * model_.supply_voltage_v);
  // No motor turns its wheel faster than twice its no-load speed at full supply.
  max_wheel_speed_radps_ = 2.0 * model_.supply_voltage_v / wheel_back_emf_;
  max_counts_per_s_ = max_wheel_speed_radps_ * counts_per_wheel_rad_;

  // The current whose torque equals a wheel's grip on the floor at its static load.
  const kinematics::WheelVector static_loads = load_distribution * Eigen::Vector3d(weight, 0.0, 0.0);
  static_grip_current_a_ = kinematics::WheelVector::Zero(n_);
  for (int i = 0; i < n_; ++i) {
    static_grip_current_a_(i) = critical_force_at(static_loads(i)) * model_.layout.wheel_radius_m / wheel_torque_constant_;
  }

  wheel_speed_radps_ = kinematics::WheelVector::Zero(n_);
  encoder_speed_radps_ = kinematics::WheelVector::Zero(n_);
  raw_encoder_speed_radps_ = kinematics::WheelVector::Zero(n_);
  rim_speed_mps_ = kinematics::WheelVector::Zero(n_);
  grip_scale_.fill(1.0);
  motor_speed_radps_.fill(std::nan(""));
  for (auto& row : motor_speed_history_) row.fill(std::nan(""));
}

const ControllerOutput& Controller::tick(const ControllerInput& input) {
  measure(input);
  window_turn_ = Eigen::Rotation2Dd(-input.gyro_radps * window_age_s()).toRotationMatrix();
  detect_failures(input);
  check_encoders(input);
  detect_slip(input);
  estimate(input);
  control(input);
  return output_;
}

void Controller::measure(const ControllerInput& input) {
  // Time since the last tick this firmware saw, from the tick numbers: a lost tick must
  // not make the wheels look faster.
  const std::uint64_t gap = started_ && input.tick > last_tick_ ? input.tick - last_tick_ : 1;
  consecutive_ = started_ && gap == 1;
  dt_s_ = static_cast<double>(std::min<std::uint64_t>(gap, 1000)) * period_s_;

  // The voltage that drove each motor during the last step, and the motor equation's
  // wheel speed from it: (V − R I) / k_e — known while the motor drives and its current
  // is not clamped by the driver.
  const std::uint64_t applied = input.applied_output_tick_plus_one;
  const std::size_t slot = applied > 0 ? static_cast<std::size_t>((applied - 1) % sent_ticks_.size()) : 0;
  const bool known = applied > 0 && sent_ticks_[slot] == applied;  // stored as tick + 1

  const int capacity = static_cast<int>(count_history_.size());
  history_head_ = (history_head_ + 1) % capacity;
  const auto head = static_cast<std::size_t>(history_head_);
  for (int i = 0; i < n_; ++i) {
    const auto w = static_cast<std::size_t>(i);
    const double voltage = known ? sent_voltages_v_[slot][w] : 0.0;
    const double current = input.motor_current_a[w];
    const bool clamped = std::abs(current) > kNearCurrentLimit * model_.current_limit_a;
    // (Bounded by what any motor can do: a current sensor that reads nonsense must not
    // carry the count anywhere.)
    motor_speed_history_[head][w] =
        known && !failed_.test(w) && !clamped
            ? std::clamp((voltage - model_.winding_resistance_ohm * current) / wheel_back_emf_, -max_wheel_speed_radps_,
                         max_wheel_speed_radps_)
            : std::nan("");
    // Encoder plausibility: a step no motor could make is not motion. The trusted count
    // then advances by what the motor says instead, as it does for a failed encoder.
    const std::int64_t raw = input.encoder_counts[w];
    // The difference wraps like the counter does (no overflow whatever the counts say).
    const auto step = started_ ? static_cast<std::int64_t>(static_cast<std::uint64_t>(raw) -
                                                           static_cast<std::uint64_t>(last_raw_count_[w]))
                               : std::int64_t{0};
    implausible_[w] = std::abs(static_cast<double>(step)) > max_counts_per_s_ * dt_s_ + 4.0;
    last_raw_count_[w] = raw;
    if (!started_) {
      trusted_count_[w] = 0;  // only differences matter; from 0 they cannot overflow
    } else if (implausible_[w] || encoder_failed_.test(w)) {
      const double estimate = std::isnan(motor_speed_radps_[w]) ? wheel_speed_radps_(i) : motor_speed_radps_[w];
      const double speed = std::isfinite(estimate) ? std::clamp(estimate, -max_wheel_speed_radps_, max_wheel_speed_radps_) : 0.0;
      trusted_count_[w] += llround_exact(speed * dt_s_ * counts_per_wheel_rad_);
    } else {
      trusted_count_[w] += step;
    }
  }
  count_history_[head] = trusted_count_;
  raw_count_history_[head] = last_raw_count_;
  tick_history_[head] = input.tick;
  history_size_ = std::min(history_size_ + 1, capacity);
  started_ = true;
  last_tick_ = input.tick;

  const int window = std::min(tuning_.speed_window_ticks, history_size_ - 1);
  if (window <= 0) {
    wheel_speed_radps_.setZero();
    encoder_speed_radps_.setZero();
    raw_encoder_speed_radps_.setZero();
    rim_speed_mps_.setZero();
    return;
  }
  const auto then_index = static_cast<std::size_t>((history_head_ - window + capacity) % capacity);
  const auto& now = count_history_[head];
  const auto& then = count_history_[then_index];
  // Over the ticks that really passed; a tick number seen twice, or going back (a
  // confused or hostile server), counts as the window's nominal span instead.
  const std::uint64_t ticks_passed = tick_history_[head] > tick_history_[then_index]
                                         ? tick_history_[head] - tick_history_[then_index]
                                         : static_cast<std::uint64_t>(window);
  const double span_s = static_cast<double>(ticks_passed) * period_s_;
  for (int i = 0; i < n_; ++i) {
    const auto w = static_cast<std::size_t>(i);
    const std::int64_t trusted_step = now[w] - then[w];
    wheel_speed_radps_(i) = static_cast<double>(trusted_step) / counts_per_wheel_rad_ / span_s;
    encoder_speed_radps_(i) = wheel_speed_radps_(i);
    // What the encoder itself says, whatever the firmware trusts (wraps like the counter):
    // the trusted difference itself, unless the window holds an implausible step or a
    // failed encoder's ticks — then the same arithmetic on its own difference.
    const auto raw_step = static_cast<std::int64_t>(static_cast<std::uint64_t>(raw_count_history_[head][w]) -
                                                    static_cast<std::uint64_t>(raw_count_history_[then_index][w]));
    raw_encoder_speed_radps_(i) = raw_step == trusted_step ? wheel_speed_radps_(i)
                                                           : static_cast<double>(raw_step) / counts_per_wheel_rad_ / span_s;
    // The motor equation's speed over the same ticks (NaN if any tick did not give one).
    double sum = 0.0;
    for (int k = 0; k < window; ++k) {
      sum += motor_speed_history_[static_cast<std::size_t>((history_head_ - k + capacity) % capacity)][w];
    }
    motor_speed_radps_[w] = sum / window;
  }
}

void Controller::detect_failures(const ControllerInput& input) {
  // §11: a dead motor rolls consistently, so the residual cannot see it; its current can.
  // Every voltage carries an excitation that alternates each tick, so from one tick to
  // the next the current of a motor that drives changes by ΔV / R (its speed hardly
  // changes in a millisecond); an open motor's does not change at all. Each tick's gain
  // g = ΔI / (ΔV / R) is evidence, clipped to ±1 so no single tick decides, summed with a
  // floor at zero (a CUSUM): `failure_evidence_ticks` of net evidence ⇒ failed.
  const std::uint64_t applied = input.applied_output_tick_plus_one;
  const std::size_t slot = applied > 0 ? static_cast<std::size_t>((applied - 1) % sent_ticks_.size()) : 0;
  const bool known = applied > 0 && sent_ticks_[slot] == applied;
  const bool moving = hypot_above(velocity_estimate_.x(), velocity_estimate_.y(), kMovingSpeed_mps) ||
                      std::abs(input.gyro_radps) > kMovingYawRate_radps;
  for (int i = 0; i < n_; ++i) {
    const auto w = static_cast<std::size_t>(i);
    const double voltage = known ? sent_voltages_v_[slot][w] : 0.0;
    const double current = input.motor_current_a[w];
    bool followed = false;
    if (known && last_applied_known_ && consecutive_) {
      const double step_a = (voltage - last_applied_v_[w]) / model_.winding_resistance_ohm;
      const double limit = kNearCurrentLimit * model_.current_limit_a;
      const double expected = (voltage - wheel_back_emf_ * wheel_speed_radps_(i)) / model_.winding_resistance_ohm;
      const bool clamped = std::abs(current) > limit || std::abs(last_current_a_[w]) > limit || std::abs(expected) > limit;
      if (std::abs(step_a) >= excitation_gate_a_ && !clamped) {
        const double gain = (current - last_current_a_[w]) / step_a;
        const double evidence = std::clamp((0.5 - gain) / 0.25, -1.0, 1.0);
        failure_evidence_[w] = std::max(0.0, failure_evidence_[w] + evidence);
        recovery_evidence_[w] = failed_.test(w) ? std::max(0.0, recovery_evidence_[w] - evidence) : 0.0;
        followed = gain > 0.75;
      }
    }
    alive_ticks_[w] = followed ? 0 : std::min(alive_ticks_[w] + 1, 1 << 20);
    last_applied_v_[w] = voltage;
    last_current_a_[w] = current;

    // A locked motor draws the current it is asked for, but its wheel does not turn
    // while the rest of the robot moves — nor when pulsed above its grip (see tuning).
    const bool still = std::abs(encoder_speed_radps_(i)) < kLockedWheelSpeed_radps &&
                       (std::isnan(motor_speed_radps_[w]) || std::abs(motor_speed_radps_[w]) < 2.0 * kLockedWheelSpeed_radps);
    bool locked = false;
    // A wheel that spun up as if it carried nothing of late turns freely (lifted): its
    // standing still is its torque cut, not a lock.
    const bool spun_up_freely =
        spun_up_tick_[w] > 0 && input.tick >= spun_up_tick_[w] && static_cast<double>(input.tick - spun_up_tick_[w]) * period_s_ <= kFreeSpinNaming_s;
    if (locked_retest_wait_[w] > 0) --locked_retest_wait_[w];
    if (locked_test_left_[w] > 0) {
      // Turned, by its encoder or by the motor equation (its back-EMF): a wheel the motor
      // turns while its encoder does not see it has a dead encoder, not a locked motor.
      locked_test_turned_[w] = locked_test_turned_[w] || std::abs(encoder_speed_radps_(i)) > 2.0 * kLockedWheelSpeed_radps;
      locked_test_motor_turned_[w] = locked_test_motor_turned_[w] || std::abs(motor_speed_radps_[w]) > 2.0 * kLockedWheelSpeed_radps;
      if (--locked_test_left_[w] == 0) {
        locked = !locked_test_turned_[w] && !locked_test_motor_turned_[w];
        if (!locked_test_turned_[w] && locked_test_motor_turned_[w] && !encoder_failed_.test(w)) {
          encoder_evidence_[w] = tuning_.encoder_evidence_ticks;
          fail_encoder(i);
        }
        locked_retest_wait_[w] = tuning_.locked_retest_ticks;
        locked_evidence_[w] = 0;
      }
    } else if (!failed_.test(w) && !encoder_failed_.test(w) && still && moving && !spun_up_freely &&
               (std::abs(last_commanded_current_a_[w]) > kLockedCurrent_a ||
                std::abs(dragged_speed(i, input.gyro_radps)) > kDraggedSpeed_radps ||
                std::abs(kinematics_.velocity_coupling().row(i).dot(reference_)) > kAskedSpeed_radps * model_.layout.wheel_radius_m ||
                (slip_detected_ && slipping_wheel_ == i))) {
      // Not turning while it is driven, dragged over the floor by the others, asked to turn
      // by the reference, or named as the slipping wheel — and it has not just spun up
      // freely (a lifted wheel whose torque is cut stands too): the pulse test tells.
      if (++locked_evidence_[w] >= tuning_.locked_evidence_ticks && locked_retest_wait_[w] == 0) {
        locked_test_left_[w] = tuning_.locked_test_ticks;
        locked_test_turned_[w] = false;
        locked_test_motor_turned_[w] = false;
        locked_test_sign_[w] = std::abs(last_commanded_current_a_[w]) > kLockedCurrent_a
                                   ? std::copysign(1.0, last_commanded_current_a_[w])
                                   : std::copysign(1.0, dragged_speed(i, input.gyro_radps));
      }
    } else {
      locked_evidence_[w] = std::max(locked_evidence_[w] - 2, 0);
    }

    if (!failed_.test(w) && (failure_evidence_[w] >= tuning_.failure_evidence_ticks || locked)) {
      failed_.set(w);
      locked_.set(w, locked && failure_evidence_[w] < tuning_.failure_evidence_ticks);
      recovery_evidence_[w] = 0.0;
    } else if (failed_.test(w) && locked_.test(w)) {
      // Its current always follows: it is back when its wheel turns again.
      recovery_evidence_[w] = std::abs(encoder_speed_radps_(i)) > 2.0 * kLockedWheelSpeed_radps ? recovery_evidence_[w] + 1 : 0.0;
      if (recovery_evidence_[w] >= tuning_.locked_test_ticks) {
        failed_.reset(w);
        locked_.reset(w);
        failure_evidence_[w] = 0.0;
        locked_evidence_[w] = 0;
      }
    } else if (failed_.test(w) && recovery_evidence_[w] >= tuning_.recovery_evidence_ticks) {
      failed_.reset(w);
      failure_evidence_[w] = 0.0;
      locked_evidence_[w] = 0;
    }
  }
  last_applied_known_ = known;
}

kinematics::WheelVector Controller::loads_at(const Eigen::Vector2d& acceleration, int unloaded) const {
  const double moment_x = moment_per_mps2_ * acceleration.x();
  const double moment_y = moment_per_mps2_ * acceleration.y();
  kinematics::WheelVector loads(n_);
  for (int i = 0; i < n_; ++i) loads(i) = load_at(i, moment_x, moment_y, unloaded);
  return loads;
}

double Controller::load_at(int wheel, double moment_x, double moment_y, int unloaded) const {
  const double load = load_rows_.at(wheel, moment_x, moment_y);
  if (unloaded < 0) return load;
  return std::min(load, load_rows_without_[static_cast<std::size_t>(unloaded)].at(wheel, moment_x, moment_y));
}

void Controller::fail_encoder(int wheel) {
  encoder_failed_.set(static_cast<std::size_t>(wheel));
  encoder_recovery_[static_cast<std::size_t>(wheel)] = 0;  // trusted again only after agreeing anew
}

double Controller::dragged_speed(int wheel, double gyro_radps) const {
  // The wheel speed the other wheels' motion implies: with 4 wheels or more they
  // determine it; with 3, the other two and the gyro do.
  const auto w = static_cast<std::size_t>(wheel);
  kinematics::BodyVector others;
  if (n_ >= 4) {
    others = estimate_without_[w] * rim_speed_mps_;
  } else {
    const double gyro_rim = model_.layout.contact_radius_m * gyro_radps;
    Eigen::Vector2d xy;
    if (!xy_without(wheel, gyro_rim, xy)) return 0.0;
    others = kinematics::BodyVector(xy.x(), xy.y(), gyro_rim);
  }
  return kinematics_.velocity_coupling().row(wheel).dot(others) / model_.layout.wheel_radius_m;
}

void Controller::check_encoders(const ControllerInput& input) {
  (void)input;
  // An encoder is judged against the motor equation, and only while the motor's current
  // proves it drives (it followed the excitation within the last few ticks).
  const int window = std::max(1, std::min(tuning_.speed_window_ticks, history_size_ - 1));
  if (window != encoder_threshold_window_) {
    const double window_s = window * period_s_;
    const double encoder_sigma = std::sqrt(2.0 * (1.0 / 12.0 + model_.encoder_noise_counts * model_.encoder_noise_counts)) /
                                 counts_per_wheel_rad_ / window_s;
    const double motor_sigma = model_.winding_resistance_ohm * model_.current_noise_a / wheel_back_emf_ /
                               std::sqrt(static_cast<double>(std::max(1, tuning_.speed_window_ticks)));
    encoder_threshold_radps_ = std::max(tuning_.encoder_disagreement_radps, 8.0 * std::hypot(encoder_sigma, motor_sigma));
    encoder_threshold_window_ = window;
  }
  const double threshold = encoder_threshold_radps_;
  // The wheel speeds the estimated motion gives, for a wheel measured by neither its
  // encoder nor its motor: worked out when first needed (seldom).
  kinematics::WheelVector consistent;
  auto consistent_speed = [&](int i) {
    if (consistent.size() == 0) consistent = consistent_wheel_speeds();
    return consistent(i);
  };
  for (int i = 0; i < n_; ++i) {
    const auto w = static_cast<std::size_t>(i);
    const double motor_speed = motor_speed_radps_[w];
    if (implausible_[w]) {
      encoder_evidence_[w] = tuning_.encoder_evidence_ticks;
      encoder_recovery_[w] = 0;
    } else if (!failed_.test(w) && alive_ticks_[w] <= 3 && !std::isnan(motor_speed)) {
      // The encoder's own speed: a failed encoder's trusted count follows the motor, and
      // agreeing with that would prove nothing.
      if (std::abs(raw_encoder_speed_radps_(i) - motor_speed) > threshold) {
        encoder_evidence_[w] = std::min(encoder_evidence_[w] + 1, tuning_.encoder_evidence_ticks);
        encoder_recovery_[w] = 0;
      } else {
        encoder_evidence_[w] = std::max(encoder_evidence_[w] - 1, 0);
        // Agreement proves a suspect encoder only while the wheel turns: a dead one agrees
        // with a wheel that stands.
        if (std::abs(motor_speed) > threshold) {
          encoder_recovery_[w] = std::min(encoder_recovery_[w] + 1, tuning_.encoder_recovery_ticks);
        }
      }
    }
    if (!encoder_failed_.test(w) && encoder_evidence_[w] >= tuning_.encoder_evidence_ticks) {
      fail_encoder(i);
    } else if (encoder_failed_.test(w) && encoder_recovery_[w] >= tuning_.encoder_recovery_ticks) {
      encoder_failed_.reset(w);
      encoder_evidence_[w] = 0;
    }
    // A failed encoder's wheel is measured by its motor (or, with the motor failed too,
    // by the motion the other wheels and the gyro see).
    if (encoder_failed_.test(w)) wheel_speed_radps_(i) = std::isnan(motor_speed) ? consistent_speed(i) : motor_speed;
    rim_speed_mps_(i) = wheel_speed_radps_(i) * model_.layout.wheel_radius_m;
  }
}

double Controller::window_age_s() const {
  return 0.5 * std::min(tuning_.speed_window_ticks, std::max(history_size_ - 1, 0)) * period_s_;
}

Eigen::Vector2d Controller::to_now(const Eigen::Vector2d& xy) const {
  return window_turn_ * xy + window_age_s() * acceleration_;
}

bool Controller::xy_without(int wheel, double gyro_rim_mps, Eigen::Vector2d& xy) const {
  // Row j of D is (−sin θⱼ, cos θⱼ, 1): with R·ω from the gyro, two wheels give (vx, vy).
  const auto w = static_cast<std::size_t>(wheel);
  if (n_ != 3 || !two_wheel_ok_[w]) return false;
  Eigen::Vector2d rims;
  for (int j = 0, k = 0; j < n_; ++j) {
    if (j != wheel) rims(k++) = rim_speed_mps_(j) - gyro_rim_mps;
  }
  xy = two_wheel_inverse_[w] * rims;
  return true;
}

void Controller::propagate_inertial(const ControllerInput& input) {
  // In R, which turns at ω: v_R' = a_R − ω × v_R, i.e. the old velocity turned by −ω dt.
  acceleration_ = input.accelerometer_mps2 - accelerometer_bias_;
  inertial_velocity_ = Eigen::Rotation2Dd(-input.gyro_radps * dt_s_) * inertial_velocity_ + dt_s_ * acceleration_;
}

void Controller::correct_inertial(const ControllerInput& input) {
  if (history_size_ <= tuning_.speed_window_ticks) {
    inertial_velocity_ = velocity_estimate_.head<2>();
    return;
  }
  const Eigen::Vector2d error = velocity_estimate_.head<2>() - inertial_velocity_;
  if (!slip_detected_ && !slip_evidence_) {
    const bool standing = hypot_below(input.vx_mps, input.vy_mps, 1e-6) && velocity_estimate_.norm() < 0.01 &&
                          std::abs(input.gyro_radps) < 0.05;
    inertial_velocity_ += kInertialGain_per_s * dt_s_ * error;
    accelerometer_bias_ -= (standing ? kBiasGainStanding_per_s2 : kBiasGain_per_s2) * dt_s_ * error;
    const double bound = 4.0 * model_.accelerometer_bias_mps2 + 0.05;
    accelerometer_bias_ = accelerometer_bias_.cwiseMax(-bound).cwiseMin(bound);
  } else if (slip_detected_ && slipping_wheel_ >= 0) {
    inertial_velocity_ += kInertialGainWhileSlipping_per_s * dt_s_ * error;
  }
}

void Controller::watch_free_spin(const ControllerInput& input) {
  // The wheel's acceleration from two consecutive speed windows, against the acceleration
  // its torque would give its inertia alone (k_t I / J): a wheel on the floor turns with
  // the chassis, far slower; one that slips on a slippery floor keeps the floor's μN
  // against it; one without load takes all of it.
  const int window = tuning_.speed_window_ticks;
  const int capacity = static_cast<int>(count_history_.size());
  if (history_size_ <= 2 * window) return;
  const auto now = static_cast<std::size_t>(history_head_);
  const auto middle = static_cast<std::size_t>((history_head_ - window + capacity) % capacity);
  const auto before = static_cast<std::size_t>((history_head_ - 2 * window + capacity) % capacity);
  if (tick_history_[now] <= tick_history_[middle] || tick_history_[middle] <= tick_history_[before]) return;
  for (double& weight : free_spin_weight_) weight *= std::max(0.0, 1.0 - dt_s_ / kFreeSpinMemory_s);
  const double late_s = static_cast<double>(tick_history_[now] - tick_history_[middle]) * period_s_;
  const double early_s = static_cast<double>(tick_history_[middle] - tick_history_[before]) * period_s_;
  for (int i = 0; i < n_; ++i) {
    const auto w = static_cast<std::size_t>(i);
    if (failed_.test(w) || encoder_failed_.test(w)) continue;
    const double current = last_commanded_current_a_[w];
    if (std::abs(current) < kFreeSpinCurrentShare * static_grip_current_a_(i)) continue;
    const double late = static_cast<double>(count_history_[now][w] - count_history_[middle][w]) / counts_per_wheel_rad_ / late_s;
    const double early = static_cast<double>(count_history_[middle][w] - count_history_[before][w]) / counts_per_wheel_rad_ / early_s;
    const double acceleration = (late - early) / (0.5 * (late_s + early_s));
    const double free = wheel_torque_constant_ * current / model_.wheel_inertia_kg_m2;
    if (acceleration * free > 0.0 && std::abs(acceleration) > kFreeSpinShare * std::abs(free)) {
      free_spin_tick_ = input.tick;
      free_spin_wheel_ = i;
      free_spin_weight_[w] += 1.0;  // for naming it (detect_slip)
      // Faster than before: it turns freely, so it is not locked (detect_failures). (A
      // wheel that locks while it brakes stops as fast as a free one would.)
      if (std::abs(late) > std::abs(early)) spun_up_tick_[w] = input.tick;
    }
  }
}

void Controller::detect_slip(const ControllerInput& input) {
  // §9: consistent speeds satisfy (I − D D⁺) m = 0; a residual above the noise, for a few
  // ticks in a row, says a wheel slips. With 4 wheels it cannot say which (one residual
  // direction): the gyro and the accelerometer can — the wheel whose removal makes the
  // rest agree with them.
  propagate_inertial(input);
  watch_free_spin(input);
  const double radius = model_.layout.contact_radius_m;
  const double gyro_rim = radius * input.gyro_radps;
  const bool warm = history_size_ > tuning_.speed_window_ticks;
  bool above = false;
  if (n_ >= 4) {
    residual_norm_ = kinematics_.slip_residual_norm(rim_speed_mps_);
    above = residual_norm_ > slip_threshold_mps_;
  } else {
    // Three wheels: no redundancy. The wheels together against the witnesses: the gyro's
    // turn, and the accelerometer's (vx, vy).
    residual_norm_ = 0.0;
    const kinematics::BodyVector wheels = kinematics_.body_velocity(rim_speed_mps_);
    const double drift = (to_now(wheels.head<2>()) - inertial_velocity_).norm();
    above = std::abs(wheels.z() - gyro_rim) > slip_threshold_mps_ || drift > kInertialSlipThreshold_mps;
  }
  above = above && warm;
  slip_evidence_ = above;
  if (above) {
    ++slip_ticks_;
    clear_ticks_ = 0;
  } else {
    ++clear_ticks_;
    slip_ticks_ = 0;
  }
  if (!slip_detected_ && slip_ticks_ >= tuning_.slip_persistence_ticks) {
    slip_detected_ = true;
    learn_floor_grip(input.tick);
  }
  if (slip_detected_ && clear_ticks_ >= tuning_.slip_clear_ticks) slip_detected_ = false;
  if (slip_detected_) {
    since_slip_s_ = 0.0;
  } else {
    since_slip_s_ += dt_s_;
    if (since_slip_s_ > tuning_.floor_grip_recovery_wait_s) {
      floor_grip_ = std::min(1.0, floor_grip_ + tuning_.floor_grip_recovery_per_s * dt_s_);
    }
  }

  if (above) {
    // Blame the wheel whose removal best explains the measurements, smoothed over ticks.
    const double gyro_sigma = radius * std::max(model_.gyro_noise_radps, 1e-3) + 0.5 * slip_threshold_mps_;
    const double residual_sigma = 0.5 * slip_threshold_mps_;
    const double inertial_sigma = 0.5 * slip_threshold_mps_ + 0.01;
    double best = 0.0;
    int best_wheel = -1;
    for (int i = 0; i < n_; ++i) {
      const auto w = static_cast<std::size_t>(i);
      double score = 0.0;
      if (n_ >= 4) {
        const kinematics::BodyVector without = estimate_without_[w] * rim_speed_mps_;
        const double rest = kinematics::times(residual_without_[w], rim_speed_mps_).norm() / residual_sigma;
        const double turn = (without.z() - gyro_rim) / gyro_sigma;
        score = rest * rest + turn * turn;
      } else {
        Eigen::Vector2d xy;
        if (!xy_without(i, gyro_rim, xy)) continue;
        const double off = (to_now(xy) - inertial_velocity_).norm() / inertial_sigma;
        score = off * off;
      }
      double& smoothed = isolation_score_[w];
      smoothed = 0.8 * smoothed + 0.2 * score;
      if (best_wheel < 0 || smoothed < best) {
        best = smoothed;
        best_wheel = i;
      }
    }
    // Four wheels: the residual has one direction and the gyro alone scores the wheels, so
    // it often blames the neighbour that takes up a lifted wheel's load. A wheel that has
    // just spun up as if it carried nothing — and nearly all such spin-ups of late were
    // its own — is the one (a robot that tips onto two wheels spins two of them up: then
    // the scores decide). Three wheels: a lifted wheel tips the robot onto the other two,
    // which carry it all (one of them loses its load only for moments, rocking), so the
    // wheel with at least twice the spin-ups of late of any other (fading over
    // kFreeSpinMemory_s, at least one's worth) is the one, however long ago its last. Not
    // with a motor or encoder failed: those are its reason.
    const auto weight = [&](int wheel) { return free_spin_weight_[static_cast<std::size_t>(wheel)]; };
    if (n_ == 3 && failed_.none() && encoder_failed_.none()) {
      int most = 0;
      for (int i = 1; i < n_; ++i) {
        if (weight(i) > weight(most)) most = i;
      }
      double second = 0.0;
      for (int i = 0; i < n_; ++i) {
        if (i != most) second = std::max(second, weight(i));
      }
      if (weight(most) >= std::max(1.0, kThreeWheelSpinUpLead * second)) best_wheel = most;
    } else if (n_ == 4 && failed_.none() && encoder_failed_.none() && free_spin_wheel_ >= 0 &&
               stands_without_[static_cast<std::size_t>(free_spin_wheel_)] && free_spin_tick_ > 0 &&
               static_cast<double>(input.tick - free_spin_tick_) * period_s_ <= kFreeSpinNaming_s + 0.5 * period_s_) {
      double total = 0.0;
      for (int i = 0; i < n_; ++i) total += weight(i);
      if (weight(free_spin_wheel_) >= kFreeSpinDominance * total) best_wheel = free_spin_wheel_;
    }
    slipping_wheel_ = best_wheel;
  }
  if (!slip_detected_ && !above) {
    slipping_wheel_ = -1;
    isolation_score_.fill(0.0);
  }

  // §10: reduce the torque on the slipping wheel until it grips; restore it slowly after.
  // If the others cannot drive every direction without it (a motor already failed, or 3
  // wheels), it keeps part of its torque: at 0 the traction limit would scale every
  // wheel's force to 0 and leave the robot limp.
  const std::size_t failed_mask = static_cast<std::size_t>(failed_.to_ulong());
  for (int i = 0; i < n_; ++i) {
    double& scale = grip_scale_[static_cast<std::size_t>(i)];
    const bool replaceable = allocations_[failed_mask | (std::size_t{1} << i)].omnidirectional();
    const double floor = replaceable ? 0.0 : kIrreplaceableGrip;
    scale = (slip_detected_ && i == slipping_wheel_) ? std::max(floor, scale - 0.2) : std::min(1.0, scale + 0.05);
  }
}

void Controller::learn_floor_grip(std::uint64_t tick) {
  // The slip was caused by the forces of the ticks it took to declare it (the persistence
  // and the speed window): the floor gives at most the largest share of its grip a wheel
  // used then. Not news about the floor:
  // - a slip at a use near the grip believed: the creep any carpet shows there (on the
  //   carpet the firmware was told of, slips are declared at 0.65–0.9 of μN in hard
  //   starts and braking);
  // - one at a use far below it: a lifted wheel;
  // - one while the robot does not move towards the velocity it was asked for: it is
  //   pushed, or has run into something;
  // - one of a robot with a failed motor or encoder: that is its reason;
  // - the same wheel slipping again: a patch under it, or a fault of its own (§10 cuts
  //   its torque) — whether or not its first slip was news. So after the first slip the
  //   floor is learnt only from another wheel (three wheels name it with the
  //   accelerometer: the other two and the gyro agree with it). A lifted wheel slips again
  //   each time its torque comes back, at whatever use the others have then; read as the
  //   floor, that once cut a 5-wheel robot's grip to a fifth and sent it 0.7 m past a corner.
  // A slip that starts while braking says little: braking asks its force at once, above
  // what a slippery floor holds, so the force of the slip's onset is not known.
  const int look_back = std::min(tuning_.slip_persistence_ticks + tuning_.speed_window_ticks + 2,
                                 static_cast<int>(force_history_.size()) - 1);
  const int blamed = slipping_wheel_;
  const bool same_wheel_again = blamed == last_slip_wheel_;
  last_slip_wheel_ = blamed;
  if (blamed < 0 || same_wheel_again || failed_.any() || encoder_failed_.any()) return;
  // A wheel spun up as if it carried nothing while the slip built up: it is lifted (and
  // on four wheels not always the one blamed at first).
  if (free_spin_tick_ > 0 && tick - free_spin_tick_ <= static_cast<std::uint64_t>(look_back)) return;
  const auto b = static_cast<std::size_t>(blamed);
  const Eigen::Vector2d now = (estimate_without_[b] * rim_speed_mps_).head<2>();
  // The estimate of look_back + 1 ticks ago; before the firmware's first tick the robot is
  // taken to stand (the slot is still 0). A lost tick leaves nothing to compare with.
  const std::uint64_t then_tick = tick - 1 - static_cast<std::uint64_t>(look_back);
  const std::size_t then_slot = static_cast<std::size_t>(then_tick % velocity_history_.size());
  const bool never_written = velocity_history_tick_[then_slot] == ~std::uint64_t{0};
  if (!never_written && velocity_history_tick_[then_slot] != then_tick) return;
  const Eigen::Vector2d then = velocity_history_[then_slot];
  const Eigen::Vector2d moved = now - then;
  const Eigen::Vector2d asked = reference_.head<2>() - then;
  if (asked.norm() < 0.02 || moved.dot(asked) <= 0.5 * moved.norm() * asked.norm()) return;
  // Each wheel's force over its grip on the carpet, at the loads the forces cause.
  double used = 0.0;
  kinematics::WheelVector forces = kinematics::WheelVector::Zero(n_);
  for (int k = 1; k <= look_back; ++k) {  // this tick's forces are not decided yet
    const auto& row = force_history_[(tick + force_history_.size() - static_cast<std::size_t>(k)) % force_history_.size()];
    for (int i = 0; i < n_; ++i) forces(i) = row[static_cast<std::size_t>(i)];
    const kinematics::BodyVector reached = kinematics_.acceleration(forces);
    const kinematics::WheelVector loads = loads_at(reached.head<2>());
    for (int i = 0; i < n_; ++i) {
      used = std::max(used, std::abs(forces(i)) / std::max(critical_force_at(loads(i)), 1e-3));
    }
  }
  if (used > tuning_.floor_grip_news * floor_grip_ || used < tuning_.floor_grip_evidence * floor_grip_) return;
  floor_grip_ = std::max(used, tuning_.floor_grip_min);
}

void Controller::estimate(const ControllerInput& input) {
  // v = D⁺ m, which already discards the inconsistent part of m (§10); with a slipping
  // wheel isolated, or (4 wheels or more) a failed encoder, leave that wheel out
  // altogether. Rotation is fused with the gyro.
  int excluded = slip_detected_ && slipping_wheel_ >= 0 ? slipping_wheel_ : -1;
  if (excluded < 0 && n_ >= 4 && encoder_failed_.any()) {
    for (int i = 0; i < n_ && excluded < 0; ++i) {
      if (encoder_failed_.test(static_cast<std::size_t>(i))) excluded = i;
    }
  }
  kinematics::BodyVector v = excluded >= 0 && n_ >= 4
                                 ? kinematics::BodyVector(estimate_without_[static_cast<std::size_t>(excluded)] * rim_speed_mps_)
                                 : kinematics_.body_velocity(rim_speed_mps_);
  v.z() = kGyroWeight * model_.layout.contact_radius_m * input.gyro_radps + (1.0 - kGyroWeight) * v.z();
  // Three wheels with one slipping: the other two and the gyro still give (vx, vy).
  Eigen::Vector2d xy;
  if (excluded >= 0 && n_ == 3 && xy_without(excluded, model_.layout.contact_radius_m * input.gyro_radps, xy)) v.head<2>() = xy;
  // The encoder speeds are means over the window, half a window old: in a turning frame R
  // the velocity has turned on since by −ω·(window/2).
  window_velocity_ = v;
  v.head<2>() = window_turn_ * Eigen::Vector2d(v.head<2>());
  velocity_estimate_ = v;
  velocity_history_[input.tick % velocity_history_.size()] = v.head<2>();
  velocity_history_tick_[input.tick % velocity_history_.size()] = input.tick;
  correct_inertial(input);
}

void Controller::control(const ControllerInput& input) {
  const double h = dt_s_;  // the time that really passed since the last tick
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
                           ? static_cast<double>(input.tick - input.command_issued_tick) * period_s_
                           : 0.0;
  const bool braking = age_s > tuning_.watchdog_s;
  kinematics::BodyVector target =
      braking ? kinematics::BodyVector::Zero() : kinematics_.body_vector(input.vx_mps, input.vy_mps, input.omega_radps);
  // A command is given in frame R of its moment and held between frames. A team that
  // wants a velocity fixed in the field while the robot turns re-sends it each frame
  // turned by the robot's own turn (−ω T); the firmware sees that from two commands and
  // turns the held command on at that rate in between, so the robot drives straight
  // instead of in arcs. A command that does not turn that way is held as it is (a circle).
  if (input.command_issued_tick != command_tick_) {
    const Eigen::Vector2d now(input.vx_mps, input.vy_mps);
    command_turn_radps_ = 0.0;
    if (command_tick_ > 0 && input.command_issued_tick > command_tick_ && now.norm() > 0.05 &&
        last_command_xy_.norm() > 0.05) {
      const double interval_s = static_cast<double>(input.command_issued_tick - command_tick_) * period_s_;
      const double turned = std::atan2(last_command_xy_.x() * now.y() - last_command_xy_.y() * now.x(), last_command_xy_.dot(now));
      const double expected = -input.omega_radps * interval_s;  // what the robot's own turning explains
      if (interval_s < 0.1 && std::abs(expected) > 1e-3 && std::abs(turned - expected) < 0.5 * std::abs(expected)) {
        command_turn_radps_ = turned / interval_s;
      }
    }
    command_tick_ = input.command_issued_tick;
    last_command_xy_ = now;
  }
  if (!braking && command_turn_radps_ != 0.0 && input.tick > command_tick_) {
    const double held_s = static_cast<double>(input.tick - command_tick_) * period_s_;
    target.head<2>() = Eigen::Rotation2Dd(command_turn_radps_ * std::min(held_s, 0.1)) * target.head<2>();
  }
  if (!capability.omnidirectional) target = allocation.achievable_part(target);

  // Reference ramps: translation and rotation each with their own acceleration limit.
  // Frame R turns with the robot, so a velocity fixed in the field turns in R at −ω:
  // that much turning of the translation reference is free (it asks no acceleration of
  // the robot), and only the rest is ramped.
  const kinematics::BodyVector previous = reference_;
  const double omega = velocity_estimate_.z() / radius;
  const bool slowing = !braking && target.head<2>().norm() < reference_.head<2>().norm() - 1e-9 &&
                      target.head<2>().dot(reference_.head<2>()) >= 0.0;
  const double ramp = braking   ? tuning_.brake_deceleration_mps2
                      : slowing ? tuning_.max_deceleration_mps2
                                : tuning_.max_acceleration_mps2;
  // On a floor believed to give less than the carpet, no ramp asks for more than its grip.
  const double floor_ramp = floor_grip_ < 1.0 ? (braking || slowing ? tuning_.brake_traction_margin : tuning_.traction_margin) *
                                                    floor_grip_ * nominal_friction() * 9.81
                                              : ramp;
  const double max_step = std::min(ramp, floor_ramp) * std::max(capability.speed_scale, 0.2) * h;
  Eigen::Vector2d xy = reference_.head<2>();
  const Eigen::Vector2d target_xy = target.head<2>();
  if (xy.norm() > 1e-6 && target_xy.norm() > 1e-6) {
    const double apart = std::atan2(xy.x() * target_xy.y() - xy.y() * target_xy.x(), xy.dot(target_xy));
    const double free_turn = std::clamp(apart, -std::abs(omega) * h, std::abs(omega) * h);
    xy = Eigen::Rotation2Dd(free_turn) * xy;
  }
  Eigen::Vector2d step_xy = target_xy - xy;
  if (step_xy.norm() > max_step) step_xy *= max_step / step_xy.norm();
  reference_.head<2>() = xy + step_xy;
  const double max_turn = tuning_.max_angular_acceleration_radps2 * radius * h * (braking ? 2.0 : 1.0);
  reference_.z() += std::clamp(target.z() - reference_.z(), -max_turn, max_turn);
  // Feed-forward: the acceleration the reference asks for in the field, in R — its change
  // in R plus ω × v (the centripetal part: holding v_R while turning is a circle).
  kinematics::BodyVector feed_forward = (reference_ - previous) / h;
  feed_forward.x() += -omega * reference_.y();
  feed_forward.y() += omega * reference_.x();

  // Two PI controllers, superposed (§5): translation without rotation, rotation without
  // translation, each through the (possibly degraded) minimum-norm allocation.
  // With motors out, only the achievable part of the error is the controller's to act
  // on: the rest it cannot change, and integrating it (the integral turns with the robot)
  // would push the robot with it.
  kinematics::BodyVector error = reference_ - velocity_estimate_;
  if (!capability.omnidirectional) error = allocation.achievable_part(error);
  const kinematics::BodyVector a_translation(
      feed_forward.x() + tuning_.translation_kp_per_s * error.x() + tuning_.translation_ki_per_s2 * integral_.x(),
      feed_forward.y() + tuning_.translation_kp_per_s * error.y() + tuning_.translation_ki_per_s2 * integral_.y(), 0.0);
  const kinematics::BodyVector a_rotation(
      0.0, 0.0, feed_forward.z() + tuning_.rotation_kp_per_s * error.z() + tuning_.rotation_ki_per_s2 * integral_.z());
  kinematics::WheelVector forces = allocation.forces(a_translation) + allocation.forces(a_rotation);

  // Traction limit (§7): no wheel is asked for more than its critical force μ·Nᵢ, less on
  // a wheel that slips; the whole force vector is scaled so the motion keeps its
  // direction. Nᵢ follows the acceleration (load shifts to the wheels behind it), and the
  // acceleration follows the scale: a few damped fixed-point steps from static loads find
  // the largest scale that is consistent with the loads it causes.
  const double margin = braking || slowing ? tuning_.brake_traction_margin : tuning_.traction_margin;
  // Each wheel's usable grip [N] while the robot accelerates at `acceleration`: its
  // critical force μ·Nᵢ times the margin, the floor's estimated grip and its own grip
  // scale (less on a wheel that slipped), with Nᵢ shifted onto the wheels behind it.
  // While a wheel is isolated as slipping it may have lost its load (lifted): the others
  // are held to the lesser of their loads with and without it, if the robot can stand on
  // them (and has every motor: a degraded robot keeps what grip it has, or goes limp).
  const int unloaded = n_ >= 4 && failed_.none() && slip_detected_ && slipping_wheel_ >= 0 &&
                               stands_without_[static_cast<std::size_t>(slipping_wheel_)]
                           ? slipping_wheel_
                           : -1;
  // critical_force_at, its choice made once here for the loops below (and no loads worked
  // out when the firmware was told a critical force instead of μ): the forms that choose
  // per wheel measured 3 % slower in process.
  GripModel grip;
  grip.wheels = n_;
  grip.loads = &load_rows_;
  grip.loads_without = unloaded >= 0 ? &load_rows_without_[static_cast<std::size_t>(unloaded)] : nullptr;
  grip.by_load = model_.floor_friction > 0.0;
  grip.friction = model_.floor_friction;
  grip.critical_force_n = model_.critical_force_n;
  grip.grip_factor = margin * floor_grip_;
  grip.grip_scale = &grip_scale_;
  // §7 carried through: the minimum-norm forces load the wheels unevenly against their
  // grip (the asymmetric robot's rear wheels first). Forces along the kernel of C_α move
  // nothing, so add the ones that make the largest share of μNᵢ as small as it can be —
  // with every motor healthy and no wheel left out (a degraded allocation keeps its own).
  const bool evens_out = drive_mask == 0 && kinematics_.force_kernel().cols() > 0;
  auto even_out_at = [&](const kinematics::BodyVector& acceleration) {
    // Each wheel's grip at that acceleration, at least 1 mN, written one by one (the line
    // search loads them so).
    const double moment_x = moment_per_mps2_ * acceleration.x();
    const double moment_y = moment_per_mps2_ * acceleration.y();
    kinematics::WheelVector limits(n_);
    for (int i = 0; i < n_; ++i) limits(i) = std::max(grip_limit(grip, i, moment_x, moment_y), 1e-3);
    kinematics::even_out_shares(kinematics_.force_kernel(), limits, forces);
  };
  if (evens_out) {
    // The loads at the acceleration the robot can really reach (no more than the grip
    // allows): at a larger demand they would tip onto the front wheels and starve the rest.
    kinematics::BodyVector wanted = kinematics_.acceleration(forces);
    const double reachable = margin * floor_grip_ * nominal_friction() * 9.81;
    if (wanted.head<2>().norm() > reachable) wanted.head<2>() *= reachable / wanted.head<2>().norm();
    even_out_at(wanted);
  }
  // Kernel forces move nothing: the acceleration asked for is the same before and after.
  const kinematics::BodyVector demanded = kinematics_.acceleration(forces);
  auto scale_for = [&](const kinematics::BodyVector& acceleration) {
    return traction_scale(grip, forces, moment_per_mps2_ * acceleration.x(), moment_per_mps2_ * acceleration.y());
  };
  // The largest scale consistent with the loads it causes: a few damped fixed-point steps
  // from static loads, ending on the safe side.
  auto consistent_scale = [&] {
    double value = scale_for(kinematics::BodyVector::Zero());
    const double static_value = value;
    // The steps often repeat a scale (1 when no wheel is at its grip): the same scale
    // gives the same answer, so each is worked out once.
    double asked = std::nan("");
    double answer = 0.0;
    auto at = [&](double s) {
      if (s != asked) {
        asked = s;
        answer = scale_for(s * demanded);
      }
      return answer;
    };
    for (int iteration = 0; iteration < 4; ++iteration) value = 0.5 * (value + at(value));
    value = std::min(value, at(value));
    return std::max(value, 0.3 * static_value);
  };
  double scale = consistent_scale();
  // When the grip limits the acceleration, the loads are those of the acceleration it
  // allows, not of the reachable one the even-out assumed (braking hard, the rear wheels
  // keep more load than that): even out again for them, twice (each pass allows more).
  for (int pass = 0; pass < 2 && evens_out && scale < 1.0 && floor_grip_ >= 1.0; ++pass) {
    even_out_at(scale * demanded);
    scale = consistent_scale();
  }
  // Scaled and kept for learn_floor_grip in one loop (a loop that only copied would be a
  // call to memmove).
  auto& sent = force_history_[input.tick % force_history_.size()];
  for (int i = 0; i < n_; ++i) {
    forces(i) *= scale;
    sent[static_cast<std::size_t>(i)] = forces(i);
  }
  // The integral holds what the field resists the motion with (drag against the velocity,
  // fixed in the field while the robot turns): it turns in R at −ω like the velocity.
  integral_.head<2>() = Eigen::Rotation2Dd(-omega * h) * Eigen::Vector2d(integral_.head<2>());
  // Anti-windup: integrate only while the output is not limited. The turn rate also while
  // it is limited by a trifle: a robot circling at the edge of its grip (vy 1 m/s with
  // ω 3 rad/s on 4 wheels: the forces cut by 0.8 %) would otherwise never integrate, and
  // keep a 2.3 % error in ω (the translation keeps the strict rule: on a slippery floor
  // its integral would push into the grip).
  if (scale >= 1.0) {
    integral_ += error * h;
  } else if (scale >= kIntegrateTurnAboveScale) {
    integral_.z() += error.z() * h;
  }
  integral_ = integral_.cwiseMax(-0.5).cwiseMin(0.5);

  // Forces to voltages through the motor model (§8): the torque each wheel needs (its
  // traction plus its own inertia's share of the acceleration) as current, plus the
  // back-EMF of its present speed. A slipping wheel is driven towards the speed that
  // matches the robot's motion, so it grips again.
  const kinematics::WheelVector wheel_acceleration =
      kinematics::times(kinematics_.speed_increment_coupling(), forces) / model_.layout.wheel_radius_m;
  // The speeds that match the robot's motion, for a wheel that slips (only then).
  kinematics::WheelVector consistent;
  if (slip_detected_ && slipping_wheel_ >= 0) consistent = consistent_wheel_speeds();
  // The back-EMF to cancel is that of the coming step: the measured speeds are half a
  // window old, and in a turning frame each wheel's speed changes quickly (a wheel of a
  // robot crossing the field while it turns runs through a sine at ω). Each measured
  // speed gets the change the body velocity makes in R to the middle of the step,
  // v_R' = a_R − ω × v_R: the turn, and what the accelerometer measures (braking at
  // 5 m/s², the wheels are 0.4 rad/s slower than the window says, and without it each
  // motor got a current that drove against the braking).
  const double ahead_s = window_age_s() + 0.5 * period_s_;
  kinematics::BodyVector ahead = window_velocity_;
  ahead.head<2>() = Eigen::Rotation2Dd(-velocity_estimate_.z() / radius * ahead_s) *
                        Eigen::Vector2d(window_velocity_.head<2>()) +
                    ahead_s * acceleration_;
  const kinematics::WheelVector speed_change =
      (kinematics_.wheel_speeds(ahead) - kinematics_.wheel_speeds(window_velocity_)) / model_.layout.wheel_radius_m;
  for (int i = 0; i < n_; ++i) {
    const auto w = static_cast<std::size_t>(i);
    const bool slipping = slip_detected_ && i == slipping_wheel_;
    // The excitation the failure detector reads: ± alternating every tick, opposite on
    // neighbouring wheels, zero on average — invisible in the motion.
    const double excitation = ((input.tick + static_cast<std::uint64_t>(i)) & 1u) != 0 ? excitation_v_ : -excitation_v_;
    double voltage = excitation;
    double current = 0.0;
    if (!failed_.test(w)) {
      // A slipping wheel is driven towards the speed that matches the robot's motion.
      const double speed = slipping ? consistent(i) : wheel_speed_radps_(i) + speed_change(i);
      const double torque = model_.layout.wheel_radius_m * forces(i) + model_.wheel_inertia_kg_m2 * wheel_acceleration(i);
      current = torque / wheel_torque_constant_;
      if (locked_test_left_[w] > 0) {
        // The locked-motor test: above the grip, in the direction the wheel is driven.
        current += locked_test_sign_[w] * tuning_.locked_test_grip_factor * static_grip_current_a_(i);
      }
      current = std::clamp(current, -model_.current_limit_a, model_.current_limit_a);
      voltage += wheel_back_emf_ * speed + model_.winding_resistance_ohm * current;
    }
    // A failed motor gets 0 V (and the excitation, so a motor that comes back is seen):
    // never a voltage from its own measured speed, which would drive it on.
    voltage = std::clamp(voltage, -model_.supply_voltage_v, model_.supply_voltage_v);
    last_commanded_current_a_[w] = current;
    sent_voltages_v_[input.tick % sent_ticks_.size()][w] = voltage;
    output_.voltages_v[w] = voltage;
    output_.wheel_health[w] = failed_.test(w)           ? WheelHealth::failed
                              : encoder_failed_.test(w) ? WheelHealth::encoder_failed
                              : slipping                ? WheelHealth::slipping
                                                        : WheelHealth::ok;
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
