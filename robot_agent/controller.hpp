#pragma once
// The robot's firmware (paper §3–§11): velocity control decoupled into translation and
// rotation, minimum-norm force allocation, back-EMF-compensated voltages under a
// traction limit, slip detection and isolation, motor-failure detection and degraded
// allocation, and a command watchdog. It knows only its own robot: its command and its
// sensors. Deterministic: the same inputs give the same outputs, bit for bit.

#include <array>
#include <cstdint>
#include <vector>

#include "kinematics/degraded_allocation.hpp"
#include "kinematics/kinematics.hpp"
#include "core/result.hpp"
#include "robot_agent/traction_scale.hpp"

namespace omni::agent {

using kinematics::kMaxWheels;

/// The robot as its firmware knows it (sent by the server at registration).
struct RobotModel {
  kinematics::WheelLayout layout{};
  double torque_constant_nm_per_a = 0.036;  ///< motor shaft
  double back_emf_constant_v_s_per_rad = 0.036;
  double winding_resistance_ohm = 0.94;
  double supply_voltage_v = 24.0;
  double gear_ratio = 3.3;
  double current_limit_a = 9.0;
  double wheel_inertia_kg_m2 = 1.1e-4;  ///< wheel + rotor reflected, at the wheel
  double encoder_counts_per_motor_rev = 4096.0;
  double encoder_noise_counts = 0.3;
  double gyro_noise_radps = 0.005;
  double accelerometer_noise_mps2 = 0.05;  ///< standard deviation of one reading
  double accelerometer_bias_mps2 = 0.05;   ///< spread of its constant bias per axis (estimated, not known)
  double current_noise_a = 0.02;
  double critical_force_n = 4.9;  ///< largest traction force per wheel without slip (§7): μ·N of the lightest wheel
  /// Floor friction μ and centre-of-mass height: with them the firmware follows each
  /// wheel's critical force as acceleration shifts load (0 height: static loads only).
  double floor_friction = 0.8;
  double centre_of_mass_height_m = 0.04;
  Status validate() const;
};

/// Tuning. Defaults are tuned for the default robot at 1 kHz and documented in README.
struct ControllerTuning {
  double translation_kp_per_s = 18.0;   ///< a = kp·(v_ref − v) + ki·∫…  [1/s]
  double translation_ki_per_s2 = 60.0;
  double rotation_kp_per_s = 14.0;      ///< on R·ω, its own time constant (§3: Δt′ ≠ Δt)
  double rotation_ki_per_s2 = 40.0;
  double max_acceleration_mps2 = 3.0;   ///< reference ramp, translation
  /// Reference ramp while slowing down (the target is slower than the reference): braking
  /// may use the grip up to brake_traction_margin, the forces evened out over μNᵢ (§7).
  double max_deceleration_mps2 = 6.0;
  double max_angular_acceleration_radps2 = 25.0;
  double watchdog_s = 0.1;              ///< command older than this ⇒ brake to a stop
  double brake_deceleration_mps2 = 10.0;  ///< reference ramp when braking (the traction limit caps it)
  double traction_margin = 0.7;         ///< share of the critical force to use when driving …
  double brake_traction_margin = 0.9;   ///< … and when slowing down or braking to a stop
  int speed_window_ticks = 4;           ///< encoder speed over this many ticks
  double slip_threshold_sigmas = 6.0;   ///< residual threshold, in encoder-noise standard deviations
  double slip_threshold_floor_mps = 0.012;  ///< and at least this (model error)
  int slip_persistence_ticks = 5;       ///< ticks above threshold before a slip is declared
  int slip_clear_ticks = 30;            ///< ticks below threshold before it is cleared
  // Motor faults (§11) from the motor equation at every tick: each motor's voltage carries
  // a small zero-mean excitation, alternating every tick, and the change in its current
  // from one tick to the next must follow the change in voltage (ΔI = ΔV / R). An open
  // motor's current does not; a locked one's wheel does not turn while it is driven and
  // the robot moves. The excitation is raised if the current sensor is too noisy for it.
  double excitation_v = 0.2;            ///< ± per tick [V]: 0.2 V ≈ ±0.2 A, ≈ 1 µm of motion
  int failure_evidence_ticks = 8;       ///< ticks of clear evidence (net) ⇒ motor failed
  int recovery_evidence_ticks = 40;     ///< ticks of the current following again ⇒ recovered
  // A locked motor draws its current like a stalled healthy one (the floor holds a wheel
  // against the firmware's traction-limited torque): a wheel driven but not turning
  // while the robot moves gets a short torque pulse above its grip. A healthy wheel then
  // turns (it slips for a few milliseconds); a locked one does not ⇒ failed.
  int locked_evidence_ticks = 20;       ///< driven, not turning, robot moving ⇒ pulse test
  int locked_test_ticks = 10;           ///< length of the pulse
  double locked_test_grip_factor = 2.5; ///< pulse torque over the wheel's static grip μ·Nᵢ (more load on it: a lifted neighbour)
  int locked_retest_ticks = 200;        ///< after a wheel passed, the next test waits this long
  // Encoder faults: a count step no motor could make, or an encoder speed that disagrees
  // with the speed the motor equation gives ((V − R I) / k_e) while the current proves
  // the motor alive. The wheel is then measured by its motor instead.
  int encoder_evidence_ticks = 15;      ///< ticks of disagreement ⇒ encoder failed
  int encoder_recovery_ticks = 100;     ///< ticks of agreement ⇒ encoder trusted again
  double encoder_disagreement_radps = 1.5;  ///< wheel speed difference that counts (and ≥ 8 σ)
  // The floor (§7 on a floor the robot was not told of): a slip that comes while a wheel
  // uses a real part of its grip says the floor gives at most that share of the carpet's
  // μ; the traction limit and the reference ramps then keep within it. Without a slip
  // for a while the estimate creeps back, so a robot that leaves a slippery patch gets
  // its grip back.
  double floor_grip_min = 0.1;              ///< the estimate never goes below this share of μ
  double floor_grip_news = 0.6;             ///< a slip at more use than this share of the estimate is the carpet's own creep
  double floor_grip_evidence = 0.15;        ///< a slip at less use than this share of the estimate is not the floor (a lifted wheel)
  double floor_grip_recovery_wait_s = 2.0;  ///< no slip for this long before the estimate creeps back …
  double floor_grip_recovery_per_s = 0.1;   ///< … at this share of μ per second
};

/// One control tick's inputs: the command (frame R) and the sensors.
struct ControllerInput {
  std::uint64_t tick = 0;
  double vx_mps = 0.0;
  double vy_mps = 0.0;
  double omega_radps = 0.0;
  double kick_speed_mps = 0.0;
  bool dribbler_on = false;
  std::uint64_t command_issued_tick = 0;
  std::array<std::int64_t, kMaxWheels> encoder_counts{};
  std::array<double, kMaxWheels> motor_current_a{};
  double gyro_radps = 0.0;
  /// The IMU accelerometer: the centre of mass's acceleration in the field, along R's axes.
  Eigen::Vector2d accelerometer_mps2 = Eigen::Vector2d::Zero();
  /// Tick of the output whose voltages drove the motors during the last step, + 1 (0: none).
  std::uint64_t applied_output_tick_plus_one = 0;
};

/// The proto's WheelHealth values, in the same order: an encoder fault is not a motor fault.
enum class WheelHealth : std::uint8_t { ok, slipping, failed, encoder_failed };

/// What the robot can still do (§11).
struct Capability {
  bool omnidirectional = true;
  double speed_scale = 1.0;  ///< share of the healthy robot's force in its weakest achievable direction
  kinematics::BodyBasis achievable_motions = kinematics::BodyBasis::Identity(3, 3);
};

/// One control tick's outputs and the agent's status.
struct ControllerOutput {
  std::array<double, kMaxWheels> voltages_v{};
  double kick_speed_mps = 0.0;
  bool dribbler_on = false;
  std::array<WheelHealth, kMaxWheels> wheel_health{};
  double slip_residual_mps = 0.0;
  double estimated_vx_mps = 0.0;     ///< frame R
  double estimated_vy_mps = 0.0;
  double estimated_omega_radps = 0.0;
  Capability capability{};
  bool watchdog_braking = false;
};

/// The firmware's control loop. create() allocates; tick() does not, and never throws.
class Controller {
 public:
  /// Precomputes every matrix, including the degraded allocation for every set of
  /// failed motors. Errors: an invalid model, a non-positive control period.
  static Result<Controller> create(const RobotModel& model, double control_period_s, const ControllerTuning& tuning = {});

