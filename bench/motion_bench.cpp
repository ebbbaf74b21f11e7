// The motion benchmark (issue #13): how the firmware's motion looks to a team, measured on
// the Box2D world with the real firmware (in-process agents) through the server's tick
// loop, for 3-, 4- and 5-wheel robots:
//   - step responses from rest in frame R (x right, y forward): vx 1 m/s, vy 1 m/s,
//     ω 3 rad/s, and vy 1 m/s with ω 3 rad/s held in R — rise time (10 → 90 %), overshoot
//     and 2 % settling time, from the world's ground truth;
//   - drift off the line while crossing 2.7 m at 1 m/s and turning at 3 and 6 rad/s, the
//     field velocity re-sent in R every vision frame as a team does;
//   - braking from 2 m/s (mean deceleration from 90 % to 10 % of the speed);
//   - the 1 m square at 1 m/s on the carpet (μ 0.8) and with the whole field at μ 0.4 and
//     0.2, the firmware told only the carpet's μ: worst corner;
//   - slip isolation: the square with one wheel lifted from 0.3 s (each wheel in turn):
//     the ticks whose status names a slipping wheel, the share of them naming the lifted
//     one, the largest real slip of any wheel, and the worst corner — over all the wheels
//     and for each (marked when the robot cannot stand on the others and tips onto two).
//
//   build/release/bin/motion_bench [--json FILE] [--control-period-ms 1]
//
// Deterministic: the same build prints the same figures.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "tools/cli_checks.hpp"
#include <nlohmann/json.hpp>

#include "field/world.hpp"
#include "kinematics/static_loads.hpp"
#include "kinematics/wheel_layout.hpp"
#include "server/harness/rig.hpp"
#include "server/runtime/scenario.hpp"
#include "server/runtime/tick_loop.hpp"

namespace {

using namespace omni;

using Layout = server::NamedRobot;
std::vector<Layout> layouts() { return server::benchmark_robots(); }

// The firmware's control period for every run (--control-period-ms).
ControlPeriod g_control_period = ControlPeriod::one_millisecond();

server::AgentRig rig_with(const field::RobotSpec& spec, const field::Pose& start) {
  const server::RigRobot robots[] = {{spec, start, {}}};
  server::RigOptions options;
  options.control_period = g_control_period;
  return server::make_agent_rig(robots, options).value();
}

server::TickLoopConfig loop_config() {
  server::TickLoopConfig config;
  config.control_period = g_control_period;
  return config;
}

// Rest for 0.5 s, then `step` for ever.
class Step final : public server::Scenario {
 public:
  explicit Step(server::HighLevelCommand step) : step_(step) {}
  void command(const field::World& world, const server::ScenarioContext&, server::Requests&,
               std::span<server::HighLevelCommand> commands) override {
    commands[0] = world.time_s() < kStartS ? server::HighLevelCommand{} : step_;
  }
  bool finished() const override { return false; }
  static constexpr double kStartS = 0.5;

 private:
  server::HighLevelCommand step_;
};

struct StepFigures {
  double rise_s = NAN;       ///< 10 % → 90 % of the commanded value
  double overshoot_pct = 0;  ///< above the commanded value, in % of it
  double settling_s = NAN;   ///< from the step until the error stays within 2 %
  double final_error_pct = 0;
};

// The step response of one quantity. `measure` gives the response along the command
// (normalised: 1 = as commanded) and `error` the whole error as a share of the command
// (for vy with ω: the velocity vector's and the turn rate's, whichever is larger).
template <typename Measure, typename Error>
StepFigures step_response(const field::RobotSpec& spec, const field::Pose& start, server::HighLevelCommand command,
                          Measure measure, Error error) {
  server::AgentRig rig = rig_with(spec, start);
  Step scenario(command);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, loop_config()).value();
  const double window_s = 2.5;
  double at_10 = NAN, at_90 = NAN, peak = 0.0, last_outside = Step::kStartS;
  while (rig.world.time_s() < Step::kStartS + window_s) {
    loop.tick();
    const double t = rig.world.time_s();
    if (t < Step::kStartS) continue;
    const field::RobotState& s = rig.world.robot(0);
    const double along = measure(s);
    peak = std::max(peak, along);
    if (std::isnan(at_10) && along >= 0.1) at_10 = t;
    if (std::isnan(at_90) && along >= 0.9) at_90 = t;
    if (error(s) > 0.02) last_outside = t;
  }
  StepFigures f;
  f.rise_s = at_90 - at_10;
  f.overshoot_pct = std::max(0.0, peak - 1.0) * 100.0;
  f.final_error_pct = error(rig.world.robot(0)) * 100.0;
  const double end = Step::kStartS + window_s;
  f.settling_s = last_outside < end - 0.2 ? last_outside - Step::kStartS : NAN;  // NaN: not settled in the window
  return f;
}

