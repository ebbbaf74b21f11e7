#include "server/match/match_setup.hpp"

#include "core/checks.hpp"

#include <cmath>

namespace omni::server {
namespace {

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  for (char c : text) {
    if (c == separator) {
      parts.push_back(part);
      part.clear();
    } else {
      part += c;
    }
  }
  parts.push_back(part);
  return parts;
}

}  // namespace

Status ViewOptions::check() const {
  if (!(frame_rate_hz >= 1.0 && frame_rate_hz <= 60.0)) {
    return Error{"the live view's frame rate must be 1 … 60 frames per second, not " + number_text(frame_rate_hz)};
  }
  return Status::success();
}

Result<ScheduledFault> parse_fault(const std::string& text, int robots_per_team) {
  const auto at = text.find('@');
  if (at == std::string::npos) return Error{"fault '" + text + "': missing '@TIME' (e.g. blue:2:motor1:open@30s)"};
  std::string time = text.substr(at + 1);
  if (!time.empty() && time.back() == 's') time.pop_back();
  char* end = nullptr;
  const double time_s = std::strtod(time.c_str(), &end);
  if (time.empty() || *end != '\0' || !std::isfinite(time_s) || time_s < 0.0 || time_s > 1e6) {
    return Error{"fault '" + text + "': '" + text.substr(at + 1) + "' is not a time (a finite number of seconds >= 0)"};
  }
  const std::vector<std::string> parts = split(text.substr(0, at), ':');
  if (parts.size() != 4) return Error{"fault '" + text + "': expected team:robot:motorN:kind@time"};
  ScheduledFault result;
  result.text = text;
  result.time_s = time_s;
  if (parts[0] != "blue" && parts[0] != "yellow") return Error{"fault '" + text + "': team '" + parts[0] + "' is not blue or yellow"};
  // Digits only and at most two of them: no sign, no overflow into another robot's index.
  const bool digits = !parts[1].empty() && parts[1].size() <= 2 && parts[1].find_first_not_of("0123456789") == std::string::npos;
  const int number = digits ? std::stoi(parts[1]) : -1;
  if (!digits || number >= robots_per_team) {
    return Error{"fault '" + text + "': robot '" + parts[1] + "' is not 0 … " + std::to_string(robots_per_team - 1)};
  }
  result.fault.robot = (parts[0] == "blue" ? 0 : robots_per_team) + number;
  const std::string motor_digits = parts[2].rfind("motor", 0) == 0 ? parts[2].substr(5) : std::string();
  if (motor_digits.empty() || motor_digits.size() > 2 || motor_digits.find_first_not_of("0123456789") != std::string::npos) {
    return Error{"fault '" + text + "': '" + parts[2] + "' is not motorN (motors numbered from 1)"};
  }
  const int motor = std::stoi(motor_digits);
  if (motor < 1 || motor > kinematics::kMaxWheels) return Error{"fault '" + text + "': no motor " + parts[2].substr(5)};
  result.fault.wheel = motor - 1;
  std::string kind = parts[3];
  double value = 0.5;
  bool has_value = false;
  if (const auto eq = kind.find('='); eq != std::string::npos) {
    const std::string value_text = kind.substr(eq + 1);
    char* value_end = nullptr;
    value = std::strtod(value_text.c_str(), &value_end);
    kind = kind.substr(0, eq);
    has_value = true;
    if (value_text.empty() || *value_end != '\0' || !std::isfinite(value) || value <= 0.0 || value > 1.0) {
      return Error{"fault '" + text + "': '" + value_text + "' is not a torque scale (a number in (0, 1])"};
    }
  }
  if (has_value && kind != "weak") return Error{"fault '" + text + "': only weak takes a value (weak=0.5)"};
  if (kind == "open") {
    result.fault.kind = field::FaultKind::motor_open;
  } else if (kind == "weak") {
    result.fault.kind = field::FaultKind::motor_weak;
    result.fault.torque_scale = value;
  } else if (kind == "locked") {
    result.fault.kind = field::FaultKind::motor_locked;
  } else if (kind == "encoder_dead") {
    result.fault.kind = field::FaultKind::encoder_dead;
  } else if (kind == "encoder_stuck") {
    result.fault.kind = field::FaultKind::encoder_stuck;
  } else if (kind == "lifted") {
    result.fault.kind = field::FaultKind::wheel_lifted;
  } else {
    return Error{"fault '" + text + "': kind '" + kind + "' is not open, weak[=scale], locked, encoder_dead, encoder_stuck or lifted"};
  }
  return result;
}

