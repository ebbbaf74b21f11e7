#pragma once
// Sim time as the server counts it: whole control ticks of one validated control period.
// Every conversion between ticks and seconds happens here, with one rounding rule
// (nearest tick), so the tick loop, the clocks, the recorder and verify agree on which
// tick a time belongs to.

#include <cstdint>

#include "core/result.hpp"

namespace omni {

class ControlPeriod {
 public:
  /// The longest period accepted: a slower loop is no longer closed-loop motor control.
  static constexpr double kMaxSeconds = 0.1;

  /// Errors: not a finite number, ≤ 0, or longer than kMaxSeconds.
  static Result<ControlPeriod> from_seconds(double seconds);
  /// The default: 1 ms (a 1 kHz motor control loop).
  static ControlPeriod one_millisecond() { return ControlPeriod(0.001); }

  double seconds() const { return seconds_; }
  /// The tick nearest to sim time `time_s` (0 for times ≤ 0 or not finite).
  std::uint64_t tick_at(double time_s) const;
  /// Sim time at the start of control tick `tick` [s].
  double time_at(std::uint64_t tick) const { return static_cast<double>(tick) * seconds_; }
  /// Whole ticks in `duration_s`, rounded to the nearest (0 for durations ≤ 0).
  std::uint64_t ticks_in(double duration_s) const { return tick_at(duration_s); }
  /// How many physics steps of `step_s` make one period. Errors: the period is not a
  /// whole number (≥ 1) of steps.
  Result<int> steps_of(double step_s) const;

  friend bool operator==(ControlPeriod a, ControlPeriod b) { return a.seconds_ == b.seconds_; }

 private:
  explicit ControlPeriod(double seconds) : seconds_(seconds) {}
  double seconds_;
};

}  // namespace omni
