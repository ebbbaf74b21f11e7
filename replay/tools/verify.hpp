#pragma once
// Re-simulation (DESIGN.md "Match logs"): rebuild the match from the log's header, run
// the server's own match runtime (world, referee, monitor, strategies, tick loop) with the
// recorded agent outputs in place of live agents, and compare every recorded frame's
// state hash with the re-simulated world's. The first difference is reported with the
// body that differs most and its values.

#include <string>

#include "core/result.hpp"

namespace omni::replay {

struct VerifyReport {
  bool matches = false;
  std::uint64_t frames_checked = 0;
  std::uint64_t frames_in_log = 0;
  double sim_time_s = 0;
  std::string divergence;  ///< when !matches: time, body and values
  std::string note;        ///< where the log ended, if it was cut short
};

/// Plug-in libraries the user names for a re-simulation. A log is data: the plug-in path
/// in its header is never loaded; a team that played a plug-in is re-simulated only with
/// the library the user names here.
struct VerifyPlugins {
  std::string blue;    ///< path, or empty
  std::string yellow;  ///< path, or empty
};

/// Errors: the log cannot be read or re-built (an SSL log, an unknown strategy, a plug-in
/// team without a plug-in named in `plugins`, a plug-in named for a built-in team).
Result<VerifyReport> verify_log(const std::string& path, const VerifyPlugins& plugins = {});

}  // namespace omni::replay
