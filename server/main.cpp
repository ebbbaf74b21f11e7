// omniteam-server: the field, the agent hub and a match (--match) or a scripted scenario.
// Prints "omniteam-server: listening on HOST:PORT" once its socket is bound, waits for one
// agent per robot (a line as each registers), runs, tells the agents the match is over,
// and prints a JSON summary.
// This file only parses the command line and dispatches: the runs live in server/run/.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "proto/protobuf_log.hpp"
#include "server/config/match_flags.hpp"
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

// One line per agent as it registers: a user starting agents by hand sees which are in.
void print_registered(const std::string& robot, int registered, int robots) {
  std::printf("omniteam-server: %s registered (%d of %d)\n", robot.c_str(), registered, robots);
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

// Everything omniteam-server's command line sets. The match options (and the run options
// scenarios share with matches: seed, clock, control period, deadlines) are MatchFlags,
// written once for omniteam match and this program.
struct CommandLine {
  std::string scenario_name = "square";
  int robots = 1;
  int port = 0;
  std::string token{};
  double duration_s = 20.0;
  std::string summary_path{};
  bool latency = false;
  int spin_us = 0;
  std::string token_on_command_line{};
  std::string link_chaos_text{};
  bool match_mode = false;
  bool print_events = false;
  omni::server::MatchFlags match;
};

void define_options(omni::cli::App& app, CommandLine& c) {
  app.add_option("--scenario", c.scenario_name, "square (robot blue 0 drives a 1 m square at 1 m/s) or idle")
      ->capture_default_str();
  app.add_option("--robots", c.robots, "Number of robots (one agent each)")->check(omni::cli::range(1, 32))->capture_default_str();
  app.add_option("--port", c.port, "UDP port on 127.0.0.1 (0: any free port)")->check(omni::cli::range(0, 65535))->capture_default_str();
  // The match c.token is a secret: it comes from the environment (OMNITEAM_TOKEN) only, since
  // every local user can read a command line in /proc/PID/cmdline.
  app.add_option("--token", c.token_on_command_line)->group("");  // hidden: refused below with the reason
  app.add_option("--duration-s", c.duration_s, "Scenario: longest sim time to run [s]")
      ->check(omni::tools::finite_number(0.0, 1e6, true))
      ->capture_default_str();
  app.add_option("--link-chaos", c.link_chaos_text,
                 "Inject faults on the tick link, seeded: loss=P,duplicate=P,delay-ms=D,seed=N (testing)");
  app.add_option("--summary-json", c.summary_path, "Also write the summary to this file");
  app.add_flag("--measure-latency", c.latency, "Record every tick's round trip and report percentiles");
  app.add_option("--spin-us", c.spin_us, "Lockstep: busy-poll this long for answers before sleeping [µs]")
      ->check(omni::cli::range(0, 100000))
      ->capture_default_str();
  app.add_flag("--match", c.match_mode, "Play a match between two strategies instead of a scenario");
  app.add_flag("--print-events", c.print_events, "Match: print every event to stderr");
  c.match.define(app, omni::server::MatchFlags::Program::server);
}

// The options of a match run: the configuration (--config, then the flags given), and
// what only this run has (token, port, chaos, spinning).
omni::Result<omni::server::MatchRunOptions> match_run_options(const CommandLine& c, const omni::server::LinkChaos& link_chaos) {
  omni::Result<omni::server::LoadedConfig> loaded = c.match.configuration();
  if (!loaded) return loaded.error();
  omni::Result<omni::server::MatchRunOptions> options = omni::server::match_run_options(loaded.value());
  if (!options) return options.error();
  omni::server::MatchRunOptions& o = options.value();
  o.match.print_events = c.print_events;
  o.clock.spin_us = c.spin_us;
  o.port = static_cast<std::uint16_t>(c.port);
  o.token = c.token;
  o.link_chaos = link_chaos;
  return options;
}

// The options of a scenario run, from the command line.
omni::Result<omni::server::ScenarioRunOptions> scenario_run_options(const CommandLine& c,
                                                                    const omni::server::LinkChaos& link_chaos) {
  omni::Result<omni::ControlPeriod> period = omni::ControlPeriod::from_seconds(c.match.control_period_ms() / 1000.0);
  if (!period) return omni::Error{"--control-period-ms: " + period.error().message};
  omni::server::ScenarioRunOptions o;
  o.scenario = c.scenario_name;
  o.robots = c.robots;
  o.seed = c.match.seed();
  o.duration_s = c.duration_s;
  o.control_period = period.value();
  o.register_timeout_s = c.match.register_timeout_s();
  o.hub.port = static_cast<std::uint16_t>(c.port);
  o.hub.token = c.token;
  o.hub.clock.clock = c.match.clock() == "lockstep" ? omni::server::Clock::lockstep : omni::server::Clock::realtime;
  o.hub.clock.deadline_s = c.match.deadline_ms() / 1000.0;
  o.hub.clock.slow_answer_budget_s = c.match.slow_answer_ms() / 1000.0;
  o.hub.clock.retransmit_after_s = c.match.retransmit_ms() / 1000.0;
  o.hub.clock.spin_us = c.spin_us;
  o.hub.chaos = link_chaos;
  o.hub.record_latency = c.latency;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  omni::proto::count_protobuf_log_messages();  // datagrams are outside input: never a line per datagram
  omni::cli::App app{"omniteam-server: simulated field and agent hub, driven by a match or a scripted scenario"};
  CommandLine c;
  define_options(app, c);
  if (int code = 0; !app.parse(argc, argv, "omniteam-server", &code)) return code;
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
  if (!c.summary_path.empty()) {
    if (const std::string problem = omni::tools::unwritable_file_problem(c.summary_path); !problem.empty()) {
      std::fprintf(stderr, "omniteam-server: --summary-json: %s\n", problem.c_str());
      return 1;
    }
  }
  if (c.match_mode) {
    const omni::Result<omni::server::MatchRunOptions> options = match_run_options(c, link_chaos);
    if (!options) {
      std::fprintf(stderr, "omniteam-server: %s\n", options.error().message.c_str());
      return 1;
    }
    if (c.token.empty() && !options.value().inproc_agents) {
      std::fprintf(stderr, "omniteam-server: a match token is required in the environment variable OMNITEAM_TOKEN\n");
      return 1;
    }
    omni::server::MatchRunHooks hooks;
    hooks.stop = &g_stop;
    hooks.listening = print_listening;
    hooks.registered = print_registered;
    hooks.progress = [](const std::string& line) {
      std::printf("progress: %s\n", line.c_str());
      std::fflush(stdout);
    };
    hooks.inproc = omni::server::inproc_agents();
    hooks.view_ready = [](const std::string& steering, const std::string& watching) {
      std::printf("omniteam-server: live view: %s (steer: %s)\n", watching.c_str(), steering.c_str());
      std::fflush(stdout);
    };
    const omni::Result<nlohmann::json> summary = omni::server::run_match(options.value(), hooks);
    if (!summary) {
      std::fprintf(stderr, "omniteam-server: %s\n", summary.error().message.c_str());
      return 1;
    }
    const int written = report(summary.value(), /*one_line=*/true, c.summary_path);
    // Stopped by SIGINT/SIGTERM: the summary says so and when; the exit status is a shell's
    // for an interrupted program.
    return written != 0 ? written : summary.value().value("stopped", false) ? 130 : 0;
  }
  if (c.token.empty()) {
    std::fprintf(stderr, "omniteam-server: a match token is required in the environment variable OMNITEAM_TOKEN\n");
    return 1;
  }
  const omni::Result<omni::server::ScenarioRunOptions> scenario = scenario_run_options(c, link_chaos);
  if (!scenario) {
    std::fprintf(stderr, "omniteam-server: %s\n", scenario.error().message.c_str());
    return 1;
  }
  omni::server::ScenarioRunHooks hooks;
  hooks.stop = &g_stop;
  hooks.listening = print_listening;
  hooks.registered = print_registered;
  const omni::Result<nlohmann::json> summary = omni::server::run_scenario(scenario.value(), hooks);
  if (!summary) {
    std::fprintf(stderr, "omniteam-server: %s\n", summary.error().message.c_str());
    return 1;
  }
  return report(summary.value(), /*one_line=*/false, c.summary_path);
}
