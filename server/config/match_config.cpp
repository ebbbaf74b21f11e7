#include "server/config/match_config.hpp"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <utility>
#include <vector>

#include "core/checks.hpp"
#include "kinematics/wheel_layout.hpp"
#include "strategy/plugin_loader.hpp"
#include "strategy/registry.hpp"

namespace omni::server {

struct LoadedConfig::Impl {
  google::protobuf::TextFormat::ParseInfoTree tree;
};

namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::TextFormat;

constexpr std::size_t kMaxConfigBytes = 1u << 20;

// A field's path from the top of MatchConfig: names, and an index for repeated fields.
struct Step {
  std::string field;
  int index = -1;
};
using Path = std::vector<Step>;

std::string path_text(const Path& path) {
  std::string text;
  for (const Step& step : path) {
    if (!text.empty()) text += '.';
    text += step.field;
    if (step.index >= 0) text += "[" + std::to_string(step.index) + "]";
  }
  return text;
}

Path operator+(Path path, Step step) {
  path.push_back(std::move(step));
  return path;
}

// A problem found while checking: where, and what.
struct Problem {
  Path path;
  std::string message;
};

// The line and column (1-based) where the deepest written part of `path` was written, or
// {0, 0} if nothing of it was (a default, or a configuration built in code).
std::pair<int, int> locate(const LoadedConfig::Impl* impl, const Path& path) {
  if (impl == nullptr) return {0, 0};
  const TextFormat::ParseInfoTree* tree = &impl->tree;
  const Descriptor* descriptor = proto::MatchConfig::descriptor();
  std::pair<int, int> found{0, 0};
  for (const Step& step : path) {
    if (descriptor == nullptr || tree == nullptr) break;
    const FieldDescriptor* field = descriptor->FindFieldByName(step.field);
    if (field == nullptr) break;
    const int index = field->is_repeated() ? std::max(step.index, 0) : -1;
    const TextFormat::ParseLocation location = tree->GetLocation(field, index);
    if (location.line < 0) break;
    found = {location.line + 1, location.column + 1};
    if (field->type() != FieldDescriptor::TYPE_MESSAGE) break;
    tree = tree->GetTreeForNested(field, index);
    descriptor = field->message_type();
  }
  return found;
}

Error to_error(const Problem& problem, const std::string& name, const LoadedConfig::Impl* impl) {
  std::string where;
  if (!name.empty()) {
    where = name;
    const auto [line, column] = locate(impl, problem.path);
    if (line > 0) where += ":" + std::to_string(line) + ":" + std::to_string(column);
    where += ": ";
  }
  return Error{where + path_text(problem.path) + ": " + problem.message};
}


// Collects the parser's first error with its place.
class FirstError final : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int line, google::protobuf::io::ColumnNumber column, const std::string& message) override {
    if (!message_.empty()) return;
    line_ = line + 1;
    column_ = column + 1;
    message_ = message;
  }
  void AddWarning(int line, google::protobuf::io::ColumnNumber column, const std::string& message) override {
    (void)line;
    (void)column;
    (void)message;
  }
  std::string text(const std::string& name) const {
    return name + ":" + std::to_string(line_) + ":" + std::to_string(column_) + ": " +
           (message_.empty() ? "not a match configuration" : message_);
  }

 private:
  int line_ = 0;
  int column_ = 0;
  std::string message_;
};

// ---- Robots -------------------------------------------------------------------------

// The angle in degrees, written as short as it can be, that reads back as exactly `rad`
// (deg_to_rad of it): a configuration written from options must run the very same robot.
// 150° becomes 2.6179938779914944 rad, whose rad_to_deg is 150.00000000000003, which
// would read back one bit off; the shortest decimal that maps back to the radians is 150.
double degrees_for(double rad) {
  const double approximate = kinematics::rad_to_deg(rad);
  for (int digits = 6; digits <= 17; ++digits) {
    char text[40];
    std::snprintf(text, sizeof text, "%.*g", digits, approximate);
    const double candidate = std::strtod(text, nullptr);
    if (kinematics::deg_to_rad(candidate) == rad) return candidate;
  }
  double below = approximate;
  double above = approximate;
  for (int step = 0; step < 8; ++step) {
    below = std::nextafter(below, -1e300);
    above = std::nextafter(above, 1e300);
    if (kinematics::deg_to_rad(below) == rad) return below;
    if (kinematics::deg_to_rad(above) == rad) return above;
  }
  return approximate;
}

