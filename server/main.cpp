// omniteam-server: the field, the agent hub and a scripted scenario (until the match
// runtime exists). Prints "omniteam-server: listening on HOST:PORT" once its socket is
// bound, waits for one agent per robot, runs, tells the agents the match is over, and
// prints a JSON summary (state hash, link counters, scenario arrivals).
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/hex.hpp"
#include "proto/protobuf_log.hpp"
#include "server/link/agent_hub.hpp"
#include "server/runtime/clock_driver.hpp"
#include "server/link/link_report.hpp"
#include "server/harness/inproc_link.hpp"
#include "server/run/match_runner.hpp"
#include "server/runtime/scenario.hpp"
#include "server/run/scenario_setup.hpp"
#include "server/runtime/tick_loop.hpp"
#include "tools/cli_checks.hpp"

namespace {

volatile bool g_stop = false;
void on_signal(int) { g_stop = true; }

nlohmann::json wheel_health(const omni::proto::AgentStatus& status) {
  nlohmann::json list = nlohmann::json::array();
  for (int w = 0; w < status.wheel_health_size(); ++w) {
    const auto h = status.wheel_health(w);
    list.push_back(h == omni::proto::WHEEL_HEALTH_OK ? "ok" : h == omni::proto::WHEEL_HEALTH_SLIPPING ? "slipping" : "failed");
  }
  return list;
}

}  // namespace

