// The fault campaign (issue #13): seeded random faults on 3-, 4- and 5-wheel robots in
// every kind of motion, each run with the real firmware (in-process agents) driving the
// Box2D world through the server's tick loop. For each fault kind and layout it prints
// how long the firmware took to report the faulted wheel as it should (p50 / p99 / max
// after the fault took effect), how many it missed within the window, and how many runs
// blamed the wrong wheel or the wrong part; then the false alarms over healthy runs
// (hard accelerations, collisions, pushes, a lifted wheel, a slippery floor).
//
//   build/release/bin/fault_campaign [--fault-runs 360] [--healthy-runs 540] [--seed 1] [--json FILE]
//                                    [--control-period-ms 1] [--show-misses] [--only-run N]
//
// A locked motor or a failed encoder is timed from when it shows (its wheel would turn, or
// turns, at kShowsAt_radps); one that never shows within kShowsWithinS is "unseen".
//
// What is expected of each kind: an open or locked motor is reported failed; a dead or
// stuck encoder is reported as an encoder fault; a weak motor (40 % torque) and a lifted
// wheel still drive, so reporting either as failed is a false alarm.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "tools/cli_checks.hpp"
#include <nlohmann/json.hpp>

#include "field/world.hpp"
#include "kinematics/wheel_layout.hpp"
#include "server/harness/rig.hpp"
#include "server/runtime/scenario.hpp"
#include "server/runtime/tick_loop.hpp"

namespace {

using namespace omni;

constexpr double kDetectionWindowS = 0.5;
// A locked motor or a failed encoder is not wrong while its wheel would stand anyway (a
// robot that stands, or moves along the wheel's axle, where the rollers take the motion):
// no sensor can tell. Its clock starts when the wheel would turn at this speed (the
// encoder disagreement the firmware needs is 1.5 rad/s); a run where that does not happen
// within kShowsWithinS of the fault counts as "unseen", neither found nor missed.
constexpr double kShowsAt_radps = 2.0;
constexpr double kShowsWithinS = 2.0;

using Layout = server::NamedRobot;
std::vector<Layout> layouts() { return server::benchmark_robots(); }

enum class Motion { standing, cruising, turning, braking, square };
const char* name(Motion m) {
  switch (m) {
    case Motion::standing: return "standing";
    case Motion::cruising: return "cruising";
    case Motion::turning: return "turning";
    case Motion::braking: return "braking";
    case Motion::square: return "square";
  }
  return "?";
}

// A command in frame R as a function of sim time, for robot 0; any other robot holds
// still unless `pusher` is set, in which case robot 1 drives into robot 0.
class TimedScenario final : public server::Scenario {
 public:
  using Script = server::HighLevelCommand (*)(double t, const std::array<double, 4>& p);
  TimedScenario(Script script, std::array<double, 4> parameters, bool pusher = false)
      : script_(script), parameters_(parameters), pusher_(pusher) {}
  void command(const field::World& world, const server::ScenarioContext& context, server::Requests& requests,
               std::span<server::HighLevelCommand> commands) override {
    server::take_out_given_up(context, requests, commands);
    for (auto& c : commands) c = {};
    commands[0] = script_(world.time_s(), parameters_);
    if (pusher_ && commands.size() > 1) {
      // Robot 1 starts 0.5 m to robot 0's −x and drives at it along +x (field), then keeps pushing.
      const field::RobotState& r1 = world.robot(1);
      commands[1] = server::to_robot_frame(world.time_s() > 0.3 ? 1.5 : 0.0, 0.0, 0.0, r1.pose_field.orientation_rad);
    }
  }
  bool finished() const override { return false; }

