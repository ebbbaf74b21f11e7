#pragma once
// The clock policy (DESIGN.md "Timing"), in one place: which clock a run uses and how a
// lockstep tick waits for its answers. Lockstep runs ticks back to back, each waiting (up
// to a deadline) for every agent's answer; realtime paces ticks by the wall clock and
// never waits for an agent. The links read the waiting rules from here; run_clock paces.

#include <chrono>
#include <cstdint>

#include "core/result.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::server {

/// Which clock a run uses (DESIGN.md "Timing").
enum class Clock { lockstep, realtime };

/// "lockstep" / "realtime".
const char* to_string(Clock clock);

/// The agents' server-silence limit (robot_agent's ClientConfig::server_silence_s): the
/// lockstep deadline must stay well under it.
inline constexpr double kAgentSilenceLimitS = 1.0;

/// One validated value: the clock and, for lockstep, how a tick waits for its answers.
/// The UDP hub applies the waiting rules; the health monitor's missed-in-a-row rule and
/// the recorder's lost-answer runs follow from the same value.
struct ClockPolicy {
  Clock clock = Clock::lockstep;
  /// Lockstep: wall time to wait for all answers to one tick. At most half the agents'
  /// silence limit, so that waiting for one agent never silences the others.
  double deadline_s = 0.5;
  /// Lockstep: after this many missed deadlines in a row the link stops waiting for that
  /// agent (and stops sending to it); the match takes its robot out.
  int max_consecutive_missed = 3;
  /// Lockstep: an agent every one of whose answers (at least 2) in a window of
  /// slow_window_s of wall time took longer than this is not waited for any more either
  /// (an agent that answers every tick just under the deadline would otherwise make the
  /// match crawl). The fastest answer decides, so one slow start-up answer does not.
  double slow_answer_budget_s = 0.05;
  double slow_window_s = 1.0;
  /// Lockstep: a tick still unanswered after this long is sent again, then after twice as
  /// long, and so on (at most 8 times as long) until the deadline; an agent answers a
  /// repeated tick with the answer it already gave, so a lost datagram costs
  /// milliseconds, not a deadline.
  double retransmit_after_s = 0.005;
  /// Lockstep: poll without sleeping this long for answers before blocking [µs].
  int spin_us = 0;

  bool waits_for_answers() const { return clock == Clock::lockstep; }
  /// Control ticks in a row without an answer from a robot that make a lost-answers run:
  /// 1 in lockstep (every tick waits for its answer); realtime takes answers as they come,
  /// so one arriving a tick or two late is normal, and 10 in a row is a lost run.
  int lost_run_ticks() const { return waits_for_answers() ? 1 : 10; }
  /// Errors name the value that is wrong and its limits.
  Status check() const;
};

/// How fast a run goes, read before every tick; it may change while the run goes (on the
/// tick thread: the simulation protocol's simulation_speed, the live view's controls).
/// None of it changes what the run computes — only when, in wall time.
struct ClockPace {
  static constexpr double kMin = 0.05;
  static constexpr double kMax = 10.0;
  /// Sim seconds per wall second (kMin … kMax) of a paced run: realtime always; lockstep
  /// only when not flat_out.
  double speed = 1.0;
  /// Lockstep: ticks back to back, as fast as the agents answer (the default); false: paced
  /// by the wall clock at `speed`, as realtime is (the live view's 1× and ¼×). Realtime
  /// ignores it.
  bool flat_out = true;
  /// Held: no tick runs (the live view's pause); the agents are kept from hearing silence
  /// (AgentLink::keep_alive). Only a run with a PaceControl can be held.
  bool paused = false;
  /// While paused: ticks still to run (a single step), then held again.
  std::uint64_t step_ticks = 0;
};

/// What changes a run's pace while it goes (the live view), on the tick thread: asked
/// before every tick and, while the run is held, every kHoldPollS.
class PaceControl {
 public:
  static constexpr double kHoldPollS = 0.02;
  virtual ~PaceControl() = default;
  virtual void update(ClockPace& pace) = 0;
};

/// What a run of the clock took. A paced run that falls more than a few periods behind its
/// schedule (a tick, or the wake-up after it, late by more than 5 periods: a loaded machine)
/// moves its schedule up to "now" rather than burst to catch up; the wall time given up that
/// way is behind_s, over catch_ups such moves. So the paced run's own speed is
/// sim time / (wall_s − behind_s), whatever the machine; wall_s / real-time factor
/// is what the user waited.
struct ClockRun {
  double wall_s = 0.0;
  double behind_s = 0.0;
  std::uint64_t catch_ups = 0;
};

/// Runs ticks under `policy` until max_sim_s, the loop finishes (its scenario, or an
/// observer halts), or *stop becomes true. Lockstep: back to back (or paced, see
/// ClockPace::flat_out). Realtime: one tick per control period of wall time (divided by
/// the pace's speed); deadlines advance from the previous deadline, never from "now", so a
/// slow tick does not shift the schedule, and between ticks the loop's link waits in
/// AgentLink::idle_until (a sleep: the hub takes in the answers that came meanwhile at the
/// next tick). After a hold the schedule starts again from the moment it ends.
/// Returns the wall time it took and how far it fell behind (ClockRun). pace (null:
/// realtime at 1, lockstep flat out): how fast; control (null: none) may change it.
ClockRun run_clock(TickLoop& loop, const ClockPolicy& policy, double max_sim_s, const volatile bool* stop,
                 ClockPace* pace = nullptr, PaceControl* control = nullptr);

}  // namespace omni::server
