// The bare exchange probe on its own: this machine's limit for a lockstep link with one
// process per robot (one datagram each way per agent per tick, nothing else).
//
//   build/release/bin/exchange_probe --agents 12 --duration-s 20
//   build/release/bin/exchange_probe --agents 22 --duration-s 20 --control-period-ms 2
//
// match_bench and link_bench run the same probe in the same invocation and give their
// figures as a fraction of it.

#include <cstdio>

#include "tools/cli_checks.hpp"

#include "bench/exchange_probe.hpp"

int main(int argc, char** argv) {
  omni::cli::App app{"exchange_probe: one UDP datagram each way per agent process per tick, nothing else"};
  omni::bench::ExchangeProbeOptions options;
  double duration_s = 20.0;
  int period_ms = 1;
  app.add_option("--agents", options.agents, "Agent processes")->check(omni::cli::range(1, 256));
  app.add_option("--duration-s", duration_s, "Simulated seconds to exchange")->check(omni::cli::range(0.001, 3600.0));
  app.add_option("--control-period-ms", period_ms, "Simulated time per tick [ms]")->check(omni::cli::range(1, 100));
  app.add_option("--request-bytes", options.request_bytes, "Bytes per tick datagram")->check(omni::cli::range(8, 65507));
  app.add_option("--answer-bytes", options.answer_bytes, "Bytes per answer datagram")->check(omni::cli::range(8, 65507));
  app.add_flag("--batch-agents", options.batch_agents, "The agents under SCHED_BATCH (else SCHED_OTHER)");
  if (int code = 0; !app.parse(argc, argv, "exchange_probe", &code)) return code;
  options.control_period_s = 1e-3 * period_ms;
  options.ticks = static_cast<std::uint64_t>(duration_s / options.control_period_s + 0.5);
  if (options.ticks == 0) options.ticks = 1;
  const auto result = omni::bench::run_exchange_probe(options);
  if (!result) {
    std::fprintf(stderr, "%s\n", result.error().message.c_str());
    return 1;
  }
  std::printf("%s\n", omni::bench::describe(result.value(), options.agents).c_str());
  return 0;
}
