#include "server/runtime/clock_driver.hpp"

#include "core/checks.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

namespace omni::server {
namespace {

using SteadyClock = std::chrono::steady_clock;

double seconds_since(SteadyClock::time_point start) {
  return std::chrono::duration<double>(SteadyClock::now() - start).count();
}

bool positive(double value) { return std::isfinite(value) && value > 0.0; }

std::string ms(double seconds) { return number_text(seconds * 1000) + " ms"; }

void run_lockstep(TickLoop& loop, std::uint64_t ticks, const volatile bool* stop) {
  while (loop.control_tick() < ticks && !loop.finished() && !(stop != nullptr && *stop)) loop.tick();
}

void run_realtime(TickLoop& loop, std::uint64_t ticks, const volatile bool* stop, const ClockPace* pace) {
  const double period_s = loop.config().control_period.seconds();
  auto deadline = SteadyClock::now();
  while (loop.control_tick() < ticks && !loop.finished() && !(stop != nullptr && *stop)) {
    loop.tick();
    // The pace as it is now (the tick may have changed it), within its bounds.
    const double speed = pace == nullptr ? 1.0 : std::clamp(pace->speed, ClockPace::kMin, ClockPace::kMax);
    const auto period = std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(period_s / speed));
    deadline += period;
    // If we fell behind by more than a few ticks, skip ahead rather than burst.
    if (SteadyClock::now() - deadline > 5 * period) deadline = SteadyClock::now();
    loop.link().idle_until(deadline);
  }
}

}  // namespace

const char* to_string(Clock clock) { return clock == Clock::lockstep ? "lockstep" : "realtime"; }

Status ClockPolicy::check() const {
  if (!positive(deadline_s) || deadline_s > kAgentSilenceLimitS / 2) {
    return Error{"clock: the lockstep deadline must be > 0 and at most " + ms(kAgentSilenceLimitS / 2) +
                 " (half the agents' server-silence limit), not " + ms(deadline_s)};
  }
  if (max_consecutive_missed < 1) {
    return Error{"clock: max_consecutive_missed must be >= 1, not " + std::to_string(max_consecutive_missed)};
  }
  if (!positive(slow_answer_budget_s) || !positive(slow_window_s)) {
    return Error{"clock: the slow-answer budget and its window must be > 0 s"};
  }
  if (!positive(retransmit_after_s)) return Error{"clock: the retransmission interval must be > 0 s"};
  if (spin_us < 0) return Error{"clock: the spin time must be >= 0 µs, not " + std::to_string(spin_us)};
  return {};
}

double run_clock(TickLoop& loop, const ClockPolicy& policy, double max_sim_s, const volatile bool* stop,
                 const ClockPace* pace) {
  const auto start = SteadyClock::now();
  const std::uint64_t ticks = loop.config().control_period.ticks_in(max_sim_s);
  if (policy.clock == Clock::lockstep) {
    run_lockstep(loop, ticks, stop);
  } else {
    run_realtime(loop, ticks, stop, pace);
  }
  return seconds_since(start);
}

}  // namespace omni::server
