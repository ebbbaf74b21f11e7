// omniteam-server: the field, the agent hub and a match (--match) or a scripted scenario.
// Prints "omniteam-server: listening on HOST:PORT" once its socket is bound, waits for one
// agent per robot, runs, tells the agents the match is over, and prints a JSON summary.
// This file only parses the command line and dispatches: the runs live in server/run/.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "proto/protobuf_log.hpp"
#include "server/harness/inproc_link.hpp"
#include "server/link/agent_hub.hpp"
#include "server/run/match_runner.hpp"
#include "server/run/scenario_runner.hpp"
#include "tools/cli_checks.hpp"

namespace {

volatile bool g_stop = false;
void on_signal(int) { g_stop = true; }

void print_listening(std::uint16_t port) {
  std::printf("omniteam-server: listening on 127.0.0.1:%u\n", static_cast<unsigned>(port));
  std::fflush(stdout);
}

// Prints the summary (one line in match mode, indented for scenarios) and writes it to
// `path` if one was given.
int report(const nlohmann::json& summary, bool one_line, const std::string& path) {
  if (one_line) {
    std::printf("summary: %s\n", summary.dump().c_str());
  } else {
    std::printf("%s\n", summary.dump(2).c_str());
  }
  if (path.empty()) return 0;
  std::ofstream file(path);
  file << summary.dump(2) << "\n";
  if (!file) {
    std::fprintf(stderr, "omniteam-server: cannot write %s\n", path.c_str());
    return 1;
  }
  return 0;
}

// Everything omniteam-server's command line sets.
struct CommandLine {
  std::string scenario_name = "square";
  int robots = 1;
  std::string clock = "lockstep";
  int port = 0;
  std::string token{};
  double duration_s = 20.0;
  double control_period_ms = 1.0;
  std::uint64_t seed = 1;
  double register_timeout_s = 10.0;
  double deadline_ms = 500.0;
  double slow_answer_ms = 50.0;
  std::string summary_path{};
  bool latency = false;
  int spin_us = 0;
  std::string token_on_command_line{};
  double retransmit_ms = 5.0;
  std::string link_chaos_text{};
  bool match_mode = false;
  omni::server::MatchRunOptions match_options;
  std::string division = "b";
  std::string agents = "process";
  double vision_latency_ms = 0.0;
};

void define_options(CLI::App& app, CommandLine& c) {
  app.add_option("--scenario", c.scenario_name, "square (robot blue 0 drives a 1 m square at 1 m/s) or idle")
      ->capture_default_str();
  app.add_option("--robots", c.robots, "Number of robots (one agent each)")->check(CLI::Range(1, 32))->capture_default_str();
  app.add_option("--clock", c.clock, "lockstep or realtime")->check(CLI::IsMember({"lockstep", "realtime"}))->capture_default_str();
  app.add_option("--port", c.port, "UDP port on 127.0.0.1 (0: any free port)")->check(CLI::Range(0, 65535))->capture_default_str();
  // The match c.token is a secret: it comes from the environment (OMNITEAM_TOKEN) only, since
  // every local user can read a command line in /proc/PID/cmdline.
  app.add_option("--token", c.token_on_command_line)->group("");  // hidden: refused below with the reason
  app.add_option("--duration-s", c.duration_s, "Longest sim time to run [s]")->check(omni::tools::finite_number(0.0, 1e6, true))->capture_default_str();
  app.add_option("--control-period-ms", c.control_period_ms, "Control period [ms], a whole number of 1 ms physics steps")
      ->check(omni::tools::finite_number(1.0, 100.0))
      ->capture_default_str();
  app.add_option("--seed", c.seed, "Sensor-noise seed")->check(omni::tools::whole_u64())->capture_default_str();
  app.add_option("--register-timeout-s", c.register_timeout_s, "Wait this long for all agents [s]")
      ->check(omni::tools::finite_number(0.0, 3600.0, true))
      ->capture_default_str();
  app.add_option("--deadline-ms", c.deadline_ms,
                 "Lockstep: wait this long for every answer [ms]; at most half the agents' 1 s silence limit")
      ->check(omni::tools::finite_number(1.0, 500.0))
      ->capture_default_str();
  app.add_option("--slow-answer-ms", c.slow_answer_ms,
                 "Lockstep: an agent whose every answer over 1 s takes longer than this is taken out [ms]")
      ->check(omni::tools::finite_number(1.0, 500.0))
      ->capture_default_str();
  app.add_option("--retransmit-ms", c.retransmit_ms,
                 "Lockstep: resend a tick not answered after this long, then after twice as long, … [ms]")
      ->check(omni::tools::finite_number(1.0, 500.0))
      ->capture_default_str();
  app.add_option("--link-chaos", c.link_chaos_text,
                 "Inject faults on the tick link, seeded: loss=P,duplicate=P,delay-ms=D,seed=N (testing)");
  app.add_option("--summary-json", c.summary_path, "Also write the summary to this file");
  app.add_flag("--measure-latency", c.latency, "Record every tick's round trip and report percentiles");
  app.add_option("--spin-us", c.spin_us, "Lockstep: busy-poll this long for answers before sleeping [µs]")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  // Match mode.
  app.add_flag("--match", c.match_mode, "Play a match between two strategies instead of a scenario");
  app.add_option("--robots-per-team", c.match_options.match.robots_per_team, "Match: robots per team")
      ->check(CLI::Range(1, 11))
      ->capture_default_str();
  app.add_option("--blue", c.match_options.match.blue, "Match: blue's strategy")->capture_default_str();
  app.add_option("--yellow", c.match_options.match.yellow, "Match: yellow's strategy")->capture_default_str();
  app.add_option("--half-s", c.match_options.match.referee.half_s, "Match: length of each half [s]")
      ->check(omni::tools::finite_number(0.0, 5e5, true))
      ->capture_default_str();
  app.add_option("--fault", c.match_options.faults, "Match: team:robot:motorN:kind@Ts, e.g. blue:2:motor1:open@30s");
  app.add_option("--division", c.division, "Match: field, a or b")->check(CLI::IsMember({"a", "b"}))->capture_default_str();
  app.add_option("--agents", c.agents, "Match: process (one omniteam-agent each) or inproc")
      ->check(CLI::IsMember({"process", "inproc"}))
      ->capture_default_str();
  app.add_flag("--print-events", c.match_options.match.print_events, "Match: print every event to stderr");
  app.add_option("--vision-noise-m", c.match_options.match.vision_noise_m, "Match: vision position noise, std dev [m]")
      ->check(omni::tools::finite_number(0.0, 1.0));
  app.add_option("--vision-noise-rad", c.match_options.match.vision_noise_rad, "Match: vision orientation noise [rad]")
      ->check(omni::tools::finite_number(0.0, 1.0));
  app.add_option("--vision-latency-ms", c.vision_latency_ms, "Match: vision latency [ms], in whole 1/60 s frames")
      ->check(omni::tools::finite_number(0.0, 1000.0));
  app.add_option("--log", c.match_options.log_path, "Match: write the match log (.omlog) here, for omniteam replay");
}

// The clock and its lockstep waiting rules, from the command line (checked where the run
// is set up: ClockPolicy::check).
omni::server::ClockPolicy clock_policy(const CommandLine& c) {
  omni::server::ClockPolicy clock;
  clock.clock = c.clock == "lockstep" ? omni::server::Clock::lockstep : omni::server::Clock::realtime;
  clock.deadline_s = c.deadline_ms / 1000.0;
  clock.slow_answer_budget_s = c.slow_answer_ms / 1000.0;
  clock.retransmit_after_s = c.retransmit_ms / 1000.0;
  clock.spin_us = c.spin_us;
  return clock;
}

// The options of a match run, from the command line.
omni::server::MatchRunOptions match_run_options(const CommandLine& c, omni::ControlPeriod period,
                                                const omni::server::LinkChaos& link_chaos, const omni::server::ClockPolicy& clock) {
  omni::server::MatchRunOptions o = c.match_options;
  o.match.seed = c.seed;
  o.match.vision_latency_frames = static_cast<int>(std::lround(c.vision_latency_ms * 60.0 / 1000.0));
  o.division_a = c.division == "a";
  o.clock = clock;
  o.inproc_agents = c.agents == "inproc";
  o.port = static_cast<std::uint16_t>(c.port);
  o.token = c.token;
  o.control_period = period;
  o.register_timeout_s = c.register_timeout_s;
  o.link_chaos = link_chaos;
  return o;
}

// The options of a scenario run, from the command line.
omni::server::ScenarioRunOptions scenario_run_options(const CommandLine& c, omni::ControlPeriod period,
                                                      const omni::server::LinkChaos& link_chaos,
                                                      const omni::server::ClockPolicy& clock) {
  omni::server::ScenarioRunOptions o;
  o.scenario = c.scenario_name;
  o.robots = c.robots;
  o.seed = c.seed;
  o.duration_s = c.duration_s;
  o.control_period = period;
  o.register_timeout_s = c.register_timeout_s;
  o.hub.port = static_cast<std::uint16_t>(c.port);
  o.hub.token = c.token;
  o.hub.clock = clock;
  o.hub.chaos = link_chaos;
  o.hub.record_latency = c.latency;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  omni::proto::count_protobuf_log_messages();  // datagrams are outside input: never a line per datagram
  CLI::App app{"omniteam-server: simulated field and agent hub, driven by a match or a scripted scenario"};
  CommandLine c;
  define_options(app, c);
  if (int code = 0; !omni::tools::parse_command_line(app, argc, argv, "omniteam-server", &code)) return code;
  if (!c.token_on_command_line.empty()) {
    std::fprintf(stderr,
                 "omniteam-server: --token is not accepted: a command line is readable by every local user; "
                 "pass the match token in the environment variable OMNITEAM_TOKEN\n");
    return 1;
  }
  if (const char* from_environment = std::getenv("OMNITEAM_TOKEN")) c.token = from_environment;
  omni::server::LinkChaos link_chaos;
  if (!c.link_chaos_text.empty()) {
    omni::Result<omni::server::LinkChaos> parsed = omni::server::parse_link_chaos(c.link_chaos_text);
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
  if (c.token.empty() && !(c.match_mode && c.agents == "inproc")) {
    std::fprintf(stderr, "omniteam-server: a match token is required in the environment variable OMNITEAM_TOKEN\n");
    return 1;
  }
  omni::Result<omni::ControlPeriod> period = omni::ControlPeriod::from_seconds(c.control_period_ms / 1000.0);
  if (!period) {
    std::fprintf(stderr, "omniteam-server: --control-period-ms: %s\n", period.error().message.c_str());
    return 1;
  }
  const omni::server::ClockPolicy clock = clock_policy(c);
  if (c.match_mode) {
    const omni::server::MatchRunOptions options = match_run_options(c, period.value(), link_chaos, clock);
    omni::server::MatchRunHooks hooks;
    hooks.stop = &g_stop;
    hooks.listening = print_listening;
    hooks.progress = [](const std::string& line) {
      std::printf("progress: %s\n", line.c_str());
      std::fflush(stdout);
    };
    hooks.inproc = omni::server::inproc_agents();
    const omni::Result<nlohmann::json> summary = omni::server::run_match(options, hooks);
    if (!summary) {
      std::fprintf(stderr, "omniteam-server: %s\n", summary.error().message.c_str());
      return 1;
    }
    return report(summary.value(), /*one_line=*/true, c.summary_path);
  }
  const omni::Result<nlohmann::json> summary = omni::server::run_scenario(
      scenario_run_options(c, period.value(), link_chaos, clock), &g_stop, print_listening);
  if (!summary) {
    std::fprintf(stderr, "omniteam-server: %s\n", summary.error().message.c_str());
    return 1;
  }
  return report(summary.value(), /*one_line=*/false, c.summary_path);
}
