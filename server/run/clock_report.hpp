#pragma once
// How a run's clock went, as both summaries of omniteam-server report it (scenario and
// match mode): the wall time, the real-time factor the user waited at, and how far a paced
// run fell behind its schedule on a loaded machine.

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "server/runtime/clock_driver.hpp"

namespace omni::server {

/// Sets `wall_time_s`, `real_time_factor` (sim time / wall time) and `pace`:
/// `behind_s` and `catch_ups` (ClockRun) and `paced_real_time_factor`, sim time /
/// (wall time − behind_s): the speed the schedule kept where the machine kept up with it.
void add_clock_report(nlohmann::json& summary, const ClockRun& run, double sim_time_s);

/// A paced run that gave up more than 1 % of its wall time catching up says so (the
/// machine was too loaded for the pace asked); otherwise nothing.
std::optional<std::string> clock_warning(const ClockRun& run);

}  // namespace omni::server
