// `omniteam`: the command-line front end. Sub-commands live in tools/*_command.cpp.
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "proto/protobuf_log.hpp"
#include "tools/cli_checks.hpp"
#include "tools/config_command.hpp"
#include "tools/layout_command.hpp"
#include "tools/match_command.hpp"
#include "tools/replay_command.hpp"

int main(int argc, char** argv) {
  omni::proto::count_protobuf_log_messages();  // log files are outside input: never a line per record
  CLI::App app{"omniteam: a team server for omni-wheel robot soccer"};
  app.require_subcommand(1);
  int exit_code = 0;
  omni::tools::add_config_command(app, &exit_code);
  omni::tools::add_layout_command(app, &exit_code);
  omni::tools::add_match_command(app, &exit_code);
  omni::tools::add_replay_command(app, &exit_code);
  try {
    if (int code = 0; !omni::tools::parse_command_line(app, argc, argv, "omniteam", &code)) return code;
  } catch (const std::exception& error) {
    std::cerr << "omniteam: " << error.what() << "\n";
    return 1;
  }
  return exit_code;
}
