#pragma once
// `omniteam replay LOG`: summary, --at, --robot, --csv, --verify, --html, --summary-json,
// --export-ssl (replay/tools does the work).

#include "tools/cli_checks.hpp"

namespace omni::tools {

void add_replay_command(omni::cli::App& app, int* exit_code);

}  // namespace omni::tools
