#include "server/run/clock_report.hpp"

#include <cstdio>

namespace omni::server {

void add_clock_report(nlohmann::json& summary, const ClockRun& run, double sim_time_s) {
  const double paced_s = run.wall_s - run.behind_s;
  summary["wall_time_s"] = run.wall_s;
  summary["real_time_factor"] = run.wall_s > 0 ? sim_time_s / run.wall_s : 0.0;
  summary["pace"] = {{"behind_s", run.behind_s},
                     {"catch_ups", run.catch_ups},
                     {"paced_real_time_factor", paced_s > 0 ? sim_time_s / paced_s : 0.0}};
}

std::optional<std::string> clock_warning(const ClockRun& run) {
  if (run.catch_ups == 0 || run.behind_s <= 0.01 * run.wall_s) return std::nullopt;
  char text[200];
  std::snprintf(text, sizeof text,
                "the clock fell behind its pace %llu times and gave up %.2f s of %.2f s wall time catching up: "
                "the machine may be too loaded for this speed",
                static_cast<unsigned long long>(run.catch_ups), run.behind_s, run.wall_s);
  return std::string(text);
}

}  // namespace omni::server
