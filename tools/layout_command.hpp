#pragma once
// The `omniteam layout` sub-command: parses its options and prints the report.

#include "tools/cli_checks.hpp"

namespace omni::tools {

/// Adds `layout` to app; when it runs, its exit code is stored in *exit_code.
void add_layout_command(omni::cli::App& app, int* exit_code);

}  // namespace omni::tools
