#pragma once
// The `omniteam match` sub-command: one command that runs a game.

#include "tools/cli_checks.hpp"

namespace omni::tools {

/// Adds `match` to app; when it runs, its exit code is stored in *exit_code.
void add_match_command(omni::cli::App& app, int* exit_code);

}  // namespace omni::tools
