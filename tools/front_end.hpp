#pragma once
// The `omniteam` front end as a function: main.cpp calls it. Its sub-commands live in
// tools/*_command.cpp. CLI11 is header-only and costs several seconds of compile time in
// every translation unit that includes it: this header keeps it out of main.cpp.

namespace omni::tools {

/// Parses the command line, runs the sub-command it names and returns the exit code.
int omniteam_main(int argc, char** argv);

}  // namespace omni::tools
