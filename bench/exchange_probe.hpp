#pragma once
// The bare exchange probe (issue #16): this machine's limit for a lockstep link with one
// process per robot. A server sends one UDP datagram to each of N agent processes per
// tick (sendmmsg, as the hub does) and waits until every agent has answered with one
// datagram (recvmmsg, MSG_WAITFORONE, as the hub does); the agents do nothing else —
// no protobuf, no authentication, no firmware, no physics. What a match with agent
// processes reaches is then stated as a fraction of what the probe reaches in the same run.
//
// The agents are forked children of the caller: each has its own socket on 127.0.0.1,
// dies with its parent (PR_SET_PDEATHSIG), ends on a stop datagram or after a second of
// silence, and is reaped before run_exchange_probe() returns (only the pids it forked are
// ever signalled). Call it from a single-threaded process.

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/result.hpp"

namespace omni::bench {

struct ExchangeProbeOptions {
  int agents = 12;
  std::uint64_t ticks = 10000;
  /// Bytes per datagram; the defaults are the real link's sizes (a ControlTick with the
  /// authentication trailer, 171–199 bytes on loopback; a WheelOutput with its trailer, 112–114).
  std::size_t request_bytes = 192;
  std::size_t answer_bytes = 112;
  /// A tick whose answers are not all in after this long is counted as missing answers.
  double answer_timeout_s = 0.5;
  /// Simulated time per tick, for the real-time factor [s].
  double control_period_s = 0.001;
  /// The agents under SCHED_BATCH (as `omniteam match --agent-scheduling batch` runs
  /// its agents), else SCHED_OTHER.
  bool batch_agents = false;
};

struct ExchangeProbeResult {
  std::uint64_t ticks = 0;
  std::uint64_t answers = 0;  ///< answers to the tick they were sent for
  std::uint64_t missing = 0;  ///< answers that did not arrive within answer_timeout_s
  double wall_s = 0.0;        ///< the ticks alone (not the agents' start and end)
  double cpu_s = 0.0;         ///< user + system time of the probe and its agents, whole run
  double user_s = 0.0;        ///< of which user time…
  double system_s = 0.0;      ///< …and system (kernel) time
  double control_period_s = 0.001;

  double real_time_factor() const { return wall_s > 0.0 ? static_cast<double>(ticks) * control_period_s / wall_s : 0.0; }
  double cpu_per_sim_s() const { return per_sim_s(cpu_s); }
  /// Seconds (of CPU) per simulated second.
  double per_sim_s(double seconds) const {
    const double sim_s = static_cast<double>(ticks) * control_period_s;
    return sim_s > 0.0 ? seconds / sim_s : 0.0;
  }
};

/// User and system (kernel) CPU seconds, as getrusage(2) gives them.
struct CpuTimes {
  double user_s = 0.0;
  double system_s = 0.0;
};
/// getrusage(who): RUSAGE_SELF, or RUSAGE_CHILDREN (the children reaped so far). The probe
/// measures itself by it, and match_bench and link_bench their matches and links, so the
/// figures they set side by side are taken the same way.
CpuTimes cpu_times(int who);

/// Checks the options (what is wrong, by name) without starting anything.
Status validate(const ExchangeProbeOptions& options);

/// Runs the probe; an error names what failed (a socket, a fork, an agent that never said hello).
Result<ExchangeProbeResult> run_exchange_probe(const ExchangeProbeOptions& options);

/// One line: ticks, wall time, real-time factor, CPU per simulated second (user and system),
/// missing answers.
std::string describe(const ExchangeProbeResult& result, int agents);

}  // namespace omni::bench
