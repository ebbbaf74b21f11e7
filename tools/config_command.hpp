#pragma once
// The `omniteam config` sub-command: `check FILE` (is it a configuration a match can be
// played with? one line naming file, line, field and value if not) and `print [FILE]`
// (the effective configuration, every default filled in, as protobuf text format).

#include "tools/cli_checks.hpp"

namespace omni::tools {

/// Adds `config` to app; when it runs, its exit code is stored in *exit_code.
void add_config_command(omni::cli::App& app, int* exit_code);

}  // namespace omni::tools