// The field velocity (1, 0) m/s re-sent in R at every vision frame while turning at ω.
class StraightWhileTurning final : public server::Scenario {
 public:
  explicit StraightWhileTurning(double omega) : omega_(omega) {}
  void command(const field::World& world, const server::ScenarioContext&, server::Requests&,
               std::span<server::HighLevelCommand> commands) override {
    commands[0] = world.time_s() < 0.5 ? server::HighLevelCommand{}
                                       : server::to_robot_frame(1.0, 0.0, omega_, world.robot(0).pose_field.orientation_rad);
  }
  bool finished() const override { return false; }

 private:
  double omega_;
};

double drift_while_turning(const field::RobotSpec& spec, double omega) {
  server::AgentRig rig = rig_with(spec, {-3.0, 0.0, 0.0});
  StraightWhileTurning scenario(omega);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, loop_config()).value();
  const field::Pose start = rig.world.robot(0).pose_field;
  double lateral = 0.0;
  while (rig.world.time_s() < 8.0) {
    loop.tick();
    const field::Pose& p = rig.world.robot(0).pose_field;
    lateral = std::max(lateral, std::abs(p.y_m - start.y_m));
    if (p.x_m - start.x_m >= 2.7) return lateral;
  }
  return NAN;  // never covered the distance
}


double braking_deceleration(const field::RobotSpec& spec) {
  server::AgentRig rig = rig_with(spec, {-3.5, 1.0, 0.0});
  server::DriveThenStop scenario(2.0, 2.0);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, scenario, loop_config()).value();
  loop.run(2.0);
  const auto speed = [&] { return std::hypot(rig.world.robot(0).velocity_field.x, rig.world.robot(0).velocity_field.y); };
  const double start_speed = speed();
  double at_90 = NAN, at_10 = NAN;
  while (rig.world.time_s() < 4.0 && std::isnan(at_10)) {
    loop.tick();
    if (std::isnan(at_90) && speed() < 0.9 * start_speed) at_90 = rig.world.time_s();
    if (std::isnan(at_10) && speed() < 0.1 * start_speed) at_10 = rig.world.time_s();
  }
  return 0.8 * start_speed / (at_10 - at_90);
}

double square_error(const field::RobotSpec& spec, double floor_scale) {
  server::AgentRig rig = rig_with(spec, {0.0, 0.0, 0.0});
  if (floor_scale < 1.0) (void)rig.world.add_floor_patch({{-10.0, -10.0}, {10.0, 10.0}, floor_scale});
  auto square = server::WaypointScenario::square(rig.world);
  server::TickLoop loop = server::TickLoop::create(rig.world, rig.link, *square, loop_config()).value();
  loop.run(40.0);
  if (!square->finished()) return NAN;
  double worst = 0.0;
  for (const auto& arrival : square->arrivals()) worst = std::max(worst, arrival.position_error_m);
  return worst;
}

struct Isolation {
  int report_ticks = 0;   ///< ticks whose status names a slipping wheel
  int right_ticks = 0;    ///< … naming the lifted one
  double worst_slip_mps = 0.0;  ///< largest contact slip of any wheel on the floor
  double worst_corner_m = 0.0;
  void add(const Isolation& o) {
    report_ticks += o.report_ticks;
    right_ticks += o.right_ticks;
    worst_slip_mps = std::max(worst_slip_mps, o.worst_slip_mps);
    worst_corner_m = std::isnan(o.worst_corner_m) ? NAN : std::max(worst_corner_m, o.worst_corner_m);
  }
};

struct LiftedWheels {
  std::vector<Isolation> per_wheel;
  std::vector<bool> stands;  ///< per wheel: stands_without
};