  /// One control period. Tick-safe: no allocation, no exceptions.
  const ControllerOutput& tick(const ControllerInput& input);

  const RobotModel& model() const { return model_; }
  const kinematics::Kinematics& kinematics() const { return kinematics_; }
  /// Wheels whose motor is believed failed (bit i ⇔ wheel i + 1).
  kinematics::WheelMask failed() const { return failed_; }
  /// Wheels whose encoder is believed failed: measured by their motor instead.
  kinematics::WheelMask encoder_failed() const { return encoder_failed_; }
  /// The excitation amplitude [V] in use (tuning, raised for a noisy current sensor).
  double excitation_v() const { return excitation_v_; }
  /// The inertial witness: (vx, vy) in R now, from the accelerometer [m/s].
  const Eigen::Vector2d& inertial_velocity() const { return inertial_velocity_; }
  /// The accelerometer bias it has estimated [m/s²].
  const Eigen::Vector2d& accelerometer_bias() const { return accelerometer_bias_; }
  /// The wheel isolated as slipping, or −1.
  int slipping_wheel() const { return slipping_wheel_; }
  /// Residual threshold [m/s] derived from the encoder noise.
  double slip_threshold_mps() const { return slip_threshold_mps_; }
  /// The share of the carpet's grip (RobotModel::floor_friction, or critical_force_n) the
  /// floor is believed to give: 1 until a wheel slips while using its grip.
  double floor_grip() const { return floor_grip_; }

