#include "server/runtime/clock_driver.hpp"

#include <chrono>
#include <cmath>
#include <thread>

namespace omni::server {
namespace {

using SteadyClock = std::chrono::steady_clock;

double seconds_since(SteadyClock::time_point start) {
  return std::chrono::duration<double>(SteadyClock::now() - start).count();
}

}  // namespace

const char* to_string(Clock clock) { return clock == Clock::lockstep ? "lockstep" : "realtime"; }

double run_lockstep(TickLoop& loop, double max_sim_s, const volatile bool* stop) {
  const auto start = SteadyClock::now();
  const std::uint64_t ticks = loop.config().control_period.ticks_in(max_sim_s);
  while (loop.control_tick() < ticks && !loop.finished() && !(stop != nullptr && *stop)) loop.tick();
  return seconds_since(start);
}

double run_realtime(TickLoop& loop, double max_sim_s, const volatile bool* stop,
                    const std::function<void(std::chrono::steady_clock::time_point)>& idle) {
  const auto start = SteadyClock::now();
  const auto period = std::chrono::duration_cast<SteadyClock::duration>(
      std::chrono::duration<double>(loop.config().control_period.seconds()));
  auto deadline = start;
  const std::uint64_t ticks = loop.config().control_period.ticks_in(max_sim_s);
  while (loop.control_tick() < ticks && !loop.finished() && !(stop != nullptr && *stop)) {
    loop.tick();
    deadline += period;
    // If we fell behind by more than a few ticks, skip ahead rather than burst.
    if (SteadyClock::now() - deadline > 5 * period) deadline = SteadyClock::now();
    if (idle) {
      idle(deadline);
    } else {
      std::this_thread::sleep_until(deadline);
    }
  }
  return seconds_since(start);
}

}  // namespace omni::server
