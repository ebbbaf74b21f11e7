#include "tools/front_end.hpp"

#include <exception>
#include <iostream>
#include <string>

#include "proto/protobuf_log.hpp"
#include "tools/cli_checks.hpp"
#include "tools/config_command.hpp"
#include "tools/layout_command.hpp"
#include "tools/match_command.hpp"
#include "tools/replay_command.hpp"

namespace omni::tools {

int omniteam_main(int argc, char** argv) {
  proto::count_protobuf_log_messages();  // log files are outside input: never a line per record
  omni::cli::App app{"omniteam: a team server for omni-wheel robot soccer"};
  app.require_subcommand(1);
  int exit_code = 0;
  add_config_command(app, &exit_code);
  add_layout_command(app, &exit_code);
  add_match_command(app, &exit_code);
  add_replay_command(app, &exit_code);
  // A first word that names no sub-command (a typo): CLI11 would only say that one is
  // required. Say which word, and which there are.
  if (argc >= 2 && argv[1][0] != '-') {
    const std::string word = argv[1];
    bool known = false;
    std::string names;
    for (const std::string& name : app.subcommand_names()) {
      known = known || name == word;
      names += (names.empty() ? "" : ", ") + name;
    }
    if (!known) {
      std::cerr << "omniteam: '" << word << "' is not a sub-command (" << names << "; see omniteam --help)\n";
      return 1;
    }
  }
  try {
    if (int code = 0; !app.parse(argc, argv, "omniteam", &code)) return code;
  } catch (const std::exception& error) {
    std::cerr << "omniteam: " << error.what() << "\n";
    return 1;
  }
  return exit_code;
}

}  // namespace omni::tools
