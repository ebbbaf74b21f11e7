#pragma once
// What the live view's page may ask for (POST /steer, a JSON object with "action"):
//   {"action":"pause"}, {"action":"resume"}
//   {"action":"step", "frames":N}       run N vision frames (1/60 s each; 1 … 600, default 1), then hold
//   {"action":"speed", "speed":S}       S "max" (lockstep: as fast as the agents answer) or sim
//                                       seconds per wall second, 0.05 … 10 (a number or its text)
//   {"action":"place_ball", "x_m":X, "y_m":Y}                       at rest, on the floor
//   {"action":"place_robot", "team":"blue", "number":N, "x_m":X, "y_m":Y, "orientation_rad":A}
//   {"action":"fault", "team":"blue", "number":N, "wheel":W (1-based), "kind":K, "torque_scale":S}
//     K: motor_open, motor_weak (torque_scale 0 … 1, default 0.5), motor_locked,
//     encoder_dead, encoder_stuck, wheel_lifted, clear
// parse_steering checks every field against the match (its robots and wheels, its field,
// its clock) and says what is wrong; nothing it accepts can be refused later for its form.

#include <span>
#include <string_view>

#include "core/result.hpp"
#include "field/faults.hpp"
#include "field/field_spec.hpp"
#include "server/runtime/clock_driver.hpp"
#include "server/ssl/vision_packets.hpp"

namespace omni::server::view {

struct SteerAction {
  enum class Kind { pause, resume, step, speed, place_ball, place_robot, fault };
  Kind kind = Kind::pause;
  int frames = 1;          ///< step
  bool flat_out = false;   ///< speed: "max"
  double speed = 1.0;      ///< speed: sim s per wall s (not flat_out)
  double x_m = 0, y_m = 0, orientation_rad = 0;  ///< placements, field frame F
  int robot = -1;          ///< place_robot, fault: world index
  field::Fault fault;      ///< fault (robot and wheel 0-based)
  bool changes_world() const { return kind == Kind::place_ball || kind == Kind::place_robot || kind == Kind::fault; }
};

/// What a request is checked against.
struct SteerContext {
  std::span<const ssl::RobotIdentity> robots;  ///< who each world robot is
  std::span<const int> wheel_counts;           ///< per world robot
  field::FieldSpec field;
  Clock clock = Clock::lockstep;
};

/// Errors name the field that is wrong and why ("wheel 5: blue 2 has 4 wheels, 1 … 4").
Result<SteerAction> parse_steering(std::string_view body, const SteerContext& context);

/// "pause", "place_robot", … (the action's name in the request).
const char* to_string(SteerAction::Kind kind);

}  // namespace omni::server::view
