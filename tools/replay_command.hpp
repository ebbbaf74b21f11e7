#pragma once
// `omniteam replay LOG`: summary, --at, --robot, --csv, --verify, --html, --summary-json,
// --export-ssl (replay/tools does the work).

#include <CLI/CLI.hpp>

namespace omni::tools {

void add_replay_command(CLI::App& app, int* exit_code);

}  // namespace omni::tools
