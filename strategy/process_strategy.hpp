#pragma once
// An external plug-in in its own process (issue #10, defect 6): the server never loads a
// plug-in into itself. `omniteam-strategy-host PLUGIN` loads the library and answers one
// request per strategy tick over a socket pair; the server waits for each answer up to a
// deadline. A crash, abort, hang or runaway allocation in the plug-in ends only that
// process: the tick throws, and the StrategyHost turns that into a safe stop for the team
// and an error event. The team then stays stopped (the process is not restarted: a
// plug-in that crashed once would only crash again, and the match must stay deterministic).

#include <memory>
#include <string>

#include "core/result.hpp"
#include "strategy/strategy.hpp"

namespace omni::strategy {

struct ProcessStrategyOptions {
  std::string host_binary;        ///< empty: omniteam-strategy-host next to the running executable
  double start_deadline_s = 10.0; ///< the host must have loaded the plug-in by then
  double tick_deadline_s = 0.5;   ///< each tick's answer (wall time), so Ctrl-C is always seen within a second
  std::size_t memory_limit_bytes = std::size_t{2} << 30;  ///< the host's address-space limit (not under sanitizers)
};

/// Starts the host process for the plug-in at `plugin_path` (a path the user named) and
/// waits until it has loaded it. Errors: the host cannot be found or started, or the
/// plug-in cannot be loaded (the loader's message: cannot be opened, no entry point,
/// wrong ABI version).
Result<std::unique_ptr<Strategy>> start_plugin_process(const std::string& plugin_path,
                                                       const ProcessStrategyOptions& options = {});

}  // namespace omni::strategy