int main(int argc, char** argv) {
  omni::proto::count_protobuf_log_messages();  // datagrams are outside input: never a line per datagram
  CLI::App app{"omniteam-server: simulated field and agent hub, driven by a scripted scenario"};
  std::string scenario_name = "square";
  int robots = 1;
  std::string clock = "lockstep";
  int port = 0;
  std::string token;
  double duration_s = 20.0;
  double control_period_ms = 1.0;
  std::uint64_t seed = 1;
  double register_timeout_s = 10.0;
  double deadline_ms = 500.0;
  double slow_answer_ms = 50.0;
  std::string summary_path;
  bool latency = false;
  int spin_us = 0;
  app.add_option("--scenario", scenario_name, "square (robot blue 0 drives a 1 m square at 1 m/s) or idle")
      ->capture_default_str();
  app.add_option("--robots", robots, "Number of robots (one agent each)")->check(CLI::Range(1, 32))->capture_default_str();
  app.add_option("--clock", clock, "lockstep or realtime")->check(CLI::IsMember({"lockstep", "realtime"}))->capture_default_str();
  app.add_option("--port", port, "UDP port on 127.0.0.1 (0: any free port)")->check(CLI::Range(0, 65535))->capture_default_str();
  // The match token is a secret: it comes from the environment (OMNITEAM_TOKEN) only, since
  // every local user can read a command line in /proc/PID/cmdline.
  std::string token_on_command_line;
  app.add_option("--token", token_on_command_line)->group("");  // hidden: refused below with the reason
  app.add_option("--duration-s", duration_s, "Longest sim time to run [s]")->check(omni::tools::finite_number(0.0, 1e6, true))->capture_default_str();
  app.add_option("--control-period-ms", control_period_ms, "Control period [ms], a whole number of 1 ms physics steps")
      ->check(omni::tools::finite_number(1.0, 100.0))
      ->capture_default_str();
  app.add_option("--seed", seed, "Sensor-noise seed")->check(omni::tools::whole_u64())->capture_default_str();
  app.add_option("--register-timeout-s", register_timeout_s, "Wait this long for all agents [s]")
      ->check(omni::tools::finite_number(0.0, 3600.0, true))
      ->capture_default_str();
  app.add_option("--deadline-ms", deadline_ms,
                 "Lockstep: wait this long for every answer [ms]; at most half the agents' 1 s silence limit")
      ->check(omni::tools::finite_number(1.0, 500.0))
      ->capture_default_str();
  app.add_option("--slow-answer-ms", slow_answer_ms,
                 "Lockstep: an agent whose every answer over 1 s takes longer than this is taken out [ms]")
      ->check(omni::tools::finite_number(1.0, 500.0))
      ->capture_default_str();
  double retransmit_ms = 5.0;
  app.add_option("--retransmit-ms", retransmit_ms,
                 "Lockstep: resend a tick not answered after this long, then after twice as long, … [ms]")
      ->check(omni::tools::finite_number(1.0, 500.0))
      ->capture_default_str();
  std::string link_chaos_text;
  app.add_option("--link-chaos", link_chaos_text,
                 "Inject faults on the tick link, seeded: loss=P,duplicate=P,delay-ms=D,seed=N (testing)");
  app.add_option("--summary-json", summary_path, "Also write the summary to this file");
  app.add_flag("--measure-latency", latency, "Record every tick's round trip and report percentiles");
  app.add_option("--spin-us", spin_us, "Lockstep: busy-poll this long for answers before sleeping [µs]")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  // Match mode.
  bool match_mode = false;
  omni::server::MatchRunOptions match_options;
  std::string division = "b";
  std::string agents = "process";
  app.add_flag("--match", match_mode, "Play a match between two strategies instead of a scenario");
  app.add_option("--robots-per-team", match_options.match.robots_per_team, "Match: robots per team")
      ->check(CLI::Range(1, 11))
      ->capture_default_str();
  app.add_option("--blue", match_options.match.blue, "Match: blue's strategy")->capture_default_str();
  app.add_option("--yellow", match_options.match.yellow, "Match: yellow's strategy")->capture_default_str();
  app.add_option("--half-s", match_options.match.referee.half_s, "Match: length of each half [s]")
      ->check(omni::tools::finite_number(0.0, 5e5, true))
      ->capture_default_str();
  app.add_option("--fault", match_options.faults, "Match: team:robot:motorN:kind@Ts, e.g. blue:2:motor1:open@30s");
  app.add_option("--division", division, "Match: field, a or b")->check(CLI::IsMember({"a", "b"}))->capture_default_str();
  app.add_option("--agents", agents, "Match: process (one omniteam-agent each) or inproc")
      ->check(CLI::IsMember({"process", "inproc"}))
      ->capture_default_str();
  app.add_flag("--print-events", match_options.match.print_events, "Match: print every event to stderr");
  double vision_latency_ms = 0.0;
  app.add_option("--vision-noise-m", match_options.match.vision_noise_m, "Match: vision position noise, std dev [m]")
      ->check(omni::tools::finite_number(0.0, 1.0));
  app.add_option("--vision-noise-rad", match_options.match.vision_noise_rad, "Match: vision orientation noise [rad]")
      ->check(omni::tools::finite_number(0.0, 1.0));
  app.add_option("--vision-latency-ms", vision_latency_ms, "Match: vision latency [ms], in whole 1/60 s frames")
      ->check(omni::tools::finite_number(0.0, 1000.0));
  app.add_option("--log", match_options.log_path, "Match: write the match log (.omlog) here, for omniteam replay");
  if (int code = 0; !omni::tools::parse_command_line(app, argc, argv, "omniteam-server", &code)) return code;
  if (!token_on_command_line.empty()) {
    std::fprintf(stderr,
                 "omniteam-server: --token is not accepted: a command line is readable by every local user; "
                 "pass the match token in the environment variable OMNITEAM_TOKEN\n");
    return 1;
  }
  if (const char* from_environment = std::getenv("OMNITEAM_TOKEN")) token = from_environment;
  omni::server::LinkChaos link_chaos;
  if (!link_chaos_text.empty()) {
    omni::Result<omni::server::LinkChaos> parsed = omni::server::parse_link_chaos(link_chaos_text);
    if (!parsed) {
      std::fprintf(stderr, "omniteam-server: --link-chaos: %s\n", parsed.error().message.c_str());
      return 1;
    }
    link_chaos = parsed.value();
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGPIPE, SIG_IGN);
  // A file-size limit makes a log write fail with EFBIG (a clear error) instead of killing us.
  std::signal(SIGXFSZ, SIG_IGN);
  if (token.empty() && !(match_mode && agents == "inproc")) {
    std::fprintf(stderr, "omniteam-server: a match token is required in the environment variable OMNITEAM_TOKEN\n");
    return 1;
  }
  if (match_mode) {
    match_options.match.seed = seed;
    match_options.match.vision_latency_frames = static_cast<int>(std::lround(vision_latency_ms * 60.0 / 1000.0));
    match_options.division_a = division == "a";
    match_options.clock = clock == "lockstep" ? omni::server::Clock::lockstep : omni::server::Clock::realtime;
    match_options.inproc_agents = agents == "inproc";
    match_options.port = static_cast<std::uint16_t>(port);
    match_options.token = token;
    omni::Result<omni::ControlPeriod> period = omni::ControlPeriod::from_seconds(control_period_ms / 1000.0);
    if (!period) {
      std::fprintf(stderr, "omniteam-server: --control-period-ms: %s\n", period.error().message.c_str());
      return 1;
    }
    match_options.control_period = period.value();
    match_options.register_timeout_s = register_timeout_s;
    match_options.lockstep_deadline_s = deadline_ms / 1000.0;
    match_options.slow_answer_budget_s = slow_answer_ms / 1000.0;
    match_options.retransmit_after_s = retransmit_ms / 1000.0;
    match_options.link_chaos = link_chaos;
    omni::server::MatchRunHooks hooks;
    hooks.stop = &g_stop;
    hooks.listening = [](std::uint16_t bound) {
      std::printf("omniteam-server: listening on 127.0.0.1:%u\n", static_cast<unsigned>(bound));
      std::fflush(stdout);
    };
    hooks.progress = [](const std::string& line) {
      std::printf("progress: %s\n", line.c_str());
      std::fflush(stdout);
    };
    hooks.inproc = omni::server::inproc_agents();
    auto result = omni::server::run_match(match_options, hooks);
    if (!result) {
      std::fprintf(stderr, "omniteam-server: %s\n", result.error().message.c_str());
      return 1;
    }
    std::printf("summary: %s\n", result.value().dump().c_str());
    if (!summary_path.empty()) {
      std::ofstream file(summary_path);
      file << result.value().dump(2) << "\n";
      if (!file) {
        std::fprintf(stderr, "omniteam-server: cannot write %s\n", summary_path.c_str());
        return 1;
      }
    }
    return 0;
  }
  try {
    const double period_s = control_period_ms / 1000.0;
    const omni::field::WorldSpec spec = omni::server::scenario_world(robots, seed);
    omni::Result<omni::field::World> world = omni::field::World::create(spec);
    if (!world) throw std::runtime_error(world.error().message);
    omni::Result<std::unique_ptr<omni::server::Scenario>> scenario =
        omni::server::make_scenario(scenario_name, world.value());
    if (!scenario) throw std::runtime_error(scenario.error().message);

    omni::server::HubConfig hub_config;
    hub_config.port = static_cast<std::uint16_t>(port);
    hub_config.token = token;
    hub_config.clock = clock == "lockstep" ? omni::server::Clock::lockstep : omni::server::Clock::realtime;
    hub_config.lockstep_deadline_s = deadline_ms / 1000.0;
    hub_config.slow_answer_budget_s = slow_answer_ms / 1000.0;
    hub_config.retransmit_after_s = retransmit_ms / 1000.0;
    hub_config.chaos = link_chaos;
    hub_config.record_latency = latency;
    hub_config.spin_us = spin_us;
    omni::Result<omni::server::AgentHub> hub =
        omni::server::AgentHub::create(hub_config, omni::server::scenario_slots(spec, period_s));
    if (!hub) throw std::runtime_error(hub.error().message);
    std::printf("omniteam-server: listening on 127.0.0.1:%u\n", static_cast<unsigned>(hub.value().port()));
    std::fflush(stdout);

    if (omni::Status s = hub.value().wait_for_agents(register_timeout_s, &g_stop); !s) {
      hub.value().send_match_over("the match could not start");
      throw std::runtime_error(s.error().message);
    }
    omni::server::TickLoopConfig loop_config;
    omni::Result<omni::ControlPeriod> period = omni::ControlPeriod::from_seconds(period_s);
    if (!period) throw std::runtime_error(period.error().message);
    loop_config.control_period = period.value();
    omni::Result<omni::server::TickLoop> loop =
        omni::server::TickLoop::create(world.value(), hub.value(), *scenario.value(), loop_config);
    if (!loop) throw std::runtime_error(loop.error().message);

    const double wall_s = hub_config.clock == omni::server::Clock::lockstep
                              ? omni::server::run_lockstep(loop.value(), duration_s, &g_stop)
                              : omni::server::run_realtime(loop.value(), duration_s, &g_stop,
                                                           [&](std::chrono::steady_clock::time_point until) {
                                                             hub.value().receive_until(until);
                                                           });
    hub.value().send_match_over(g_stop ? "the server was stopped" : "scenario complete");

    nlohmann::json summary;
    summary["scenario"] = scenario_name;
    summary["clock"] = clock;
    summary["sim_time_s"] = world.value().time_s();
    summary["wall_time_s"] = wall_s;
    summary["real_time_factor"] = wall_s > 0 ? world.value().time_s() / wall_s : 0.0;
    summary["state_hash"] = omni::hex16(world.value().state_hash());
    summary["scenario_finished"] = scenario.value()->finished();
    summary["stopped_by_signal"] = static_cast<bool>(g_stop);
    nlohmann::json robot_list = nlohmann::json::array();
    const auto& slots = hub.value().robots();
    for (std::size_t i = 0; i < slots.size(); ++i) {
      const omni::server::RobotLinkCounters& c = hub.value().robot_counters()[i];
      const omni::field::Pose pose = world.value().robot(static_cast<int>(i)).pose_field;
      nlohmann::json entry = omni::server::robot_link_report(c);
      entry["team"] = slots[i].team;
      entry["number"] = slots[i].number;
      entry["pose"] = {pose.x_m, pose.y_m, pose.orientation_rad};
      entry["wheel_health"] = wheel_health(loop.value().outputs()[i].status());
      entry["taken_out"] = hub.value().given_up()[i];
      robot_list.push_back(entry);
    }
    summary["robots"] = robot_list;
    summary["dropped"] = omni::server::dropped_report(hub.value().counters());
    summary["refusals"] = hub.value().refusals();
    if (latency) {
      std::vector<float> samples = hub.value().latencies_s();
      std::sort(samples.begin(), samples.end());
      auto percentile = [&](double p) {
        return samples.empty() ? 0.0 : 1000.0 * samples[static_cast<std::size_t>(p * static_cast<double>(samples.size() - 1))];
      };
      summary["latency_ms"] = {{"samples", samples.size()},
                               {"p50", percentile(0.5)},
                               {"p99", percentile(0.99)},
                               {"max", percentile(1.0)}};
    }
    if (auto* waypoints = dynamic_cast<omni::server::WaypointScenario*>(scenario.value().get())) {
      nlohmann::json arrivals = nlohmann::json::array();
      for (const auto& a : waypoints->arrivals()) {
        arrivals.push_back({{"robot", a.robot},
                            {"leg", a.leg},
                            {"time_s", a.time_s},
                            {"position_error_m", a.position_error_m},
                            {"heading_error_rad", a.heading_error_rad}});
      }
      summary["arrivals"] = arrivals;
    }
    const std::string text = summary.dump(2);
    std::printf("%s\n", text.c_str());
    if (!summary_path.empty()) {
      std::ofstream file(summary_path);
      file << text << "\n";
      if (!file) throw std::runtime_error("cannot write " + summary_path);
    }
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "omniteam-server: %s\n", error.what());
    return 1;
  }
}