 private:
  Script script_;
  std::array<double, 4> parameters_;
  bool pusher_;
};

server::HighLevelCommand stand(double, const std::array<double, 4>&) { return {}; }
// Stands until p[3], then pulls away along (p[0], p[1]).
server::HighLevelCommand stand_then_go(double t, const std::array<double, 4>& p) {
  return t < p[3] ? server::HighLevelCommand{} : server::HighLevelCommand{p[0], p[1], 0.0, 0.0, false};
}
server::HighLevelCommand cruise(double t, const std::array<double, 4>& p) {
  return {t > 0.1 ? p[0] : 0.0, t > 0.1 ? p[1] : 0.0, 0.0, 0.0, false};
}
server::HighLevelCommand turn(double t, const std::array<double, 4>& p) { return {0.0, 0.0, t > 0.1 ? p[2] : 0.0, 0.0, false}; }
server::HighLevelCommand brake(double t, const std::array<double, 4>& p) {
  return t < p[3] ? server::HighLevelCommand{p[0], p[1], 0.0, 0.0, false} : server::HighLevelCommand{};
}
// Hard accelerations: a new random-looking step every 0.25 s, from a fixed per-run phase.
server::HighLevelCommand steps(double t, const std::array<double, 4>& p) {
  const int k = static_cast<int>(t / 0.25);
  const double a = std::sin(12.9898 * (k + p[3]) + 78.233) * 43758.5453;
  const double u = a - std::floor(a);
  const double b = std::sin(4.1414 * (k + p[3]) + 1.618) * 24634.6345;
  const double v = b - std::floor(b);
  const double speed = 1.8 * u;
  const double direction = 2 * std::numbers::pi * v;
  // Alternate between pulling away and stopping, and spin on every third step.
  if (k % 2 == 1) return {};
  return {speed * std::cos(direction), speed * std::sin(direction), k % 3 == 0 ? (v - 0.5) * 10.0 : 0.0, 0.0, false};
}

struct RunResult {
  bool ok = false;
  double detected_after_s = -1;  ///< the faulted wheel reported as expected
  bool wrong_wheel = false;      ///< a wheel without a fault reported failed or encoder-failed
  bool wrong_part = false;       ///< the faulted wheel reported as the other part
  bool false_failure = false;    ///< (weak, lifted, healthy) some wheel reported failed
  bool unseen = false;           ///< the fault never showed (kShowsAt_radps) within kShowsWithinS
  double shown_s = -1;           ///< when the detection clock started
};

enum class Kind { open, locked, weak, encoder_dead, encoder_stuck, lifted, none };
const char* name(Kind k) {
  switch (k) {
    case Kind::open: return "open motor";
    case Kind::locked: return "locked motor";
    case Kind::weak: return "weak motor";
    case Kind::encoder_dead: return "dead encoder";
    case Kind::encoder_stuck: return "stuck encoder";
    case Kind::lifted: return "lifted wheel";
    case Kind::none: return "none";
  }
  return "?";
}
field::FaultKind field_kind(Kind k) {
  switch (k) {
    case Kind::open: return field::FaultKind::motor_open;
    case Kind::locked: return field::FaultKind::motor_locked;
    case Kind::weak: return field::FaultKind::motor_weak;
    case Kind::encoder_dead: return field::FaultKind::encoder_dead;
    case Kind::encoder_stuck: return field::FaultKind::encoder_stuck;
    case Kind::lifted:
    case Kind::none: return field::FaultKind::wheel_lifted;
  }
  return field::FaultKind::clear;
}
proto::WheelHealth expected_health(Kind k) {
  switch (k) {
    case Kind::open:
    case Kind::locked: return proto::WHEEL_HEALTH_FAILED;
    case Kind::encoder_dead:
    case Kind::encoder_stuck: return proto::WHEEL_HEALTH_ENCODER_FAILED;
    default: return proto::WHEEL_HEALTH_OK;
  }
}

bool shows_only_in_motion(Kind k) {
  return k == Kind::locked || k == Kind::encoder_dead || k == Kind::encoder_stuck;
}

struct RunSpec {
  field::RobotSpec robot;
  field::Pose start{0.0, 0.0, 0.0};
  std::unique_ptr<server::Scenario> scenario;
  bool pusher = false;
  std::vector<field::FloorPatch> patches;
  Kind kind = Kind::none;
  int wheel = 0;
  double fault_s = 0.0;
  double observable_s = 0.0;  ///< detection time counts from here (≥ fault_s)
  double end_s = 1.5;
  std::uint64_t seed = 1;
};

// The firmware's control period for every run (--control-period-ms).
ControlPeriod g_control_period = ControlPeriod::one_millisecond();

RunResult run(RunSpec spec) {
  RunResult result;
  std::vector<server::RigRobot> robots{{spec.robot, spec.start, {}}};
  if (spec.pusher) robots.push_back({field::RobotSpec{}, {spec.start.x_m - 0.5, spec.start.y_m, 0.0}, {}});
  server::RigOptions options;
  options.seed = spec.seed;
  options.control_period = g_control_period;
  Result<server::AgentRig> rig = server::make_agent_rig(robots, options);
  if (!rig) {
    std::fprintf(stderr, "fault_campaign: %s\n", rig.error().message.c_str());
    return result;
  }
  field::World& world = rig.value().world;
  for (const field::FloorPatch& patch : spec.patches) (void)world.add_floor_patch(patch);
  if (spec.kind != Kind::none) {
    field::Fault fault{field_kind(spec.kind), 0, spec.wheel, spec.kind == Kind::weak ? 0.4 : 1.0};
    if (!world.schedule_fault(spec.fault_s, fault).ok()) return result;
  }
  server::TickLoopConfig loop_config;
  loop_config.control_period = g_control_period;
  Result<server::TickLoop> created = server::TickLoop::create(world, rig.value().link, *spec.scenario, loop_config);
  if (!created) return result;
  server::TickLoop& loop = created.value();
  const proto::WheelHealth wanted = expected_health(spec.kind);
  const bool faulted = spec.kind != Kind::none;
  // The faulted wheel's geometry, for the speed it would turn at (locked) or turns at.
  const kinematics::WheelLayout& layout = spec.robot.layout;
  const double theta = faulted ? layout.axis_angles_rad[static_cast<std::size_t>(spec.wheel)] : 0.0;
  const bool waits_to_show = shows_only_in_motion(spec.kind);
  double shown_s = waits_to_show ? -1.0 : spec.observable_s;
  double end_s = waits_to_show ? spec.observable_s + kShowsWithinS : spec.end_s;
  while (world.time_s() < end_s) {
    loop.tick();
    if (shown_s < 0 && world.time_s() >= spec.observable_s) {
      const field::RobotState& truth = world.robot(0);
      const double speed =
          spec.kind == Kind::locked
              ? (-std::sin(theta) * truth.velocity_robot.x + std::cos(theta) * truth.velocity_robot.y +
                 truth.omega_radps * layout.contact_radius_m) / layout.wheel_radius_m
              : truth.wheels[static_cast<std::size_t>(spec.wheel)].speed_radps;
      if (std::abs(speed) >= kShowsAt_radps) {
        shown_s = world.time_s();
        end_s = shown_s + kDetectionWindowS;
      }
    }
    const proto::AgentStatus& status = loop.outputs()[0].status();
    const bool due = faulted && world.time_s() >= spec.fault_s;
    for (int w = 0; w < status.wheel_health_size(); ++w) {
      const proto::WheelHealth h = status.wheel_health(w);
      const bool bad = h == proto::WHEEL_HEALTH_FAILED || h == proto::WHEEL_HEALTH_ENCODER_FAILED;
      if (!bad) continue;
      if (wanted == proto::WHEEL_HEALTH_OK) {
        if (std::getenv("FAULT_CAMPAIGN_DEBUG") && !result.false_failure && !result.wrong_wheel) {
          std::fprintf(stderr, "false report: %s wheel %d at %.3f s (%d wheels, fault %s on %d)\n",
                       h == proto::WHEEL_HEALTH_FAILED ? "failed" : "encoder", w + 1, world.time_s(),
                       status.wheel_health_size(), name(spec.kind), spec.wheel + 1);
        }
        if (h == proto::WHEEL_HEALTH_FAILED) result.false_failure = true;
        if (w != spec.wheel || !faulted) result.wrong_wheel = result.wrong_wheel || h == proto::WHEEL_HEALTH_ENCODER_FAILED;
        continue;
      }
      if (w != spec.wheel || !due) {
        result.wrong_wheel = true;
      } else if (h != wanted) {
        result.wrong_part = true;
      } else if (result.detected_after_s < 0) {
        // Found before the clock started: at once.
        result.detected_after_s = shown_s < 0 ? 0.0 : std::max(0.0, world.time_s() - shown_s);
        if (shown_s < 0) shown_s = world.time_s();
      }
    }
  }
  result.unseen = faulted && waits_to_show && shown_s < 0;
  result.shown_s = shown_s;
  result.ok = true;
  return result;
}

struct Cell {
  std::vector<double> detections;
  int runs = 0;
  int misses = 0;
  int unseen = 0;
  int wrong_wheel = 0;
  int wrong_part = 0;
  int false_failures = 0;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const auto index = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
  return v[std::min(index, v.size() - 1)];
}

}  // namespace

