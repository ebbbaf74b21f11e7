#include "core/sim_time.hpp"

#include "core/checks.hpp"

#include <cmath>
#include <string>

namespace omni {

Result<ControlPeriod> ControlPeriod::from_seconds(double seconds) {
  if (!std::isfinite(seconds) || seconds <= 0.0 || seconds > kMaxSeconds) {
    return Error{"control period " + number_text(seconds * 1000) + " ms: must be a finite number > 0 and at most " +
                 std::to_string(kMaxSeconds * 1000) + " ms"};
  }
  return ControlPeriod(seconds);
}

std::uint64_t ControlPeriod::tick_at(double time_s) const {
  if (!std::isfinite(time_s) || time_s <= 0.0) return 0;
  return static_cast<std::uint64_t>(std::llround(time_s / seconds_));
}

Result<int> ControlPeriod::steps_of(double step_s) const {
  const double ratio = seconds_ / step_s;
  if (!std::isfinite(ratio) || ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6) {
    return Error{"control period " + number_text(seconds_ * 1000) + " ms must be a whole number of physics steps (" +
                 number_text(step_s * 1000) + " ms)"};
  }
  return static_cast<int>(std::lround(ratio));
}

}  // namespace omni
