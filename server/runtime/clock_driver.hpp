#pragma once
// The two clocks (DESIGN.md "Timing"): lockstep runs ticks back to back, as fast as the
// agents answer; realtime paces ticks by the wall clock and never waits for an agent.

#include <chrono>
#include <functional>

#include "server/runtime/tick_loop.hpp"

namespace omni::server {

/// Which clock a run uses (DESIGN.md "Timing").
enum class Clock { lockstep, realtime };

/// "lockstep" / "realtime".
const char* to_string(Clock clock);

/// Runs ticks until max_sim_s, the loop finishes (its scenario, or an observer halts), or
/// *stop becomes true.
/// Returns the wall time it took [s].
double run_lockstep(TickLoop& loop, double max_sim_s, const volatile bool* stop);

/// The same, one tick per control period of wall time. Deadlines advance from the
/// previous deadline, never from "now", so a slow tick does not shift the schedule.
/// Between ticks it waits in `idle` (the hub keeps receiving answers there).
double run_realtime(TickLoop& loop, double max_sim_s, const volatile bool* stop,
                    const std::function<void(std::chrono::steady_clock::time_point)>& idle);

}  // namespace omni::server
