#include "server/runtime/clock_driver.hpp"

#include "core/checks.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>

namespace omni::server {
namespace {

using SteadyClock = std::chrono::steady_clock;

double seconds_since(SteadyClock::time_point start) {
  return std::chrono::duration<double>(SteadyClock::now() - start).count();
}

bool positive(double value) { return std::isfinite(value) && value > 0.0; }

std::string ms(double seconds) { return number_text(seconds * 1000) + " ms"; }

bool stopped(const volatile bool* stop) { return stop != nullptr && *stop; }

// The plain lockstep run: nothing can change its pace.
void run_flat_out(TickLoop& loop, std::uint64_t ticks, const volatile bool* stop) {
  while (loop.control_tick() < ticks && !loop.finished() && !stopped(stop)) loop.tick();
}

// Held until the control lets go (or asks for a step), keeping the agents alive.
void hold(TickLoop& loop, ClockPace& pace, PaceControl& control, const volatile bool* stop) {
  const auto poll = std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(PaceControl::kHoldPollS));
  while (pace.paused && pace.step_ticks == 0 && !stopped(stop)) {
    loop.link().keep_alive();
    std::this_thread::sleep_for(poll);
    control.update(pace);
  }
}

void run_paced(TickLoop& loop, std::uint64_t ticks, const volatile bool* stop, bool lockstep, ClockPace& pace,
               PaceControl* control, ClockRun& run) {
  const double period_s = loop.config().control_period.seconds();
  auto deadline = SteadyClock::now();
  bool was_paced = false;
  while (loop.control_tick() < ticks && !loop.finished() && !stopped(stop)) {
    if (control != nullptr) {
      control->update(pace);
      if (pace.paused && pace.step_ticks == 0) {
        hold(loop, pace, *control, stop);
        was_paced = false;  // the schedule starts again from now
        continue;
      }
    }
    loop.tick();
    if (pace.paused && pace.step_ticks > 0) --pace.step_ticks;
    if (lockstep && pace.flat_out) {
      was_paced = false;
      continue;
    }
    // The pace as it is now (the tick may have changed it), within its bounds.
    const double speed = std::clamp(pace.speed, ClockPace::kMin, ClockPace::kMax);
    const auto period = std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(period_s / speed));
    if (!was_paced) deadline = SteadyClock::now();
    was_paced = true;
    deadline += period;
    // If we fell behind by more than a few ticks, skip ahead rather than burst (and say so).
    const auto now = SteadyClock::now();
    if (now - deadline > 5 * period) {
      run.behind_s += std::chrono::duration<double>(now - deadline).count();
      ++run.catch_ups;
      deadline = now;
    }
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

ClockRun run_clock(TickLoop& loop, const ClockPolicy& policy, double max_sim_s, const volatile bool* stop, ClockPace* pace,
                   PaceControl* control) {
  const auto start = SteadyClock::now();
  ClockRun run;
  const std::uint64_t ticks = loop.config().control_period.ticks_in(max_sim_s);
  const bool lockstep = policy.clock == Clock::lockstep;
  ClockPace fixed;
  if (lockstep && control == nullptr && (pace == nullptr || pace->flat_out)) {
    run_flat_out(loop, ticks, stop);
  } else {
    run_paced(loop, ticks, stop, lockstep, pace != nullptr ? *pace : fixed, control, run);
  }
  run.wall_s = seconds_since(start);
  return run;
}

}  // namespace omni::server