Status check_fault_fits(const ScheduledFault& fault, const MatchRunOptions& options) {
  const int per_team = options.match.robots_per_team;
  const TeamColor team = fault.fault.robot < per_team ? TeamColor::blue : TeamColor::yellow;
  const int number = fault.fault.robot % std::max(1, per_team);
  const int motors = match_robot(options, team, number).layout.wheel_count();
  if (fault.fault.wheel < 0 || fault.fault.wheel >= motors) {
    return Error{"fault '" + fault.text + "': " + to_string(team) + " " + std::to_string(number) + " has " +
                 std::to_string(motors) + " motors (motor1 … motor" + std::to_string(motors) + ")"};
  }
  return Status::success();
}

field::FieldSpec match_field(const MatchRunOptions& options) {
  if (options.custom_field) return *options.custom_field;
  return options.division_a ? field::FieldSpec::division_a() : field::FieldSpec::division_b();
}

field::RobotSpec match_robot(const MatchRunOptions& options, TeamColor team, int number) {
  const std::vector<field::RobotSpec>& robots = team == TeamColor::blue ? options.blue_robots : options.yellow_robots;
  if (number >= 0 && static_cast<std::size_t>(number) < robots.size()) return robots[static_cast<std::size_t>(number)];
  return field::RobotSpec{};
}

field::WorldSpec match_world(const MatchRunOptions& options) {
  const int per_team = options.match.robots_per_team;
  field::WorldSpec spec = match_world(per_team, options.division_a, options.match.seed);
  spec.field = match_field(options);
  spec.ball = options.ball;
  spec.motor_timeout_s = options.motor_timeout_s;
  for (int i = 0; i < 2 * per_team; ++i) {
    field::RobotSetup& robot = spec.robots[static_cast<std::size_t>(i)];
    robot.spec = match_robot(options, i < per_team ? TeamColor::blue : TeamColor::yellow, i % per_team);
    robot.pose_field.y_m = -spec.field.width_m / 2 + 0.2;  // along the touch line (match_world)
  }
  return spec;
}

Result<MatchSetup> setup_match(const MatchRunOptions& options, const StrategyFactory& factory) {
  const int per_team = options.match.robots_per_team;
  if (per_team < 1 || per_team > 11) return Error{"--robots-per-team must be 1 … 11"};
  if (Status s = options.clock.check(); !s) return s.error();
  if (options.inproc_agents && !options.clock.waits_for_answers()) {
    return Error{"--agents inproc runs in lockstep only"};
  }
  MatchSetup setup;
  for (const auto* robots : {&options.blue_robots, &options.yellow_robots}) {
    if (!robots->empty() && robots->size() != static_cast<std::size_t>(per_team)) {
      return Error{"a team's robot list holds " + std::to_string(robots->size()) + " robots, not robots_per_team = " +
                   std::to_string(per_team)};
    }
  }
  setup.spec = match_world(options);
  Result<field::World> world = field::World::create(setup.spec);
  if (!world) return world.error();
  setup.world = std::make_unique<field::World>(std::move(world).value());
  for (std::size_t k = 0; k < options.floor_patches.size(); ++k) {
    if (Status s = setup.world->add_floor_patch(options.floor_patches[k]); !s) {
      return Error{"floor patch " + std::to_string(k + 1) + ": " + s.error().message};
    }
  }
  for (const std::string& text : options.faults) {
    Result<ScheduledFault> fault = parse_fault(text, per_team);
    if (!fault) return fault.error();
    if (Status s = check_fault_fits(fault.value(), options); !s) return s.error();
    if (Status s = setup.world->schedule_fault(fault.value().time_s, fault.value().fault); !s) {
      return Error{"fault '" + text + "': " + s.error().message};
    }
    setup.faults.push_back(fault.value());
  }
  setup.config = options.match;
  // The monitor takes a robot whose agent missed this many deadlines in a row as
  // unresponsive (in-process agents always answer).
  if (options.clock.waits_for_answers() && !options.inproc_agents) {
    setup.config.monitor.max_consecutive_missed = options.clock.max_consecutive_missed;
  }
  Result<std::unique_ptr<Match>> match = Match::create(setup.config, *setup.world, factory);
  if (!match) return match.error();
  setup.match = std::move(match).value();
  return setup;
}

}  // namespace omni::server