int main(int argc, char** argv) {
  omni::cli::App app{"Seeded fault campaign: firmware detection times and false alarms (issue #13)"};
  int fault_runs = 360;
  int healthy_runs = 540;
  std::uint64_t seed = 1;
  std::string json_path;
  app.add_option("--fault-runs", fault_runs, "runs with one injected fault")->check(omni::cli::range(0, 100000));
  app.add_option("--healthy-runs", healthy_runs, "runs without a motor or encoder fault")->check(omni::cli::range(0, 100000));
  app.add_option("--seed", seed, "campaign seed");
  app.add_option("--json", json_path, "also write the figures as JSON to this file");
  int period_ms = 1;
  app.add_option("--control-period-ms", period_ms, "the firmware's control period (its evidence counts are ticks)")
      ->check(omni::cli::range(1, 20));
  int only_run = -1;
  app.add_option("--only-run", only_run, "run only this fault run (its number in --show-misses), skip the healthy runs");
  bool show_misses = false;
  app.add_flag("--show-misses", show_misses, "list each fault run that was missed or blamed the wrong wheel or part");
  if (int code = 0; !app.parse(argc, argv, "fault_campaign", &code)) return code;
  g_control_period = ControlPeriod::from_seconds(1e-3 * period_ms).value();

  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const std::vector<Layout> all_layouts = layouts();
  const Kind fault_kinds[] = {Kind::open, Kind::locked, Kind::weak, Kind::encoder_dead, Kind::encoder_stuck, Kind::lifted};
  const Motion motions[] = {Motion::standing, Motion::cruising, Motion::turning, Motion::braking, Motion::square};

  std::map<std::pair<int, int>, Cell> cells;      // (kind, layout)
  std::map<std::pair<int, int>, Cell> by_motion;  // (kind, motion)
  for (int i = 0; i < fault_runs; ++i) {
    const int layout_index = i % 3;
    const Kind kind = fault_kinds[(i / 3) % 6];
    const Motion motion = motions[(i / 18) % 5];
    const Layout& layout = all_layouts[static_cast<std::size_t>(layout_index)];
    RunSpec spec;
    spec.robot = layout.spec;
    spec.kind = kind;
    spec.wheel = static_cast<int>(unit(random) * layout.spec.layout.wheel_count());
    spec.seed = random();
    const double direction = 2 * std::numbers::pi * unit(random);
    const double speed = 0.6 + 1.0 * unit(random);
    std::array<double, 4> p{speed * std::cos(direction), speed * std::sin(direction), (unit(random) < 0.5 ? -1 : 1) * (2.0 + 4.0 * unit(random)), 0.0};
    spec.fault_s = 0.5 + 0.5 * unit(random);
    spec.start = {-1.5, 0.0, 2 * std::numbers::pi * unit(random)};
    switch (motion) {
      case Motion::standing:
        if (shows_only_in_motion(kind)) {
          // A locked motor or a stuck encoder on a robot that stands is not wrong yet:
          // the robot pulls away 0.2 s after the fault, and detection counts from then.
          p[3] = spec.fault_s + 0.2;
          spec.observable_s = p[3];
          spec.scenario = std::make_unique<TimedScenario>(stand_then_go, p);
        } else {
          spec.scenario = std::make_unique<TimedScenario>(stand, p);
        }
        break;
      case Motion::cruising: spec.scenario = std::make_unique<TimedScenario>(cruise, p); break;
      case Motion::turning: spec.scenario = std::make_unique<TimedScenario>(turn, p); break;
      case Motion::braking:
        p[3] = 0.6 + 0.2 * unit(random);
        spec.fault_s = p[3] + 0.15 * unit(random);
        spec.scenario = std::make_unique<TimedScenario>(brake, p);
        break;
      case Motion::square: spec.fault_s = 0.3 + 0.6 * unit(random); break;  // on the first leg
    }
    if (spec.observable_s < spec.fault_s) spec.observable_s = spec.fault_s;
    spec.end_s = spec.observable_s + kDetectionWindowS;  // (when the clock starts at once)
    if (motion == Motion::square) {
      // The square needs the world for its start pose: a throwaway world of the same spec.
      field::WorldSpec world_spec;
      world_spec.robots.push_back({spec.robot, spec.start, true});
      field::World probe = field::World::create(world_spec).value();
      spec.scenario = server::WaypointScenario::square(probe);
    }
    if (only_run >= 0 && i != only_run) continue;
    const double fault_s = spec.fault_s;
    const double observable_s = spec.observable_s;
    const int wheel = spec.wheel;
    const std::uint64_t run_seed = spec.seed;
    const RunResult r = run(std::move(spec));
    const bool missed = expected_health(kind) != proto::WHEEL_HEALTH_OK && r.ok && r.detected_after_s < 0 && !r.unseen;
    if (show_misses && (missed || r.wrong_part || r.wrong_wheel || r.unseen)) {
      std::printf("run %d: %s on wheel %d of the %s robot, %s, fault at %.3f s (the robot moves from %.3f s, the fault "
                  "shows from %.3f s), seed %llu:%s%s%s%s\n",
                  i, name(kind), wheel + 1, layout.name, name(motion), fault_s, observable_s, r.shown_s,
                  static_cast<unsigned long long>(run_seed), missed ? " missed" : "", r.wrong_part ? " wrong part" : "",
                  r.wrong_wheel ? " wrong wheel" : "", r.unseen ? " unseen" : "");
    }
    for (Cell* cell : {&cells[{static_cast<int>(kind), layout_index}], &by_motion[{static_cast<int>(kind), static_cast<int>(motion)}]}) {
      ++cell->runs;
      if (!r.ok) { ++cell->misses; continue; }
      const bool must_detect = expected_health(kind) != proto::WHEEL_HEALTH_OK;
      if (must_detect) {
        if (r.detected_after_s >= 0) {
          cell->detections.push_back(r.detected_after_s);
        } else if (r.unseen) {
          ++cell->unseen;
        } else {
          ++cell->misses;
        }
      }
      cell->wrong_wheel += r.wrong_wheel;
      cell->wrong_part += r.wrong_part;
      cell->false_failures += r.false_failure;
    }
  }

  if (only_run >= 0) healthy_runs = 0;
  // Healthy runs: nothing is wrong with any motor or encoder.
  enum class Healthy { hard_steps, wall_collision, pushed, lifted_wheel, slippery_floor };
  const char* healthy_names[] = {"hard accelerations", "wall collision", "pushed", "lifted wheel", "slippery floor"};
  std::map<std::pair<int, int>, Cell> healthy;
  for (int i = 0; i < healthy_runs; ++i) {
    const int layout_index = i % 3;
    const auto condition = static_cast<Healthy>((i / 3) % 5);
    const Layout& layout = all_layouts[static_cast<std::size_t>(layout_index)];
    RunSpec spec;
    spec.robot = layout.spec;
    spec.seed = random();
    spec.end_s = 2.0;
    spec.start = {-1.5, 0.0, 2 * std::numbers::pi * unit(random)};
    std::array<double, 4> p{0, 0, 0, 1000.0 * unit(random)};
    switch (condition) {
      case Healthy::hard_steps: spec.scenario = std::make_unique<TimedScenario>(steps, p); break;
      case Healthy::wall_collision: {
        // Towards the nearest long wall at 1.5–2 m/s, from 0.6 m away, and keep pushing.
        spec.start = {0.0, -2.4, 0.0};
        const double v = 1.5 + 0.5 * unit(random);
        const server::HighLevelCommand c = server::to_robot_frame(0.0, -v, 0.0, spec.start.orientation_rad);
        p = {c.vx_mps, c.vy_mps, 0.0, 0.0};
        spec.scenario = std::make_unique<TimedScenario>(cruise, p);
        break;
      }
      case Healthy::pushed:
        spec.pusher = true;
        spec.scenario = std::make_unique<TimedScenario>(stand, p);
        break;
      case Healthy::lifted_wheel: {
        spec.kind = Kind::lifted;
        spec.wheel = static_cast<int>(unit(random) * layout.spec.layout.wheel_count());
        spec.fault_s = 0.2 + 0.5 * unit(random);
        spec.scenario = std::make_unique<TimedScenario>(steps, p);
        break;
      }
      case Healthy::slippery_floor: {
        spec.patches.push_back({{-4.5, -3.0}, {4.5, 3.0}, 0.25 + 0.25 * unit(random)});
        spec.scenario = std::make_unique<TimedScenario>(steps, p);
        break;
      }
    }
    const RunResult r = run(std::move(spec));
    Cell& cell = healthy[{static_cast<int>(condition), layout_index}];
    ++cell.runs;
    if (!r.ok) { ++cell.misses; continue; }
    cell.false_failures += r.false_failure || r.wrong_wheel;
  }

  nlohmann::json out;
  std::printf("fault campaign: %d fault runs, %d healthy runs, seed %llu; detection window %.1f s\n\n", fault_runs,
              healthy_runs, static_cast<unsigned long long>(seed), kDetectionWindowS);
  std::printf("%-14s %-9s %5s %9s %9s %9s %7s %6s %6s %6s %6s\n", "fault", "layout", "runs", "p50 ms", "p99 ms", "max ms",
              "missed", "unseen", "wheel", "part", "false");
  for (const auto& [key, cell] : cells) {
    const auto kind = static_cast<Kind>(key.first);
    const char* layout = all_layouts[static_cast<std::size_t>(key.second)].name;
    const bool must_detect = expected_health(kind) != proto::WHEEL_HEALTH_OK;
    const double p50 = percentile(cell.detections, 0.50) * 1000, p99 = percentile(cell.detections, 0.99) * 1000,
                 mx = percentile(cell.detections, 1.0) * 1000;
    if (must_detect) {
      std::printf("%-14s %-9s %5d %9.0f %9.0f %9.0f %7d %6d %6d %6d %6s\n", name(kind), layout, cell.runs, p50, p99, mx,
                  cell.misses, cell.unseen, cell.wrong_wheel, cell.wrong_part, "-");
    } else {
      std::printf("%-14s %-9s %5d %9s %9s %9s %7s %6s %6d %6s %6d\n", name(kind), layout, cell.runs, "-", "-", "-", "-", "-",
                  cell.wrong_wheel, "-", cell.false_failures);
    }
    nlohmann::json row{{"fault", name(kind)}, {"layout", layout}, {"runs", cell.runs}, {"missed", cell.misses},
                       {"unseen", cell.unseen},
                       {"wrong_wheel", cell.wrong_wheel}, {"wrong_part", cell.wrong_part},
                       {"false_failures", cell.false_failures}};
    if (must_detect && !cell.detections.empty()) {
      row["p50_ms"] = p50;
      row["p99_ms"] = p99;
      row["max_ms"] = mx;
    }
    out["faults"].push_back(row);
  }
  std::printf("\nby motion (all layouts)\n%-14s %-9s %5s %9s %7s %6s %6s %6s %6s\n", "fault", "motion", "runs", "max ms",
              "missed", "unseen", "wheel", "part", "false");
  for (const auto& [key, cell] : by_motion) {
    const auto kind = static_cast<Kind>(key.first);
    std::printf("%-14s %-9s %5d %9.0f %7d %6d %6d %6d %6d\n", name(kind), name(static_cast<Motion>(key.second)), cell.runs,
                percentile(cell.detections, 1.0) * 1000, cell.misses, cell.unseen, cell.wrong_wheel, cell.wrong_part,
                cell.false_failures);
  }
  std::printf("\n%-20s %-9s %5s %13s\n", "healthy condition", "layout", "runs", "false alarms");
  int total_false = 0, total_healthy = 0;
  for (const auto& [key, cell] : healthy) {
    const char* layout = all_layouts[static_cast<std::size_t>(key.second)].name;
    std::printf("%-20s %-9s %5d %13d\n", healthy_names[key.first], layout, cell.runs, cell.false_failures + cell.misses);
    total_false += cell.false_failures + cell.misses;
    total_healthy += cell.runs;
    out["healthy"].push_back({{"condition", healthy_names[key.first]}, {"layout", layout}, {"runs", cell.runs},
                              {"false_alarms", cell.false_failures + cell.misses}});
  }
  std::printf("%-20s %-9s %5d %13d\n", "all", "", total_healthy, total_false);
  if (!json_path.empty()) {
    std::ofstream file(json_path);
    file << out.dump(2) << "\n";
    if (!file) {
      std::fprintf(stderr, "fault_campaign: cannot write %s\n", json_path.c_str());
      return 1;
    }
  }
  return 0;
}