// The square with each wheel lifted in turn (from 0.3 s).
LiftedWheels lifted_wheel_isolation(const field::RobotSpec& spec) {
  LiftedWheels result;
  for (int lifted = 0; lifted < spec.layout.wheel_count(); ++lifted) {
    const server::LiftedWheelSquare run = server::lifted_wheel_square(spec, lifted, g_control_period).value();
    Isolation one;
    one.report_ticks = run.report_ticks;
    one.right_ticks = run.right_ticks;
    one.worst_slip_mps = run.worst_other_slip_mps;
    one.worst_corner_m = run.finished ? run.worst_corner_m : NAN;
    result.per_wheel.push_back(one);
    result.stands.push_back(kinematics::stands_without(spec.layout, lifted));
  }
  return result;
}

nlohmann::json isolation_json(const Isolation& isolation) {
  return {{"report_ticks", isolation.report_ticks},
          {"right_share", isolation.report_ticks > 0 ? nlohmann::json(static_cast<double>(isolation.right_ticks) / isolation.report_ticks)
                                                     : nlohmann::json()},
          {"worst_slip_mps", isolation.worst_slip_mps},
          {"worst_corner_m", std::isnan(isolation.worst_corner_m) ? nlohmann::json() : nlohmann::json(isolation.worst_corner_m)}};
}

void print_isolation(const std::string& label, const nlohmann::json& l) {
  std::printf("%-40s %8d ticks %8s %9.2f m/s %10s\n", label.c_str(), l["report_ticks"].get<int>(),
              l["right_share"].is_number() ? (std::to_string(static_cast<int>(std::lround(l["right_share"].get<double>() * 100))) + " %").c_str() : "-",
              l["worst_slip_mps"].get<double>(),
              l["worst_corner_m"].is_number() ? (std::to_string(static_cast<int>(std::lround(l["worst_corner_m"].get<double>() * 1000))) + " mm").c_str() : "-");
}

std::string ms(double s) { return std::isnan(s) ? "-" : std::to_string(static_cast<int>(std::lround(s * 1000))); }

}  // namespace