proto::RobotConfig robot_config_of(const field::RobotSpec& s) {
  proto::RobotConfig c;
  for (double angle : s.layout.axis_angles_rad) c.add_wheel_angles_deg(degrees_for(angle));
  c.set_contact_radius_m(s.layout.contact_radius_m);
  c.set_wheel_radius_m(s.layout.wheel_radius_m);
  c.set_mass_kg(s.layout.mass_kg);
  c.set_inertia_factor(s.layout.inertia_factor);
  c.set_chassis_radius_m(s.chassis_radius_m);
  c.set_front_distance_m(s.front_distance_m);
  proto::MotorConfig& m = *c.mutable_motor();
  m.set_torque_constant_nm_per_a(s.motor.torque_constant_nm_per_a);
  m.set_back_emf_constant_v_s_per_rad(s.motor.back_emf_constant_v_s_per_rad);
  m.set_winding_resistance_ohm(s.motor.winding_resistance_ohm);
  m.set_supply_voltage_v(s.motor.supply_voltage_v);
  m.set_gear_ratio(s.motor.gear_ratio);
  m.set_current_limit_a(s.motor.current_limit_a);
  m.set_rotor_inertia_kg_m2(s.motor.rotor_inertia_kg_m2);
  m.set_pwm_steps(static_cast<std::uint32_t>(std::max(0, s.motor.pwm_steps)));
  c.mutable_encoder()->set_counts_per_motor_rev(s.encoder.counts_per_motor_rev);
  c.mutable_encoder()->set_noise_counts(s.encoder.noise_counts);
  c.set_wheel_inertia_kg_m2(s.wheel_inertia_kg_m2);
  c.set_bearing_damping_nm_s_per_rad(s.bearing_damping_nm_s_per_rad);
  c.set_centre_of_mass_height_m(s.centre_of_mass_height_m);
  c.set_load_transfer(s.load_transfer);
  c.set_gyro_noise_radps(s.gyro_noise_radps);
  c.set_accelerometer_noise_mps2(s.accelerometer_noise_mps2);
  c.set_accelerometer_bias_mps2(s.accelerometer_bias_mps2);
  c.set_current_noise_a(s.current_noise_a);
  c.set_max_kick_speed_mps(s.max_kick_speed_mps);
  c.set_kicker_recharge_s(s.kicker_recharge_s);
  c.set_dribbler_max_force_n(s.dribbler_max_force_n);
  c.set_dribbler_capture_distance_m(s.dribbler_capture_distance_m);
  return c;
}

// `over` written on top of `base`: a field `over` sets wins; its wheel angles, if any,
// replace base's (a merge would append them).
proto::RobotConfig merged(proto::RobotConfig base, const proto::RobotConfig& over) {
  if (over.wheel_angles_deg_size() > 0) base.clear_wheel_angles_deg();
  base.MergeFrom(over);
  return base;
}

// A robot's spec from a configuration with every field filled in (merged onto the
// default robot), and the floor's friction.
field::RobotSpec robot_spec_of(const proto::RobotConfig& c, const proto::PhysicsConfig& physics) {
  field::RobotSpec s;
  s.layout.axis_angles_rad.clear();
  for (double degrees : c.wheel_angles_deg()) s.layout.axis_angles_rad.push_back(kinematics::deg_to_rad(degrees));
  s.layout.contact_radius_m = c.contact_radius_m();
  s.layout.wheel_radius_m = c.wheel_radius_m();
  s.layout.mass_kg = c.mass_kg();
  s.layout.inertia_factor = c.inertia_factor();
  s.chassis_radius_m = c.chassis_radius_m();
  s.front_distance_m = c.front_distance_m();
  s.motor.torque_constant_nm_per_a = c.motor().torque_constant_nm_per_a();
  s.motor.back_emf_constant_v_s_per_rad = c.motor().back_emf_constant_v_s_per_rad();
  s.motor.winding_resistance_ohm = c.motor().winding_resistance_ohm();
  s.motor.supply_voltage_v = c.motor().supply_voltage_v();
  s.motor.gear_ratio = c.motor().gear_ratio();
  s.motor.current_limit_a = c.motor().current_limit_a();
  s.motor.rotor_inertia_kg_m2 = c.motor().rotor_inertia_kg_m2();
  s.motor.pwm_steps = static_cast<int>(std::min<std::uint32_t>(c.motor().pwm_steps(), 1u << 20));
  s.encoder.counts_per_motor_rev = c.encoder().counts_per_motor_rev();
  s.encoder.noise_counts = c.encoder().noise_counts();
  s.wheel_inertia_kg_m2 = c.wheel_inertia_kg_m2();
  s.bearing_damping_nm_s_per_rad = c.bearing_damping_nm_s_per_rad();
  s.centre_of_mass_height_m = c.centre_of_mass_height_m();
  s.load_transfer = c.load_transfer();
  s.gyro_noise_radps = c.gyro_noise_radps();
  s.accelerometer_noise_mps2 = c.accelerometer_noise_mps2();
  s.accelerometer_bias_mps2 = c.accelerometer_bias_mps2();
  s.current_noise_a = c.current_noise_a();
  s.max_kick_speed_mps = c.max_kick_speed_mps();
  s.kicker_recharge_s = c.kicker_recharge_s();
  s.dribbler_max_force_n = c.dribbler_max_force_n();
  s.dribbler_capture_distance_m = c.dribbler_capture_distance_m();
  s.drive_friction = physics.floor_friction();
  s.roller_friction = physics.roller_friction();
  return s;
}

// ---- Checks -------------------------------------------------------------------------

bool finite_at_least(double value, double low) { return std::isfinite(value) && value >= low; }
bool finite_above(double value, double low) { return std::isfinite(value) && value > low; }

class Checker {
 public:
  std::optional<Problem> problem;
  bool ok() const { return !problem.has_value(); }
  void fail(Path path, std::string message) {
    if (!problem) problem = Problem{std::move(path), std::move(message)};
  }
  void positive(const Path& path, double value) {
    if (!finite_above(value, 0.0)) fail(path, number_text(value) + " must be a finite number > 0");
  }
  void non_negative(const Path& path, double value) {
    if (!finite_at_least(value, 0.0)) fail(path, number_text(value) + " must be a finite number >= 0");
  }
};