 private:
  Controller(const RobotModel& model, double period_s, const ControllerTuning& tuning, kinematics::Kinematics kinematics);

  void measure(const ControllerInput& input);
  void check_encoders(const ControllerInput& input);
  /// Declares the encoder of `wheel` failed (check_encoders, or the locked-motor test).
  void fail_encoder(int wheel);
  double dragged_speed(int wheel, double gyro_radps) const;
  /// Each wheel's normal load [N] while the chassis accelerates at `acceleration` (R):
  /// the static loads shifted onto the wheels behind the acceleration.
  /// With `unloaded` ≥ 0: the loads if that wheel carried nothing, where they are less.
  kinematics::WheelVector loads_at(const Eigen::Vector2d& acceleration, int unloaded = -1) const;
  /// Wheel `wheel`'s load under the moments (−M h a_x, −M h a_y), `unloaded` as loads_at.
  double load_at(int wheel, double moment_x, double moment_y, int unloaded) const;
  void learn_floor_grip(std::uint64_t tick);
  // A wheel whose speed rises as fast as its torque turns its own inertia carries no load
  // (lifted): remembered by tick, so its slips are not taken for the floor's.
  void watch_free_spin(const ControllerInput& input);
  /// μ of the carpet the firmware was told of (0.8 when it was told a critical force instead).
  double nominal_friction() const { return model_.floor_friction > 0.0 ? model_.floor_friction : 0.8; }
  /// A wheel's critical force on that carpet (§7) at normal load `load_n`: μ·N, or the
  /// critical force the firmware was told of instead of μ.
  double critical_force_at(double load_n) const {
    return model_.floor_friction > 0.0 ? critical_force_by_load(load_n) : model_.critical_force_n;
  }
  /// The wheel speeds [rad/s] the estimated motion gives: what a wheel that rolls with it turns at.
  kinematics::WheelVector consistent_wheel_speeds() const {
    return kinematics_.wheel_speeds(velocity_estimate_) / model_.layout.wheel_radius_m;
  }
  /// μ·N with the carpet's μ (none under a negative load).
  double critical_force_by_load(double load_n) const { return agent::critical_force_by_load(model_.floor_friction, load_n); }
  void detect_failures(const ControllerInput& input);
  void detect_slip(const ControllerInput& input);
  void estimate(const ControllerInput& input);
  // The inertial witness (the accelerometer integrated, its bias estimated while the
  // wheels agree): on by one tick, and corrected towards the wheels' estimate.
  void propagate_inertial(const ControllerInput& input);
  void correct_inertial(const ControllerInput& input);
  // (vx, vy) now, from the window's mean velocity `xy` (half a window old): turned on by
  // the robot's turn since and advanced by the measured acceleration.
  Eigen::Vector2d to_now(const Eigen::Vector2d& xy) const;
  // Three wheels: (vx, vy) from the two wheels other than `wheel` and the gyro's turn, as
  // the window measured it; false if those two drive along one line.
  bool xy_without(int wheel, double gyro_rim_mps, Eigen::Vector2d& xy) const;
  double window_age_s() const;
  void control(const ControllerInput& input);

