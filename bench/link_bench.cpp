// The agent link with real processes: omniteam-server plus one omniteam-agent process per
// robot over UDP on loopback, physics included, at a 1 ms control period.
//
//   build/release/bench/link_bench --robots 12 --clock lockstep --duration-s 20
//   build/release/bench/link_bench --robots 12 --clock realtime --duration-s 10
//
// Reports the real-time factor (sim seconds per wall second), the CPU seconds all
// processes spent per sim second, and in realtime the round trip from sending a tick to
// taking in its answer (percentiles). Issue goals: lockstep ≥ 6× with 12 agents and ≥ 3.5×
// with 22; realtime p99 under 2 ms.
//
// In lockstep it then runs the bare exchange probe (bench/exchange_probe.hpp) with as many
// agents for as many ticks, and gives the link's real-time factor as a fraction of the
// probe's: this machine's limit, measured in the same invocation (issue #16: ≥ 90 %). The
// CPU is split into user and system (kernel) time, the server's and the agents', and what
// the link spends beyond the probe is given for each kind: where its time goes.

#include <sys/resource.h>

#include <cstdio>
#include <regex>
#include <string>

#include "tools/cli_checks.hpp"
#include <nlohmann/json.hpp>

#include "bench/exchange_probe.hpp"
#include "tools/child_process.hpp"

int main(int argc, char** argv) {
  omni::cli::App app{"link_bench: server + agent processes over UDP"};
  int robots = 12;
  std::string clock = "lockstep";
  double duration_s = 20.0;
  std::string server_binary = OMNITEAM_SERVER;
  std::string agent_binary = OMNITEAM_AGENT;
  app.add_option("--robots", robots)->check(omni::cli::range(1, 32));
  app.add_option("--clock", clock)->check(omni::cli::is_member({"lockstep", "realtime"}));
  app.add_option("--duration-s", duration_s);
  int spin_us = 0;
  app.add_option("--spin-us", spin_us, "passed to the server");
  std::string scheduling = "batch";
  app.add_option("--agent-scheduling", scheduling,
                 "normal or batch (SCHED_BATCH), for the agent processes and the probe's (as omniteam match's default)")
      ->check(omni::cli::is_member({"normal", "batch"}));
  if (int code = 0; !app.parse(argc, argv, "link_bench", &code)) return code;
  const bool batch = scheduling == "batch";

  const std::string token = "bench";
  const std::vector<std::string> secret = {"OMNITEAM_TOKEN=" + token};
  omni::tools::ChildProcess server({server_binary, "--robots", std::to_string(robots), "--scenario",
                                    "idle", "--clock", clock, "--duration-s", std::to_string(duration_s),
                                    "--measure-latency", "--spin-us", std::to_string(spin_us)},
                                   "bench_server", secret);
  if (!server.wait_for_output("listening on", 10.0)) {
    std::fprintf(stderr, "server did not start: %s\n", server.errors().c_str());
    return 1;
  }
  std::smatch match;
  const std::string first = server.output();
  std::regex_search(first, match, std::regex("127\\.0\\.0\\.1:([0-9]+)"));
  const std::string endpoint = "127.0.0.1:" + match[1].str();
  std::vector<std::unique_ptr<omni::tools::ChildProcess>> agents;
  const int blue = (robots + 1) / 2;
  for (int i = 0; i < robots; ++i) {
    agents.push_back(std::make_unique<omni::tools::ChildProcess>(
        std::vector<std::string>{agent_binary, "--server", endpoint, "--team", i < blue ? "blue" : "yellow", "--robot",
                                 std::to_string(i < blue ? i : i - blue)},
        "bench_agent_" + std::to_string(i), secret,
        batch ? omni::tools::Scheduling::batch : omni::tools::Scheduling::normal));
  }
  if (server.wait(duration_s * 3 + 60) != 0) {
    std::fprintf(stderr, "server failed: %s\n", server.errors().c_str());
    return 1;
  }
  // The children's CPU so far is the server's alone (the agents are reaped after it).
  const omni::bench::CpuTimes server_cpu = omni::bench::cpu_times(RUSAGE_CHILDREN);
  for (auto& agent : agents) agent->wait(5.0);
  const omni::bench::CpuTimes link_cpu = omni::bench::cpu_times(RUSAGE_CHILDREN);
  const double cpu_s = link_cpu.user_s + link_cpu.system_s;

  const std::string out = server.output();
  const nlohmann::json summary = nlohmann::json::parse(out.substr(out.find('{')));
  std::uint64_t missing = 0;
  for (const auto& robot : summary["robots"]) missing += robot["missing"].get<std::uint64_t>();
  const double sim_s = summary["sim_time_s"].get<double>();
  std::printf("robots %d, clock %s: sim %.1f s in %.2f s wall, real-time factor %.2f, %.3f CPU-s per sim-s, "
              "%llu missed answers",
              robots, clock.c_str(), sim_s, summary["wall_time_s"].get<double>(),
              summary["real_time_factor"].get<double>(), cpu_s / sim_s, static_cast<unsigned long long>(missing));
  if (summary.contains("latency_ms")) {
    std::printf(", round trip p50 %.3f ms, p99 %.3f ms, max %.3f ms", summary["latency_ms"]["p50"].get<double>(),
                summary["latency_ms"]["p99"].get<double>(), summary["latency_ms"]["max"].get<double>());
  }
  std::printf("\n");
  std::printf("CPU-s per sim-s: user %.3f, system %.3f (the server %.3f + %.3f, the agents %.3f + %.3f)\n",
              link_cpu.user_s / sim_s, link_cpu.system_s / sim_s, server_cpu.user_s / sim_s, server_cpu.system_s / sim_s,
              (link_cpu.user_s - server_cpu.user_s) / sim_s, (link_cpu.system_s - server_cpu.system_s) / sim_s);
  if (clock == "lockstep") {
    omni::bench::ExchangeProbeOptions probe;
    probe.agents = robots;
    probe.ticks = static_cast<std::uint64_t>(sim_s / probe.control_period_s + 0.5);
    probe.batch_agents = batch;
    const auto limit = omni::bench::run_exchange_probe(probe);
    if (!limit) {
      std::fprintf(stderr, "%s\n", limit.error().message.c_str());
      return 1;
    }
    const omni::bench::ExchangeProbeResult& bare = limit.value();
    std::printf("%s\nthe link at %.0f %% of the bare probe, its CPU beyond the probe's: user %+.3f, system %+.3f "
                "CPU-s per sim-s\n",
                omni::bench::describe(bare, robots).c_str(),
                100.0 * summary["real_time_factor"].get<double>() / bare.real_time_factor(),
                link_cpu.user_s / sim_s - bare.per_sim_s(bare.user_s), link_cpu.system_s / sim_s - bare.per_sim_s(bare.system_s));
  }
  return 0;
}