void check_robot(Checker& check, const Path& at, const proto::RobotConfig& c, const field::RobotSpec& spec) {
  const int wheels = c.wheel_angles_deg_size();
  if (wheels < kinematics::kMinWheels || wheels > kinematics::kMaxWheels) {
    check.fail(at + Step{"wheel_angles_deg"}, std::to_string(wheels) + " wheels; a robot has " +
                                                  std::to_string(kinematics::kMinWheels) + " … " +
                                                  std::to_string(kinematics::kMaxWheels));
    return;
  }
  if (!(spec.chassis_radius_m <= kMaxChassisRadiusM + 1e-12)) {
    check.fail(at + Step{"chassis_radius_m"}, number_text(spec.chassis_radius_m) +
                                                  " m is wider than the SSL rules allow (0.18 m diameter: at most " +
                                                  number_text(kMaxChassisRadiusM) + " m)");
    return;
  }
  if (Status s = spec.validate(); !s) {
    // The spec's own check names the field and its value; the layout's (angles, rank)
    // belong to the wheel angles.
    const bool layout = s.error().message.find("wheel") != std::string::npos ||
                        s.error().message.find("axis") != std::string::npos;
    check.fail(layout ? at + Step{"wheel_angles_deg"} : at, s.error().message);
  }
}

Result<ssl::OutputMode> output_mode(const std::string& text) {
  for (const ssl::OutputMode m : {ssl::OutputMode::off, ssl::OutputMode::unicast, ssl::OutputMode::multicast}) {
    if (text == ssl::to_string(m)) return m;
  }
  return Error{"'" + text + "' is not off, unicast or multicast"};
}

}  // namespace

// ---- Reading --------------------------------------------------------------------------

Result<LoadedConfig> parse_match_config(std::string_view text, const std::string& name) {
  auto impl = std::make_shared<LoadedConfig::Impl>();
  LoadedConfig loaded;
  loaded.name = name;
  TextFormat::Parser parser;
  FirstError errors;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(&impl->tree);
  if (!parser.ParseFromString(std::string(text), &loaded.config)) return Error{errors.text(name)};
  loaded.locations = std::move(impl);
  return loaded;
}

Result<LoadedConfig> read_match_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot be read"};
  std::string text;
  char buffer[65536];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxConfigBytes) return Error{path + ": larger than 1 MiB; not a match configuration"};
  }
  if (in.bad()) return Error{path + ": cannot be read"};
  return parse_match_config(text, path);
}

// ---- Defaults -------------------------------------------------------------------------

proto::MatchConfig default_match_config() { return match_config_of(MatchRunOptions{}); }

proto::MatchConfig effective_match_config(const proto::MatchConfig& config) {
  proto::MatchConfig e = default_match_config();
  if (config.blue().robot().wheel_angles_deg_size() > 0) e.mutable_blue()->mutable_robot()->clear_wheel_angles_deg();
  if (config.yellow().robot().wheel_angles_deg_size() > 0) e.mutable_yellow()->mutable_robot()->clear_wheel_angles_deg();
  e.MergeFrom(config);
  if (!config.ssl().vision().has_address()) {
    // The address left out is the mode's: multicast has its own.
    const bool multicast = e.ssl().vision().mode() == "multicast";
    e.mutable_ssl()->mutable_vision()->set_address(
        (multicast ? ssl::kDefaultMulticastVision : ssl::kDefaultUnicastVision).text());
  }
  if (!config.ssl().referee().has_address()) {
    const bool multicast = e.ssl().referee().mode() == "multicast";
    e.mutable_ssl()->mutable_referee()->set_address(
        (multicast ? ssl::kDefaultMulticastReferee : ssl::kDefaultUnicastReferee).text());
  }
  if (e.field().has_custom()) {
    // A custom field: the dimensions left out are the named division's.
    MatchRunOptions division;
    division.division_a = e.field().division() == "a";
    division.custom_field = match_field(division);
    proto::FieldDimensions filled = match_config_of(division).field().custom();
    filled.MergeFrom(e.field().custom());
    *e.mutable_field()->mutable_custom() = filled;
  }
  return e;
}

// ---- Configuration → options ------------------------------------------------------------

Result<MatchRunOptions> match_run_options(const proto::MatchConfig& config) {
  LoadedConfig loaded;
  loaded.config = config;
  return match_run_options(loaded);
}

