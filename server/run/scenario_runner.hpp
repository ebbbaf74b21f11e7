#pragma once
// Runs a scripted scenario for omniteam-server: the scenario world, the UDP hub and its
// agent processes, the tick loop under either clock, and the summary (per robot: the
// link report, pose, wheel health; the waypoint arrivals; round-trip percentiles).

#include <cstdint>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "core/result.hpp"
#include "core/sim_time.hpp"
#include "server/link/agent_hub.hpp"

namespace omni::server {

struct ScenarioRunOptions {
  std::string scenario = "square";  ///< make_scenario's names
  int robots = 1;
  std::uint64_t seed = 1;
  double duration_s = 20.0;  ///< the longest sim time to run
  ControlPeriod control_period = ControlPeriod::one_millisecond();
  double register_timeout_s = 10.0;
  HubConfig hub;  ///< port, token, clock, deadlines, chaos, latency recording
};

/// What the caller of run_scenario hears and how it stops the run (as MatchRunHooks is
/// for run_match); every member may be left empty.
struct ScenarioRunHooks {
  const volatile bool* stop = nullptr;                ///< the run ends early when *stop becomes true
  std::function<void(std::uint16_t)> listening;       ///< the port, once agents can connect
  RegisteredNotice registered;                        ///< each robot as its agent registers
};

/// Errors: an unknown scenario, a hub that cannot bind, agents that do not register.
Result<nlohmann::json> run_scenario(const ScenarioRunOptions& options, const ScenarioRunHooks& hooks);

}  // namespace omni::server