  RobotModel model_;
  double period_s_;
  ControllerTuning tuning_;
  kinematics::Kinematics kinematics_;
  int n_;
  double counts_per_wheel_rad_;
  double wheel_torque_constant_;   // k_t · gear [N·m/A at the wheel]
  double wheel_back_emf_;          // k_e · gear [V per wheel rad/s]
  double slip_threshold_mps_;
  // The encoder check's disagreement threshold for the window it was worked out for (it
  // changes only while the history fills).
  int encoder_threshold_window_ = -1;
  double encoder_threshold_radps_ = 0.0;

  // Indexed by failed-motor mask (2ⁿ entries): allocation and capability.
  std::vector<kinematics::DegradedAllocation> allocations_;
  std::vector<Capability> capabilities_;
  // Per excluded wheel: velocity estimate and residual without it (slip isolation).
  std::array<kinematics::BodyFromWheel, kMaxWheels> estimate_without_;
  std::array<kinematics::WheelFromWheel, kMaxWheels> residual_without_;
  // Three wheels, per excluded wheel: the inverse of the other two rows' (vx, vy) part of D
  // (false: they drive along one line).
  std::array<Eigen::Matrix2d, kMaxWheels> two_wheel_inverse_{};
  std::array<bool, kMaxWheels> two_wheel_ok_{};
  // Wheel loads [N] from (M g, −M h a_x, −M h a_y), as the field has them (LoadRows,
  // traction_scale.hpp: the tick asks for loads up to 18 times).
  LoadRows load_rows_;
  double moment_per_mps2_ = 0.0;  // −M h: the tilting moment per m/s² of acceleration
  // The same with each wheel lifted in turn, and whether the robot stands on the others
  // then (its centre of mass inside their contacts: every load positive).
  std::array<LoadRows, kMaxWheels> load_rows_without_;
  std::array<bool, kMaxWheels> stands_without_{};

  double excitation_v_;
  double excitation_gate_a_;       // |ΔV| / R below this says nothing (current-sensor noise)
  double max_wheel_speed_radps_;   // twice the no-load speed at full supply: no motor turns a wheel faster
  double max_counts_per_s_;        // the same in encoder counts (the plausibility bound)