Result<MatchRunOptions> match_run_options(const LoadedConfig& loaded) {
  const proto::MatchConfig e = effective_match_config(loaded.config);
  Checker check;
  MatchRunOptions o;
  auto failed = [&]() -> Error { return to_error(*check.problem, loaded.name, loaded.locations.get()); };

  // Teams and seed.
  if (e.robots_per_team() < 1 || e.robots_per_team() > 11) {
    check.fail({{"robots_per_team"}}, std::to_string(e.robots_per_team()) + " robots; a team has 1 … 11");
    return failed();
  }
  const int per_team = static_cast<int>(e.robots_per_team());
  o.match.robots_per_team = per_team;
  o.match.seed = e.seed();

  // Field.
  const std::string& division = e.field().division();
  if (division != "a" && division != "b") {
    check.fail({{"field"}, {"division"}}, "'" + division + "' is not a or b");
    return failed();
  }
  o.division_a = division == "a";
  if (e.field().has_custom()) {
    const proto::FieldDimensions& d = e.field().custom();
    field::FieldSpec f = o.division_a ? field::FieldSpec::division_a() : field::FieldSpec::division_b();
    if (d.has_length_m()) f.length_m = d.length_m();
    if (d.has_width_m()) f.width_m = d.width_m();
    if (d.has_boundary_width_m()) f.boundary_width_m = d.boundary_width_m();
    if (d.has_goal_width_m()) f.goal_width_m = d.goal_width_m();
    if (d.has_goal_depth_m()) f.goal_depth_m = d.goal_depth_m();
    if (d.has_defense_area_depth_m()) f.defense_area_depth_m = d.defense_area_depth_m();
    if (d.has_defense_area_width_m()) f.defense_area_width_m = d.defense_area_width_m();
    if (d.has_centre_circle_radius_m()) f.centre_circle_radius_m = d.centre_circle_radius_m();
    if (Status s = f.validate(); !s) {
      check.fail({{"field"}, {"custom"}}, s.error().message);
      return failed();
    }
    o.custom_field = f;
  }
  const field::FieldSpec field_spec = match_field(o);

  // Physics.
  const proto::PhysicsConfig& physics = e.physics();
  check.non_negative({{"physics"}, {"floor_friction"}}, physics.floor_friction());
  check.non_negative({{"physics"}, {"roller_friction"}}, physics.roller_friction());
  if (!std::isfinite(physics.motor_timeout_ms()) || physics.motor_timeout_ms() < 1.0 || physics.motor_timeout_ms() > 10000.0) {
    check.fail({{"physics"}, {"motor_timeout_ms"}}, number_text(physics.motor_timeout_ms()) + " must be 1 … 10000 ms");
  }
  if (!check.ok()) return failed();
  o.motor_timeout_s = physics.motor_timeout_ms() / 1000.0;
  const proto::BallConfig& b = physics.ball();
  o.ball.radius_m = b.radius_m();
  o.ball.mass_kg = b.mass_kg();
  o.ball.sliding_deceleration_mps2 = b.sliding_deceleration_mps2();
  o.ball.rolling_deceleration_mps2 = b.rolling_deceleration_mps2();
  o.ball.wall_restitution = b.wall_restitution();
  o.ball.robot_restitution = b.robot_restitution();
  if (Status s = o.ball.validate(); !s) {
    check.fail({{"physics"}, {"ball"}}, s.error().message);
    return failed();
  }
  const double wall_x = field_spec.length_m / 2 + field_spec.boundary_width_m;
  const double wall_y = field_spec.width_m / 2 + field_spec.boundary_width_m;
  for (int k = 0; k < physics.floor_patches_size(); ++k) {
    const proto::FloorPatch& p = physics.floor_patches(k);
    const Path at{{"physics"}, {"floor_patches", k}};
    if (!p.has_min_x_m() || !p.has_min_y_m() || !p.has_max_x_m() || !p.has_max_y_m()) {
      check.fail(at, "a patch needs min_x_m, min_y_m, max_x_m and max_y_m");
      return failed();
    }
    field::FloorPatch patch;
    patch.min_field = {p.min_x_m(), p.min_y_m()};
    patch.max_field = {p.max_x_m(), p.max_y_m()};
    if (p.has_friction_scale()) patch.friction_scale = p.friction_scale();
    for (const auto& [name, value] : {std::pair<const char*, double>{"min_x_m", p.min_x_m()}, {"min_y_m", p.min_y_m()},
                                      {"max_x_m", p.max_x_m()}, {"max_y_m", p.max_y_m()}}) {
      const double limit = name[4] == 'x' ? wall_x : wall_y;
      if (!std::isfinite(value) || std::abs(value) > limit) {
        check.fail(at + Step{name}, number_text(value) + " m is off the field (its walls are at ±" + number_text(limit) + " m)");
        return failed();
      }
    }
    if (!(patch.min_field.x < patch.max_field.x && patch.min_field.y < patch.max_field.y)) {
      check.fail(at, "the min corner (" + number_text(patch.min_field.x) + ", " + number_text(patch.min_field.y) +
                         ") must be below the max corner (" + number_text(patch.max_field.x) + ", " +
                         number_text(patch.max_field.y) + ") in x and y");
      return failed();
    }
    check.non_negative(at + Step{"friction_scale"}, patch.friction_scale);
    if (!check.ok()) return failed();
    o.floor_patches.push_back(patch);
  }

  // Teams: strategy and robots.
  const proto::RobotConfig default_robot = robot_config_of(field::RobotSpec{});
  for (const auto& [team_name, team, robots, strategy] :
       {std::tuple{"blue", &e.blue(), &o.blue_robots, &o.match.blue},
        std::tuple{"yellow", &e.yellow(), &o.yellow_robots, &o.match.yellow}}) {
    const Path at{{team_name}};
    *strategy = team->strategy();
    if (strategy->empty()) {
      check.fail(at + Step{"strategy"}, "empty: a built-in name or a plug-in's path");
      return failed();
    }
    if (*strategy != kExternalStrategy && !strategy::is_plugin_path(*strategy)) {
      const std::vector<std::string> names = strategy::builtin_names();
      if (std::find(names.begin(), names.end(), *strategy) == names.end()) {
        std::string list;
        for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
        check.fail(at + Step{"strategy"}, "unknown strategy '" + *strategy + "': not a built-in (" + list +
                                              "), external, nor a plug-in's path (with a '/')");
        return failed();
      }
    }
    if (team->robots_size() > per_team) {
      check.fail(at + Step{"robots", per_team}, std::to_string(team->robots_size()) +
                                                     " robots listed; the team has robots_per_team = " +
                                                     std::to_string(per_team));
      return failed();
    }
    const proto::RobotConfig team_robot = merged(default_robot, team->robot());
    for (int n = 0; n < per_team; ++n) {
      const bool listed = n < team->robots_size();
      const proto::RobotConfig robot = listed ? merged(team_robot, team->robots(n)) : team_robot;
      const field::RobotSpec spec = robot_spec_of(robot, physics);
      check_robot(check, listed ? at + Step{"robots", n} : at + Step{"robot"}, robot, spec);
      if (!check.ok()) return failed();
      robots->push_back(spec);
    }
  }

  // Realism.
  const proto::RealismConfig& realism = e.realism();
  check.non_negative({{"realism"}, {"vision_noise_m"}}, realism.vision_noise_m());
  check.non_negative({{"realism"}, {"vision_noise_rad"}}, realism.vision_noise_rad());
  if (!(std::isfinite(realism.vision_latency_ms()) && realism.vision_latency_ms() >= 0 &&
        realism.vision_latency_ms() <= 1000)) {
    check.fail({{"realism"}, {"vision_latency_ms"}}, number_text(realism.vision_latency_ms()) + " ms is not 0 … 1000");
  }
  if (!check.ok()) return failed();
  o.match.vision_noise_m = realism.vision_noise_m();
  o.match.vision_noise_rad = realism.vision_noise_rad();
  o.match.vision_latency_frames = static_cast<int>(std::lround(realism.vision_latency_ms() * 60.0 / 1000.0));

  // SSL vision output.
  const proto::SslVisionConfig& v = e.ssl().vision();
  const Path vision_at{{"ssl"}, {"vision"}};
  Result<ssl::OutputMode> vision_mode = output_mode(v.mode());
  if (!vision_mode) {
    check.fail(vision_at + Step{"mode"}, vision_mode.error().message);
    return failed();
  }
  o.vision.mode = vision_mode.value();
  Result<ssl::UdpAddress> vision_address = ssl::UdpAddress::parse(v.address());
  if (!vision_address) {
    check.fail(vision_at + Step{"address"}, vision_address.error().message);
    return failed();
  }
  o.vision.address = vision_address.value();
  o.vision.rate_hz = v.rate_hz();
  o.vision.cameras = static_cast<int>(std::min<std::uint32_t>(v.cameras(), 1000));
  o.vision.camera_overlap_m = v.camera_overlap_m();
  o.vision.multicast_interface = v.multicast_interface();
  o.vision.drop_probability = realism.vision_drop_probability();
  if (Status s = o.vision.check(); !s) {
    // The check's message starts with the field it is about.
    const std::string& m = s.error().message;
    const std::size_t colon = m.find(':');
    const std::string name = m.substr(0, colon);
    const std::string rest = colon == std::string::npos ? m : m.substr(colon + 2);
    check.fail(name == "vision_drop_probability" ? Path{{"realism"}, {name}} : vision_at + Step{name}, rest);
    return failed();
  }
  const proto::SslRefereeConfig& rc = e.ssl().referee();
  const Path referee_at{{"ssl"}, {"referee"}};
  Result<ssl::OutputMode> referee_mode = output_mode(rc.mode());
  if (!referee_mode) {
    check.fail(referee_at + Step{"mode"}, referee_mode.error().message);
    return failed();
  }
  Result<ssl::UdpAddress> referee_address = ssl::UdpAddress::parse(rc.address());
  if (!referee_address) {
    check.fail(referee_at + Step{"address"}, referee_address.error().message);
    return failed();
  }
  o.referee_output = {referee_mode.value(), referee_address.value(), rc.multicast_interface()};
  if (Status s = o.referee_output.check(); !s) {
    const std::string& m = s.error().message;
    const std::size_t colon = m.find(':');
    check.fail(referee_at + Step{m.substr(0, colon)}, colon == std::string::npos ? m : m.substr(colon + 2));
    return failed();
  }
  // An address from the configuration: a port to listen on (`listen`: port 0 allowed) or
  // a peer; unicast_only says why a multicast address is refused (null: it is not).
  const auto address = [&](const Path& at, const std::string& text, bool listen,
                           const char* unicast_only) -> std::optional<ssl::UdpAddress> {
    Result<ssl::UdpAddress> a = ssl::UdpAddress::parse(text, listen);
    if (!a || (unicast_only != nullptr && a.value().multicast())) {
      check.fail(at, a ? text + " is a multicast address; " + unicast_only : a.error().message);
      return std::nullopt;
    }
    return a.value();
  };
  for (const auto& [name, text, out] : {std::tuple{"blue_control", &e.ssl().blue_control(), &o.blue_external.listen},
                                        std::tuple{"yellow_control", &e.ssl().yellow_control(), &o.yellow_external.listen}}) {
    const std::optional<ssl::UdpAddress> a = address({{"ssl"}, {name}}, *text, true, "a robot control port is unicast");
    if (!a) return failed();
    *out = *a;
  }
  for (const auto& [name, text, out] : {std::tuple{"blue_controller", &e.ssl().blue_controller(), &o.blue_external.controller},
                                        std::tuple{"yellow_controller", &e.ssl().yellow_controller(), &o.yellow_external.controller}}) {
    out->reset();
    if (text->empty()) continue;
    *out = address({{"ssl"}, {name}}, *text, false, nullptr);
    if (!*out) return failed();
  }
  o.simulation_control = {};
  if (!e.ssl().simulation_control().empty()) {
    const std::optional<ssl::UdpAddress> a =
        address({{"ssl"}, {"simulation_control"}}, e.ssl().simulation_control(), true, "the control port is unicast");
    if (!a) return failed();
    o.simulation_control.enabled = true;
    o.simulation_control.listen = *a;
  }
  o.grsim = {};
  if (!e.ssl().grsim().empty()) {
    const std::optional<ssl::UdpAddress> a = address({{"ssl"}, {"grsim"}}, e.ssl().grsim(), true, "grSim's command port is unicast");
    if (!a) return failed();
    o.grsim.enabled = true;
    o.grsim.listen = *a;
  }
  if (!e.ssl().simulation_controller().empty()) {
    o.simulation_control.controller = address({{"ssl"}, {"simulation_controller"}}, e.ssl().simulation_controller(), false, nullptr);
    if (!o.simulation_control.controller) return failed();
  }
  o.synchronous = {};
  if (!e.ssl().synchronous().empty()) {
    const std::optional<ssl::UdpAddress> a =
        address({{"ssl"}, {"synchronous"}}, e.ssl().synchronous(), true, "the synchronous port is unicast");
    if (!a) return failed();
    o.synchronous.enabled = true;
    o.synchronous.listen = *a;
  }
  if (!e.ssl().synchronous_controller().empty()) {
    o.synchronous.controller = address({{"ssl"}, {"synchronous_controller"}}, e.ssl().synchronous_controller(), false, nullptr);
    if (!o.synchronous.controller) return failed();
  }
  o.synchronous.idle_limit_s = e.ssl().synchronous_idle_s();
  if (Status s = o.synchronous.check(); !s) {
    check.fail({{"ssl"}, {"synchronous_idle_s"}}, s.error().message);
    return failed();
  }
  if (o.vision.rate_hz * field::WorldSpec{}.step_s > 1.0 + 1e-9) {
    check.fail(vision_at + Step{"rate_hz"}, number_text(o.vision.rate_hz) + " Hz is faster than the physics");
    return failed();
  }

  // Faults.
  for (int k = 0; k < e.faults_size(); ++k) {
    Result<ScheduledFault> fault = parse_fault(e.faults(k), per_team);
    if (!fault) {
      check.fail({{"faults", k}}, fault.error().message);
      return failed();
    }
    if (Status s = check_fault_fits(fault.value(), o); !s) {
      check.fail({{"faults", k}}, s.error().message);
      return failed();
    }
    o.faults.push_back(e.faults(k));
  }

  // Clock.
  const proto::ClockConfig& clock = e.clock();
  if (clock.clock() != "lockstep" && clock.clock() != "realtime") {
    check.fail({{"clock"}, {"clock"}}, "'" + clock.clock() + "' is not lockstep or realtime");
    return failed();
  }
  o.clock.clock = clock.clock() == "lockstep" ? Clock::lockstep : Clock::realtime;
  Result<ControlPeriod> period = ControlPeriod::from_seconds(clock.control_period_ms() / 1000.0);
  if (!period) {
    check.fail({{"clock"}, {"control_period_ms"}}, number_text(clock.control_period_ms()) + " ms: " + period.error().message);
    return failed();
  }
  if (Result<int> steps = period.value().steps_of(field::WorldSpec{}.step_s); !steps) {
    check.fail({{"clock"}, {"control_period_ms"}}, number_text(clock.control_period_ms()) + " ms: " + steps.error().message);
    return failed();
  }
  o.control_period = period.value();
  o.clock.deadline_s = clock.deadline_ms() / 1000.0;
  o.clock.slow_answer_budget_s = clock.slow_answer_ms() / 1000.0;
  o.clock.retransmit_after_s = clock.retransmit_ms() / 1000.0;
  if (Status s = o.clock.check(); !s) {
    check.fail({{"clock"}}, s.error().message);
    return failed();
  }
  check.positive({{"clock"}, {"register_timeout_s"}}, clock.register_timeout_s());
  if (!check.ok()) return failed();
  o.register_timeout_s = clock.register_timeout_s();

  // Referee and monitor.
  const proto::RefereeConfig& r = e.referee();
  check.positive({{"referee"}, {"half_s"}}, r.half_s());
  check.positive({{"referee"}, {"kickoff_timeout_s"}}, r.kickoff_timeout_s());
  check.positive({{"referee"}, {"free_kick_timeout_s"}}, r.free_kick_timeout_s());
  check.positive({{"referee"}, {"no_progress_s"}}, r.no_progress_s());
  check.non_negative({{"referee"}, {"restart_pause_s"}}, r.restart_pause_s());
  const proto::MonitorConfig& m = e.monitor();
  check.positive({{"monitor"}, {"unresponsive_s"}}, m.unresponsive_s());
  check.positive({{"monitor"}, {"slip_hold_s"}}, m.slip_hold_s());
  check.positive({{"monitor"}, {"stuck_s"}}, m.stuck_s());
  check.positive({{"monitor"}, {"max_speed_mps"}}, m.max_speed_mps());
  check.positive({{"monitor"}, {"max_acceleration_mps2"}}, m.max_acceleration_mps2());
  if (!check.ok()) return failed();
  o.match.referee.half_s = r.half_s();
  o.match.referee.kickoff_timeout_s = r.kickoff_timeout_s();
  o.match.referee.free_kick_timeout_s = r.free_kick_timeout_s();
  o.match.referee.no_progress_s = r.no_progress_s();
  o.match.referee.restart_pause_s = r.restart_pause_s();
  if (r.source() != "builtin" && r.source() != "external") {
    check.fail({{"referee"}, {"source"}}, "'" + r.source() + "' is not builtin or external");
    return failed();
  }
  o.match.referee.external = r.source() == "external";
  if (o.match.referee.external && o.clock.waits_for_answers()) {
    check.fail({{"referee"}, {"source"}}, "external: a game controller keeps the wall clock's pace, so the match needs clock.clock realtime");
    return failed();
  }
  if (o.match.referee.external && o.referee_output.mode != ssl::OutputMode::off) {
    check.fail({{"ssl"}, {"referee"}, {"mode"}}, "the referee's messages are the outside game controller's: no referee output with referee.source external");
    return failed();
  }
  {
    const std::optional<ssl::UdpAddress> a = address({{"ssl"}, {"referee_input"}}, e.ssl().referee_input(), true, nullptr);
    if (!a) return failed();
    o.referee_input.listen = *a;
  }
  o.match.monitor.unresponsive_s = m.unresponsive_s();
  o.match.monitor.slip_hold_s = m.slip_hold_s();
  o.match.monitor.stuck_s = m.stuck_s();
  o.match.monitor.max_speed_mps = m.max_speed_mps();
  o.match.monitor.max_acceleration_mps2 = m.max_acceleration_mps2();

  o.view = {};
  if (!e.view().listen().empty()) {
    const std::optional<ssl::UdpAddress> a = address({{"view"}, {"listen"}}, e.view().listen(), true, "the live view is served on one address");
    if (!a) return failed();
    o.view.enabled = true;
    o.view.listen = *a;
  }
  o.view.frame_rate_hz = e.view().frame_rate_hz();
  o.view.start_paused = e.view().start_paused();
  if (Status s = o.view.check(); !s) {
    check.fail({{"view"}, {"frame_rate_hz"}}, s.error().message);
    return failed();
  }

  // Log and agents.
  o.log_path = e.log();
  if (e.agents() != "process" && e.agents() != "inproc") {
    check.fail({{"agents"}}, "'" + e.agents() + "' is not process or inproc");
    return failed();
  }
  o.inproc_agents = e.agents() == "inproc";
  if (e.inproc_threads() != 1 && e.inproc_threads() != 2) {
    check.fail({{"inproc_threads"}}, std::to_string(e.inproc_threads()) + " is not 1 or 2");
    return failed();
  }
  if (e.inproc_threads() == 2 && !o.inproc_agents) {
    check.fail({{"inproc_threads"}}, "2 threads are for in-process agents (agents is " + e.agents() + ")");
    return failed();
  }
  o.inproc_threads = static_cast<int>(e.inproc_threads());
  if (o.synchronous.enabled) {
    // The client steps the match: lockstep, one external team at most, no other outside input.
    if (!o.clock.waits_for_answers()) {
      check.fail({{"ssl"}, {"synchronous"}}, "the synchronous client steps the clock, so the match needs clock.clock lockstep");
      return failed();
    }
    if (o.match.blue == kExternalStrategy && o.match.yellow == kExternalStrategy) {
      check.fail({{"ssl"}, {"synchronous"}}, "a synchronous request commands one team: at most one of blue and yellow may be external");
      return failed();
    }
    if (o.view.enabled) {
      check.fail({{"view"}, {"listen"}}, "in synchronous mode the client steps the clock: the live view's pause and steps would race it");
      return failed();
    }
    if (o.simulation_control.enabled || o.grsim.enabled) {
      check.fail({{"ssl"}, {o.grsim.enabled ? "grsim" : "simulation_control"}},
                 "in synchronous mode every outside input comes with the client's requests (so that a match replays): "
                 "teleport through their simulator_command");
      return failed();
    }
  }
  for (const auto& [team, strategy] : {std::pair{"blue", &o.match.blue}, std::pair{"yellow", &o.match.yellow}}) {
    if (*strategy == kExternalStrategy && o.clock.waits_for_answers() && !o.synchronous.enabled) {
      check.fail({{team}, {"strategy"}}, std::string("external: outside software keeps the wall clock's pace, so the match needs "
                                                     "clock.clock realtime, or ssl.synchronous (the client steps the match)"));
      return failed();
    }
  }
  if (o.inproc_agents && !o.clock.waits_for_answers()) {
    check.fail({{"agents"}}, "inproc agents run in lockstep only (clock.clock is realtime)");
    return failed();
  }
  return o;
}