int main(int argc, char** argv) {
  omni::cli::App app{"Motion benchmark: step responses, drift while turning, braking and the square on three floors (issue #13)"};
  std::string json_path;
  app.add_option("--json", json_path, "also write the figures as JSON to this file");
  int period_ms = 1;
  app.add_option("--control-period-ms", period_ms, "the firmware's control period")->check(omni::cli::range(1, 20));
  if (int code = 0; !app.parse(argc, argv, "motion_bench", &code)) return code;
  g_control_period = ControlPeriod::from_seconds(1e-3 * period_ms).value();

  nlohmann::json out = nlohmann::json::array();
  std::printf("%-9s %-12s %8s %10s %12s %10s\n", "layout", "step", "rise ms", "overshoot", "settling ms", "final err");
  for (const Layout& layout : layouts()) {
    nlohmann::json entry{{"layout", layout.name}};
    struct Case {
      const char* name;
      field::Pose start;
      server::HighLevelCommand command;
    };
    const Case cases[] = {
        // At heading 0, R's y (forward) is the field's +x and R's x (right) its −y.
        {"vx 1 m/s", {0.0, 1.5, 0.0}, {1.0, 0.0, 0.0, 0.0, false}},
        {"vy 1 m/s", {-3.5, 0.0, 0.0}, {0.0, 1.0, 0.0, 0.0, false}},
        {"w 3 rad/s", {0.0, 0.0, 0.0}, {0.0, 0.0, 3.0, 0.0, false}},
        {"vy 1 + w 3", {0.0, 0.0, 0.0}, {0.0, 1.0, 3.0, 0.0, false}},
    };
    for (const Case& c : cases) {
      const server::HighLevelCommand cmd = c.command;
      const double speed = std::hypot(cmd.vx_mps, cmd.vy_mps);
      auto measure = [cmd, speed](const field::RobotState& s) {
        if (speed > 0) return (s.velocity_robot.x * cmd.vx_mps + s.velocity_robot.y * cmd.vy_mps) / (speed * speed);
        return s.omega_radps / cmd.omega_radps;
      };
      auto error = [cmd, speed](const field::RobotState& s) {
        double e = 0.0;
        if (speed > 0) e = std::hypot(s.velocity_robot.x - cmd.vx_mps, s.velocity_robot.y - cmd.vy_mps) / speed;
        if (cmd.omega_radps != 0.0) e = std::max(e, std::abs(s.omega_radps - cmd.omega_radps) / std::abs(cmd.omega_radps));
        return e;
      };
      const StepFigures f = step_response(layout.spec, c.start, cmd, measure, error);
      std::printf("%-9s %-12s %8s %9.1f%% %12s %9.1f%%\n", layout.name, c.name, ms(f.rise_s).c_str(), f.overshoot_pct,
                  ms(f.settling_s).c_str(), f.final_error_pct);
      entry["steps"][c.name] = {{"rise_s", f.rise_s}, {"overshoot_pct", f.overshoot_pct},
                                {"settling_s", std::isnan(f.settling_s) ? nlohmann::json() : nlohmann::json(f.settling_s)},
                                {"final_error_pct", f.final_error_pct}};
    }
    entry["drift_3_radps_m"] = drift_while_turning(layout.spec, 3.0);
    entry["drift_6_radps_m"] = drift_while_turning(layout.spec, 6.0);
    entry["braking_mps2"] = braking_deceleration(layout.spec);
    for (double scale : {1.0, 0.5, 0.25}) {
      char key[32];
      std::snprintf(key, sizeof key, "square_mu_%.1f_m", layout.spec.drive_friction * scale);
      entry[key] = square_error(layout.spec, scale);
    }
    const LiftedWheels lifted = lifted_wheel_isolation(layout.spec);
    Isolation all, standing;
    nlohmann::json wheels = nlohmann::json::array();
    for (std::size_t w = 0; w < lifted.per_wheel.size(); ++w) {
      all.add(lifted.per_wheel[w]);
      if (lifted.stands[w]) standing.add(lifted.per_wheel[w]);
      nlohmann::json one = isolation_json(lifted.per_wheel[w]);
      one["stands_on_the_others"] = static_cast<bool>(lifted.stands[w]);
      wheels.push_back(one);
    }
    entry["lifted_wheel"] = isolation_json(all);
    const bool any_stands = std::find(lifted.stands.begin(), lifted.stands.end(), true) != lifted.stands.end();
    entry["lifted_wheel_it_stands_without"] = any_stands ? isolation_json(standing) : nlohmann::json();
    entry["lifted_wheel_each"] = wheels;
    out.push_back(entry);
  }
  std::printf("\n%-9s %12s %12s %10s %13s %13s %13s\n", "layout", "drift ω=3", "drift ω=6", "braking", "square μ0.8",
              "square μ0.4", "square μ0.2");
  for (const nlohmann::json& e : out) {
    auto mm = [&](const char* key) {
      const nlohmann::json& v = e[key];
      return v.is_number() ? std::to_string(static_cast<int>(std::lround(v.get<double>() * 1000))) + " mm" : std::string("-");
    };
    std::printf("%-9s %12s %12s %6.2f m/s² %13s %13s %13s\n", e["layout"].get<std::string>().c_str(), mm("drift_3_radps_m").c_str(),
                mm("drift_6_radps_m").c_str(), e["braking_mps2"].get<double>(), mm("square_mu_0.8_m").c_str(),
                mm("square_mu_0.4_m").c_str(), mm("square_mu_0.2_m").c_str());
  }
  std::printf("\nlifted wheel (each wheel in turn, the square): slip reports, naming the lifted wheel, largest slip of the others, worst corner\n");
  for (const nlohmann::json& e : out) print_isolation(e["layout"].get<std::string>(), e["lifted_wheel"]);
  for (const nlohmann::json& e : out) {
    if (!e["lifted_wheel_it_stands_without"].is_null()) {
      print_isolation(e["layout"].get<std::string>() + ", the wheels it stands without", e["lifted_wheel_it_stands_without"]);
    }
  }
  std::printf("\nthe same, each wheel (\"tips\": the centre of mass is outside the other contacts, the robot stands on two wheels)\n");
  for (const nlohmann::json& e : out) {
    const nlohmann::json& each = e["lifted_wheel_each"];
    for (std::size_t w = 0; w < each.size(); ++w) {
      print_isolation(e["layout"].get<std::string>() + ", wheel " + std::to_string(w + 1) +
                          (each[w]["stands_on_the_others"].get<bool>() ? "" : " (tips)"),
                      each[w]);
    }
  }
  if (!json_path.empty()) {
    std::ofstream file(json_path);
    file << out.dump(2) << "\n";
    if (!file) {
      std::fprintf(stderr, "motion_bench: cannot write %s\n", json_path.c_str());
      return 1;
    }
  }
  return 0;
}