  // State.
  bool started_ = false;
  std::uint64_t last_tick_ = 0;
  double dt_s_ = 0.0;              // sim time since the last tick this firmware saw
  bool consecutive_ = false;       // the last tick was the one before this one
  // Encoder counts as the firmware trusts them (an implausible step replaced by the
  // motor's estimate), and the tick of each, in a ring ≥ the speed window.
  std::array<std::array<std::int64_t, kMaxWheels>, 16> count_history_{};
  std::array<std::uint64_t, 16> tick_history_{};
  int history_size_ = 0;
  int history_head_ = 0;
  std::array<std::int64_t, kMaxWheels> last_raw_count_{};
  std::array<std::int64_t, kMaxWheels> trusted_count_{};
  std::array<bool, kMaxWheels> implausible_{};  // this tick's count step was impossible
  kinematics::WheelVector wheel_speed_radps_;  // measured (the motor's estimate for a failed encoder)
  kinematics::WheelVector encoder_speed_radps_;  // from the trusted counts, over the window
  kinematics::WheelVector raw_encoder_speed_radps_;  // from the counts as read (what an encoder under suspicion says)
  std::array<std::array<std::int64_t, kMaxWheels>, 16> raw_count_history_{};  // counts as read, with count_history_
  kinematics::WheelVector rim_speed_mps_;
  // The motor equation's wheel speed (V − R I) / k_e per tick (NaN: not known), in a ring.
  std::array<std::array<double, kMaxWheels>, 16> motor_speed_history_{};
  std::array<double, kMaxWheels> motor_speed_radps_{};  // its mean over the window (NaN: not known)
  kinematics::BodyVector velocity_estimate_ = kinematics::BodyVector::Zero();  // (vx, vy, Rω), now
  kinematics::BodyVector window_velocity_ = kinematics::BodyVector::Zero();    // the same, as the window measured it
  // This tick's turn of frame R since the window's middle, −ω·window/2 (to_now and estimate
  // both turn by it: one sine and cosine a tick).
  Eigen::Matrix2d window_turn_ = Eigen::Matrix2d::Identity();
  kinematics::BodyVector reference_ = kinematics::BodyVector::Zero();           // ramped command
  kinematics::BodyVector integral_ = kinematics::BodyVector::Zero();
  std::uint64_t command_tick_ = 0;           // issue tick of the command in force
  Eigen::Vector2d last_command_xy_ = Eigen::Vector2d::Zero();
  double command_turn_radps_ = 0.0;          // how fast the held command turns on in R
  // Voltages sent, by tick % 64: the current a motor draws is judged against the voltage
  // that really drove it (in realtime that can be a few ticks old).
  std::array<std::array<double, kMaxWheels>, 64> sent_voltages_v_{};
  std::array<std::uint64_t, 64> sent_ticks_{};
  std::array<double, kMaxWheels> last_applied_v_{};
  std::array<double, kMaxWheels> last_current_a_{};
  std::array<double, kMaxWheels> last_commanded_current_a_{};
  bool last_applied_known_ = false;
  std::array<double, kMaxWheels> failure_evidence_{};   // CUSUM of "the current does not follow"
  std::array<double, kMaxWheels> recovery_evidence_{};  // CUSUM of "it follows" (while failed)
  std::array<int, kMaxWheels> alive_ticks_{};           // ticks since the current last followed (0: this one)
  std::array<int, kMaxWheels> locked_evidence_{};
  std::array<int, kMaxWheels> locked_test_left_{};   // ticks of pulse still to give
  std::array<bool, kMaxWheels> locked_test_turned_{};        // by its encoder
  std::array<bool, kMaxWheels> locked_test_motor_turned_{};  // by the motor equation
  std::array<double, kMaxWheels> locked_test_sign_{};
  std::array<int, kMaxWheels> locked_retest_wait_{};
  kinematics::WheelVector static_grip_current_a_;     // current for μ·Nᵢ (static loads)
  std::array<int, kMaxWheels> encoder_evidence_{};
  std::array<int, kMaxWheels> encoder_recovery_{};
  std::array<double, kMaxWheels> grip_scale_{};  // torque reduction on a slipping wheel
  // The traction forces asked for, by tick % 16: what a slip declared a few ticks later
  // was caused by.
  std::array<std::array<double, kMaxWheels>, 16> force_history_{};
  std::array<Eigen::Vector2d, 16> velocity_history_{};  // (vx, vy) estimated, by tick % 16
  std::array<std::uint64_t, 16> velocity_history_tick_{};  // each slot's tick (all ones: none yet)
  double floor_grip_ = 1.0;
  double since_slip_s_ = 0.0;
  int last_slip_wheel_ = -1;  // the wheel blamed for the last slip declared (−1: none, or not known)
  int free_spin_wheel_ = -1;                            // the wheel of free_spin_tick_
  std::array<double, kMaxWheels> free_spin_weight_{};  // each wheel's recent spin-ups, fading
  std::array<std::uint64_t, kMaxWheels> spun_up_tick_{};  // its last free spin-up to a higher speed (0: none)
  std::uint64_t free_spin_tick_ = 0;  // the last tick a wheel spun up without load (0: never)
  std::array<double, kMaxWheels> isolation_score_{};  // smoothed, so one noisy tick cannot move the blame
  Eigen::Vector2d inertial_velocity_ = Eigen::Vector2d::Zero();  // (vx, vy) now, from the accelerometer
  Eigen::Vector2d accelerometer_bias_ = Eigen::Vector2d::Zero();  // its estimate
  Eigen::Vector2d acceleration_ = Eigen::Vector2d::Zero();        // this tick's reading, bias taken off
  bool slip_evidence_ = false;  // this tick's evidence was above the threshold
  kinematics::WheelMask failed_;
  kinematics::WheelMask encoder_failed_;
  kinematics::WheelMask locked_;  // failed because locked: recovered only by turning again
  int slip_ticks_ = 0;
  int clear_ticks_ = 0;
  bool slip_detected_ = false;
  int slipping_wheel_ = -1;
  double residual_norm_ = 0.0;
  ControllerOutput output_;
};

}  // namespace omni::agent
