#include "server/view/steering.hpp"

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "core/checks.hpp"
#include "server/ssl/teleports.hpp"

namespace omni::server::view {
namespace {

using Json = nlohmann::json;

Result<double> number(const Json& request, const char* name) {
  const auto it = request.find(name);
  if (it == request.end()) return Error{std::string(name) + ": missing"};
  if (!it->is_number()) return Error{std::string(name) + ": not a number"};
  const double v = it->get<double>();
  if (!std::isfinite(v)) return Error{std::string(name) + ": not finite"};
  return v;
}

Result<int> whole(const Json& request, const char* name, int lo, int hi) {
  Result<double> v = number(request, name);
  if (!v) return v.error();
  if (v.value() != std::floor(v.value()) || v.value() < lo || v.value() > hi) {
    return Error{std::string(name) + ": " + number_text(v.value()) + " is not a whole number " + std::to_string(lo) + " … " +
                 std::to_string(hi)};
  }
  return static_cast<int>(v.value());
}

// The world index of the robot the request names by team and number.
Result<int> robot_of(const Json& request, const SteerContext& context) {
  const auto team = request.find("team");
  if (team == request.end() || !team->is_string() || (*team != "blue" && *team != "yellow")) {
    return Error{"team: blue or yellow"};
  }
  Result<int> n = whole(request, "number", 0, 1000);
  if (!n) return n.error();
  const int index = ssl::robot_index(context.robots, *team == "blue", n.value());
  if (index < 0) return Error{"number: " + team->get<std::string>() + " has no robot " + std::to_string(n.value())};
  return index;
}

Status position(const Json& request, const SteerContext& context, SteerAction& action) {
  Result<double> x = number(request, "x_m");
  if (!x) return x.error();
  Result<double> y = number(request, "y_m");
  if (!y) return y.error();
  if (!ssl::on_floor(context.field, x.value(), y.value())) {
    return Error{"(" + number_text(x.value()) + ", " + number_text(y.value()) + ") m is not on the floor inside the walls"};
  }
  action.x_m = x.value();
  action.y_m = y.value();
  return Status::success();
}

}  // namespace

const char* to_string(SteerAction::Kind kind) {
  switch (kind) {
    case SteerAction::Kind::pause: return "pause";
    case SteerAction::Kind::resume: return "resume";
    case SteerAction::Kind::step: return "step";
    case SteerAction::Kind::speed: return "speed";
    case SteerAction::Kind::place_ball: return "place_ball";
    case SteerAction::Kind::place_robot: return "place_robot";
    case SteerAction::Kind::fault: return "fault";
  }
  return "unknown";
}

Result<SteerAction> parse_steering(std::string_view body, const SteerContext& context) {
  const Json request = Json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (request.is_discarded() || !request.is_object()) return Error{"the request is not a JSON object"};
  const auto name = request.find("action");
  if (name == request.end() || !name->is_string()) return Error{"action: missing (pause, resume, step, speed, place_ball, place_robot, fault)"};
  SteerAction action;
  const std::string& a = name->get_ref<const std::string&>();
  if (a == "pause") {
    action.kind = SteerAction::Kind::pause;
  } else if (a == "resume") {
    action.kind = SteerAction::Kind::resume;
  } else if (a == "step") {
    action.kind = SteerAction::Kind::step;
    if (request.contains("frames")) {
      Result<int> frames = whole(request, "frames", 1, 600);
      if (!frames) return frames.error();
      action.frames = frames.value();
    }
  } else if (a == "speed") {
    action.kind = SteerAction::Kind::speed;
    const auto speed = request.find("speed");
    if (speed == request.end()) return Error{"speed: missing (max, or 0.05 … 10)"};
    if (speed->is_string() && *speed == "max") {
      if (context.clock != Clock::lockstep) {
        return Error{"speed: max is a lockstep match's (as fast as the agents answer); a realtime match runs at 0.05 … 10"};
      }
      action.flat_out = true;
    } else {
      double v = NAN;
      if (speed->is_number()) {
        v = speed->get<double>();
      } else if (speed->is_string()) {
        const std::string& text = speed->get_ref<const std::string&>();
        char* end = nullptr;
        v = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size()) v = NAN;
      }
      if (!(v >= ClockPace::kMin && v <= ClockPace::kMax)) return Error{"speed: max, or a number 0.05 … 10 (sim seconds per wall second)"};
      action.speed = v;
    }
  } else if (a == "place_ball") {
    action.kind = SteerAction::Kind::place_ball;
    if (Status s = position(request, context, action); !s) return s.error();
  } else if (a == "place_robot") {
    action.kind = SteerAction::Kind::place_robot;
    Result<int> robot = robot_of(request, context);
    if (!robot) return robot.error();
    action.robot = robot.value();
    if (Status s = position(request, context, action); !s) return s.error();
    Result<double> heading = number(request, "orientation_rad");
    if (!heading) return heading.error();
    action.orientation_rad = std::remainder(heading.value(), 2 * M_PI);
  } else if (a == "fault") {
    action.kind = SteerAction::Kind::fault;
    Result<int> robot = robot_of(request, context);
    if (!robot) return robot.error();
    action.robot = robot.value();
    const int wheels = static_cast<std::size_t>(robot.value()) < context.wheel_counts.size()
                           ? context.wheel_counts[static_cast<std::size_t>(robot.value())]
                           : 0;
    Result<double> wheel = number(request, "wheel");
    if (!wheel) return wheel.error();
    if (wheel.value() != std::floor(wheel.value()) || wheel.value() < 1 || wheel.value() > wheels) {
      return Error{"wheel " + number_text(wheel.value()) + ": " + request["team"].get<std::string>() + " " +
                   std::to_string(request["number"].get<int>()) + " has " + std::to_string(wheels) + " wheels, 1 … " +
                   std::to_string(wheels)};
    }
    const auto kind = request.find("kind");
    if (kind == request.end() || !kind->is_string()) return Error{"kind: missing"};
    static constexpr field::FaultKind kKinds[] = {field::FaultKind::motor_open,   field::FaultKind::motor_weak,
                                                  field::FaultKind::motor_locked, field::FaultKind::encoder_dead,
                                                  field::FaultKind::encoder_stuck, field::FaultKind::wheel_lifted,
                                                  field::FaultKind::clear};
    bool known = false;
    for (field::FaultKind k : kKinds) {
      if (*kind == field::to_string(k)) {
        action.fault.kind = k;
        known = true;
      }
    }
    if (!known) {
      return Error{"kind: '" + kind->get<std::string>() +
                   "' is not motor_open, motor_weak, motor_locked, encoder_dead, encoder_stuck, wheel_lifted or clear"};
    }
    action.fault.robot = robot.value();
    action.fault.wheel = static_cast<int>(wheel.value()) - 1;
    if (action.fault.kind == field::FaultKind::motor_weak) {
      action.fault.torque_scale = 0.5;
      if (request.contains("torque_scale")) {
        Result<double> scale = number(request, "torque_scale");
        if (!scale) return scale.error();
        if (scale.value() < 0 || scale.value() > 1) return Error{"torque_scale: " + number_text(scale.value()) + " is not 0 … 1"};
        action.fault.torque_scale = scale.value();
      }
    }
  } else {
    return Error{"action: '" + a + "' is not pause, resume, step, speed, place_ball, place_robot or fault"};
  }
  return action;
}

}  // namespace omni::server::view