// ---- Options → configuration --------------------------------------------------------

proto::MatchConfig match_config_of(const MatchRunOptions& o) {
  proto::MatchConfig c;
  c.set_robots_per_team(static_cast<std::uint32_t>(std::max(0, o.match.robots_per_team)));
  c.set_seed(o.match.seed);
  c.mutable_field()->set_division(o.division_a ? "a" : "b");
  if (o.custom_field) {
    const field::FieldSpec& f = *o.custom_field;
    proto::FieldDimensions& d = *c.mutable_field()->mutable_custom();
    d.set_length_m(f.length_m);
    d.set_width_m(f.width_m);
    d.set_boundary_width_m(f.boundary_width_m);
    d.set_goal_width_m(f.goal_width_m);
    d.set_goal_depth_m(f.goal_depth_m);
    d.set_defense_area_depth_m(f.defense_area_depth_m);
    d.set_defense_area_width_m(f.defense_area_width_m);
    d.set_centre_circle_radius_m(f.centre_circle_radius_m);
  }
  proto::PhysicsConfig& physics = *c.mutable_physics();
  // The floor's grip is the same for every robot: the first robot's (or the default's).
  const field::RobotSpec first = match_robot(o, TeamColor::blue, 0);
  physics.set_floor_friction(first.drive_friction);
  physics.set_roller_friction(first.roller_friction);
  physics.set_motor_timeout_ms(o.motor_timeout_s * 1000.0);
  proto::BallConfig& ball = *physics.mutable_ball();
  ball.set_radius_m(o.ball.radius_m);
  ball.set_mass_kg(o.ball.mass_kg);
  ball.set_sliding_deceleration_mps2(o.ball.sliding_deceleration_mps2);
  ball.set_rolling_deceleration_mps2(o.ball.rolling_deceleration_mps2);
  ball.set_wall_restitution(o.ball.wall_restitution);
  ball.set_robot_restitution(o.ball.robot_restitution);
  for (const field::FloorPatch& patch : o.floor_patches) {
    proto::FloorPatch& p = *physics.add_floor_patches();
    p.set_min_x_m(patch.min_field.x);
    p.set_min_y_m(patch.min_field.y);
    p.set_max_x_m(patch.max_field.x);
    p.set_max_y_m(patch.max_field.y);
    p.set_friction_scale(patch.friction_scale);
  }
  for (const auto& [team, out, strategy] : {std::tuple{TeamColor::blue, c.mutable_blue(), &o.match.blue},
                                            std::tuple{TeamColor::yellow, c.mutable_yellow(), &o.match.yellow}}) {
    out->set_strategy(*strategy);
    const proto::RobotConfig robot0 = robot_config_of(match_robot(o, team, 0));
    *out->mutable_robot() = robot0;
    // Robots that differ from robot 0 are listed whole (every robot up to the last one
    // that differs, so that numbers stay numbers).
    int last_different = -1;
    std::vector<proto::RobotConfig> robots;
    for (int n = 0; n < o.match.robots_per_team; ++n) {
      robots.push_back(robot_config_of(match_robot(o, team, n)));
      if (robots.back().SerializeAsString() != robot0.SerializeAsString()) last_different = n;
    }
    for (int n = 0; n <= last_different; ++n) {
      // Listed robots hold only what differs from the team's robot.
      proto::RobotConfig& listed = *out->add_robots();
      if (robots[static_cast<std::size_t>(n)].SerializeAsString() != robot0.SerializeAsString()) {
        listed = robots[static_cast<std::size_t>(n)];
      }
    }
  }
  proto::RealismConfig& realism = *c.mutable_realism();
  realism.set_vision_noise_m(o.match.vision_noise_m);
  realism.set_vision_noise_rad(o.match.vision_noise_rad);
  realism.set_vision_latency_ms(o.match.vision_latency_frames * 1000.0 / 60.0);
  realism.set_vision_drop_probability(o.vision.drop_probability);
  proto::SslVisionConfig& vision = *c.mutable_ssl()->mutable_vision();
  vision.set_mode(ssl::to_string(o.vision.mode));
  vision.set_address(o.vision.address.text());
  vision.set_rate_hz(o.vision.rate_hz);
  vision.set_cameras(static_cast<std::uint32_t>(std::max(0, o.vision.cameras)));
  vision.set_camera_overlap_m(o.vision.camera_overlap_m);
  vision.set_multicast_interface(o.vision.multicast_interface);
  c.mutable_ssl()->set_blue_control(o.blue_external.listen.text());
  c.mutable_ssl()->set_yellow_control(o.yellow_external.listen.text());
  c.mutable_ssl()->set_blue_controller(o.blue_external.controller ? o.blue_external.controller->text() : "");
  c.mutable_ssl()->set_yellow_controller(o.yellow_external.controller ? o.yellow_external.controller->text() : "");
  c.mutable_ssl()->set_simulation_control(o.simulation_control.enabled ? o.simulation_control.listen.text() : "");
  c.mutable_ssl()->set_grsim(o.grsim.enabled ? o.grsim.listen.text() : "");
  c.mutable_ssl()->set_simulation_controller(o.simulation_control.controller ? o.simulation_control.controller->text() : "");
  c.mutable_ssl()->set_synchronous(o.synchronous.enabled ? o.synchronous.listen.text() : "");
  c.mutable_ssl()->set_synchronous_controller(o.synchronous.controller ? o.synchronous.controller->text() : "");
  c.mutable_ssl()->set_synchronous_idle_s(o.synchronous.idle_limit_s);
  c.mutable_view()->set_listen(o.view.enabled ? o.view.listen.text() : "");
  c.mutable_view()->set_frame_rate_hz(o.view.frame_rate_hz);
  c.mutable_view()->set_start_paused(o.view.start_paused);
  proto::SslRefereeConfig& referee_out = *c.mutable_ssl()->mutable_referee();
  referee_out.set_mode(ssl::to_string(o.referee_output.mode));
  referee_out.set_address(o.referee_output.address.text());
  referee_out.set_multicast_interface(o.referee_output.multicast_interface);
  for (const std::string& fault : o.faults) c.add_faults(fault);
  proto::ClockConfig& clock = *c.mutable_clock();
  clock.set_clock(to_string(o.clock.clock));
  clock.set_control_period_ms(o.control_period.seconds() * 1000.0);
  clock.set_deadline_ms(o.clock.deadline_s * 1000.0);
  clock.set_slow_answer_ms(o.clock.slow_answer_budget_s * 1000.0);
  clock.set_retransmit_ms(o.clock.retransmit_after_s * 1000.0);
  clock.set_register_timeout_s(o.register_timeout_s);
  proto::RefereeConfig& r = *c.mutable_referee();
  r.set_half_s(o.match.referee.half_s);
  r.set_kickoff_timeout_s(o.match.referee.kickoff_timeout_s);
  r.set_free_kick_timeout_s(o.match.referee.free_kick_timeout_s);
  r.set_no_progress_s(o.match.referee.no_progress_s);
  r.set_restart_pause_s(o.match.referee.restart_pause_s);
  r.set_source(o.match.referee.external ? "external" : "builtin");
  c.mutable_ssl()->set_referee_input(o.referee_input.listen.text());
  proto::MonitorConfig& m = *c.mutable_monitor();
  m.set_unresponsive_s(o.match.monitor.unresponsive_s);
  m.set_slip_hold_s(o.match.monitor.slip_hold_s);
  m.set_stuck_s(o.match.monitor.stuck_s);
  m.set_max_speed_mps(o.match.monitor.max_speed_mps);
  m.set_max_acceleration_mps2(o.match.monitor.max_acceleration_mps2);
  if (!o.log_path.empty()) c.set_log(o.log_path);
  c.set_agents(o.inproc_agents ? "inproc" : "process");
  c.set_inproc_threads(static_cast<std::uint32_t>(o.inproc_threads));
  return c;
}

std::string to_text(const proto::MatchConfig& config) {
  std::string text;
  TextFormat::Printer printer;
  printer.SetUseShortRepeatedPrimitives(true);
  (void)printer.PrintToString(config, &text);
  return text;
}

}  // namespace omni::server
