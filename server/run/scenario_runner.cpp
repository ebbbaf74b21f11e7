#include "server/run/scenario_runner.hpp"

#include <algorithm>
#include <chrono>
#include <memory>

#include "core/hex.hpp"
#include "server/link/link_report.hpp"
#include "server/run/clock_report.hpp"
#include "server/run/scenario_setup.hpp"
#include "server/runtime/clock_driver.hpp"
#include "server/runtime/scenario.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::server {
namespace {

nlohmann::json wheel_health(const proto::AgentStatus& status) {
  nlohmann::json list = nlohmann::json::array();
  for (int w = 0; w < status.wheel_health_size(); ++w) {
    const auto h = status.wheel_health(w);
    list.push_back(h == proto::WHEEL_HEALTH_OK         ? "ok"
                   : h == proto::WHEEL_HEALTH_SLIPPING ? "slipping"
                   : h == proto::WHEEL_HEALTH_ENCODER_FAILED ? "encoder_failed"
                                                             : "failed");
  }
  return list;
}

nlohmann::json latency_report(std::vector<float> samples) {
  std::sort(samples.begin(), samples.end());
  auto percentile = [&](double p) {
    return samples.empty() ? 0.0 : 1000.0 * samples[static_cast<std::size_t>(p * static_cast<double>(samples.size() - 1))];
  };
  return {{"samples", samples.size()}, {"p50", percentile(0.5)}, {"p99", percentile(0.99)}, {"max", percentile(1.0)}};
}

}  // namespace

Result<nlohmann::json> run_scenario(const ScenarioRunOptions& options, const ScenarioRunHooks& hooks) {
  const volatile bool* stop = hooks.stop;
  const field::WorldSpec spec = scenario_world(options.robots, options.seed);
  Result<field::World> created_world = field::World::create(spec);
  if (!created_world) return created_world.error();
  field::World& world = created_world.value();
  Result<std::unique_ptr<Scenario>> created_scenario = make_scenario(options.scenario, world);
  if (!created_scenario) return created_scenario.error();
  Scenario& scenario = *created_scenario.value();

  Result<AgentHub> created_hub = AgentHub::create(options.hub, scenario_slots(spec, options.control_period.seconds()));
  if (!created_hub) return created_hub.error();
  AgentHub& hub = created_hub.value();
  if (hooks.listening) hooks.listening(hub.port());
  if (Status s = hub.wait_for_agents(options.register_timeout_s, stop, hooks.registered); !s) {
    hub.send_match_over("the match could not start");
    return s.error();
  }
  TickLoopConfig loop_config;
  loop_config.control_period = options.control_period;
  Result<TickLoop> created_loop = TickLoop::create(world, hub, scenario, loop_config);
  if (!created_loop) return created_loop.error();
  TickLoop& loop = created_loop.value();

  const ClockRun run = run_clock(loop, options.hub.clock, options.duration_s, stop);
  const bool stopped = stop != nullptr && *stop;
  hub.send_match_over(stopped ? "the server was stopped" : "scenario complete");

  nlohmann::json summary;
  summary["scenario"] = options.scenario;
  summary["clock"] = to_string(options.hub.clock.clock);
  summary["sim_time_s"] = world.time_s();
  add_clock_report(summary, run, world.time_s());
  summary["state_hash"] = hex16(world.state_hash());
  summary["scenario_finished"] = scenario.finished();
  summary["stopped_by_signal"] = stopped;
  nlohmann::json robot_list = nlohmann::json::array();
  const auto& slots = hub.robots();
  for (std::size_t i = 0; i < slots.size(); ++i) {
    const field::Pose pose = world.robot(static_cast<int>(i)).pose_field;
    nlohmann::json entry = robot_link_report(hub.robot_counters()[i]);
    entry["team"] = slots[i].team;
    entry["number"] = slots[i].number;
    entry["pose"] = {pose.x_m, pose.y_m, pose.orientation_rad};
    entry["wheel_health"] = wheel_health(loop.outputs()[i].status());
    entry["taken_out"] = hub.given_up()[i];
    // Realtime never waits, so the hub counts no deadline misses: the loop's ticks without
    // a fresh answer are the misses.
    if (!options.hub.clock.waits_for_answers()) entry["missing"] = loop.stats()[i].missing;
    entry["motor_timeouts"] = loop.stats()[i].motor_timeouts;
    robot_list.push_back(entry);
  }
  summary["robots"] = robot_list;
  summary["dropped"] = dropped_report(hub.counters());
  summary["refusals"] = hub.refusals();
  if (options.hub.record_latency) summary["latency_ms"] = latency_report(hub.latencies_s());
  if (const auto* waypoints = dynamic_cast<const WaypointScenario*>(&scenario)) {
    nlohmann::json arrivals = nlohmann::json::array();
    for (const auto& a : waypoints->arrivals()) {
      arrivals.push_back({{"robot", a.robot},
                          {"leg", a.leg},
                          {"time_s", a.time_s},
                          {"arrived_s", a.arrived_s},
                          {"position_error_m", a.position_error_m},
                          {"heading_error_rad", a.heading_error_rad}});
    }
    summary["arrivals"] = arrivals;
  }
  return summary;
}

}  // namespace omni::server
