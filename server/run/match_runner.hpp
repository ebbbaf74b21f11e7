#pragma once
// Runs a whole match for omniteam-server: world, faults, agents (UDP processes or in
// process), the tick loop under either clock, progress lines, and the summary.

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/result.hpp"
#include "server/match/match_setup.hpp"
#include "server/runtime/agent_link.hpp"

namespace omni::server {

/// What a run reports to, and how it is stopped.
struct MatchRunHooks {
  const volatile bool* stop = nullptr;                     ///< the run ends when *stop becomes true
  std::function<void(std::uint16_t)> listening;            ///< the port, once agents can connect (process agents)
  RegisteredNotice registered;                             ///< each robot as its agent registers (process agents)
  std::function<void(const std::string&)> progress;        ///< one line per progress interval
  InprocLinkFactory inproc;                                ///< needed for options.inproc_agents: server::inproc_agents()
  /// The live view is served (options.view): the link that steers (it holds the match's
  /// steering token) and the one that only watches.
  std::function<void(const std::string& steering_link, const std::string& watching_link)> view_ready;

  /// No stop, no listening or progress: in-process agents from `factory`.
  static MatchRunHooks in_process(InprocLinkFactory factory) {
    MatchRunHooks hooks;
    hooks.inproc = std::move(factory);
    return hooks;
  }
};

/// Runs the match; `listening` is called with the port once agents can connect (process
/// agents only); `progress` gets one line per progress interval. The summary has at least
/// score, sim_time_s, wall_time_s, real_time_factor, goals, robots (with health_events),
/// events, state_hash (and log with the log's path and size when one was written).
/// With a log path, a log that cannot be written stops the match: the error says why
/// and what the log holds.
/// In-process agents need hooks.inproc (else an error says so).
Result<nlohmann::json> run_match(const MatchRunOptions& options, const MatchRunHooks& hooks);

}  // namespace omni::server
