#pragma once
// The simulated field: Box2D rigid bodies for robots, ball and walls, with our own
// per-wheel motor and traction model (DESIGN.md "The field model"). Box2D types never
// appear here. One World is used by one thread.

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "field/faults.hpp"
#include "field/field_spec.hpp"
#include "field/robot_spec.hpp"
#include "core/result.hpp"
#include "kinematics/types.hpp"

namespace omni {
class HelperThread;  // core/helper_thread.hpp
}

namespace omni::field {

using kinematics::kMaxWheels;

/// A pose in field frame F: position [m] and orientation [rad], the angle in F of the
/// robot's forward axis (R's y axis; docs/frames.md).
struct Pose {
  double x_m = 0.0;
  double y_m = 0.0;
  double orientation_rad = 0.0;
};

/// Where a robot starts, and which robot it is.
struct RobotSetup {
  RobotSpec spec{};
  Pose pose_field{};
  bool present = true;  ///< an absent robot is off the field and takes no part
};

/// Everything a World is built from. Read once; check it with validate().
struct WorldSpec {
  FieldSpec field{};
  BallSpec ball{};
  std::vector<RobotSetup> robots;
  Vec2 ball_position_field{};
  double step_s = 0.001;          ///< fixed physics step [s] (1 kHz)
  int velocity_iterations = 8;    ///< Box2D's contact solver, Step(h, 8, 3)
  int position_iterations = 3;
  int traction_iterations = 2;    ///< rounds of the wheel traction solve (rollers, then drives)
  /// The motor drivers' command timeout [s of sim time]: a robot whose last command is
  /// older than this has its motors cut to 0 V (and its kicker and dribbler off), as a
  /// real driver does when its firmware falls silent. Reported as a motor_timeout event.
  double motor_timeout_s = 0.05;
  std::uint64_t seed = 1;         ///< sensor noise; one stream per robot derived from it
  Status validate() const;
};

/// What one robot is told to do this step: its firmware's outputs.
struct RobotCommand {
  std::array<double, kMaxWheels> voltages_v{};  ///< per wheel, clamped to ±supply
  double kick_speed_mps = 0.0;                   ///< > 0 arms the kicker: fires when the ball touches the front
  bool dribbler_on = false;
};

/// Ground truth for one wheel after a step.
struct WheelState {
  double speed_radps = 0.0;     ///< wheel angular speed; rim speed = this × wheel radius (+ along dᵢ)
  double voltage_v = 0.0;       ///< terminal voltage applied (after clamping)
  double current_a = 0.0;       ///< motor current (0 for an open motor)
  double traction_n = 0.0;      ///< floor force on the robot along the drive direction dᵢ
  double roller_force_n = 0.0;  ///< floor force along the axle (roller friction)
  double normal_load_n = 0.0;
  double slip_mps = 0.0;        ///< contact slip along dᵢ: chassis point speed − rim speed
  WheelFaults faults{};
};

/// Ground truth for one robot after a step.
struct RobotState {
  bool present = true;
  Pose pose_field{};
  Vec2 velocity_field{};   ///< centre-of-mass velocity [m/s] in F
  double omega_radps = 0;  ///< yaw rate, counter-clockwise
  Vec2 velocity_robot{};   ///< the same velocity in R (x right, y forward)
  int wheel_count = 0;
  std::array<WheelState, kMaxWheels> wheels{};
  bool ball_in_dribbler = false;
  bool motors_timed_out = false;  ///< no command for motor_timeout_s: the drivers hold 0 V
};

/// What a real robot can measure of itself, from the model with seeded noise.
struct RobotSensors {
  std::array<std::int64_t, kMaxWheels> encoder_counts{};  ///< motor-shaft counts, quantised
  /// The counts one step earlier (the wheel speed they give: World::encoder_speed_radps).
  std::array<std::int64_t, kMaxWheels> previous_encoder_counts{};
  std::array<double, kMaxWheels> motor_current_a{};
  double gyro_radps = 0.0;
  /// The accelerometer: the centre of mass's acceleration in the field, in R's axes
  /// [m/s²], with its robot's constant bias and seeded noise (its own stream, so the
  /// other sensors read as they did before it existed).
  Vec2 accelerometer_mps2{};
  bool ball_in_dribbler = false;
};

/// The ball's ground truth.
struct BallState {
  Vec2 position_field{};
  Vec2 velocity_field{};
  bool rolling = true;  ///< false while sliding (after a kick or a bounce)
};

/// Things that happened during one step, in order.
struct FieldEvent {
  /// motor_timeout: a robot's drivers cut its motors (no command for motor_timeout_s).
  enum class Kind : std::uint8_t { kick, fault_applied, motor_timeout };
  Kind kind = Kind::kick;
  std::int64_t tick = 0;
  int robot = -1;
  int wheel = -1;
  FaultKind fault = FaultKind::clear;  ///< for fault_applied
  double speed_mps = 0.0;              ///< for kick: the ball's speed afterwards
};

/// The world. Move-only; one thread.
class World {
 public:
  /// Validates the spec and builds the Box2D world. Errors name the robot and the field.
  static Result<World> create(const WorldSpec& spec);
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  ~World();

  /// Sets robot's command for the following steps (and restarts its drivers' timeout).
  /// Errors (command ignored): robot index out of range, or a non-finite value. Tick-safe.
  Status set_command(int robot, const RobotCommand& command);

  /// Advances by one fixed step: due faults → wheel model → ball → Box2D → kicks → sensors.
  void step();
  /// With a helper (not owned; null: none), step() runs half of the robots' wheel models
  /// and sensors on it — each robot's are its own, so the results are the same.
  void share_steps_with(HelperThread* helper);

  std::int64_t tick() const;
  double time_s() const;
  double step_s() const;
  int robot_count() const;

  const RobotState& robot(int index) const;
  const RobotSensors& sensors(int index) const;
  /// The wheel angular speed [rad/s] robot `index`'s encoder on `wheel` says over the last
  /// step (its count difference; 0 from a dead or stuck encoder).
  double encoder_speed_radps(int index, int wheel) const;
  const RobotSpec& robot_spec(int index) const;
  BallState ball() const;
  const BallSpec& ball_spec() const;
  const FieldSpec& field() const;
  /// Events of the last step() (cleared at the start of each step).
  std::span<const FieldEvent> events() const;

  /// Applies a fault now. Errors: robot or wheel out of range, torque scale outside [0, 1].
  Status apply_fault(const Fault& fault);
  /// Applies a fault when the sim reaches time_s (rounded to whole steps); same errors,
  /// plus a time in the past.
  Status schedule_fault(double time_s, const Fault& fault);
  /// Adds a floor patch. Errors: non-finite corners, min > max, scale < 0.
  Status add_floor_patch(const FloorPatch& patch);

  /// Teleports a robot (for restarts and tests): pose set, velocities and wheel speeds zeroed.
  Status place_robot(int index, const Pose& pose_field);
  /// Takes a robot off the field (absent) or puts it back at pose_field.
  Status set_robot_present(int index, bool present, const Pose& pose_field = {});
  /// Teleports the ball with a velocity; rolling says whether it rolls or slides.
  void place_ball(Vec2 position_field, Vec2 velocity_field = {}, bool rolling = true);

  /// A hash over the physical state of every body and wheel (not the sensor noise):
  /// equal hashes ⇔ bit-identical physics (STYLE.md §15).
  std::uint64_t state_hash() const;

 private:
  struct Impl;
  explicit World(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace omni::field
