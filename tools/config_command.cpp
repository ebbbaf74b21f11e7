#include "tools/config_command.hpp"

#include <iostream>
#include <memory>
#include <string>

#include "server/config/match_config.hpp"

namespace omni::tools {
namespace {

// The file's configuration, or an empty one (every field its default).
Result<server::LoadedConfig> load(const std::string& path) {
  if (path.empty()) return server::LoadedConfig{};
  return server::read_match_config(path);
}

int check(const std::string& path) {
  const Result<server::LoadedConfig> loaded = load(path);
  if (!loaded) {
    std::cerr << "omniteam config check: " << loaded.error().message << "\n";
    return 1;
  }
  const Result<server::MatchRunOptions> options = server::match_run_options(loaded.value());
  if (!options) {
    std::cerr << "omniteam config check: " << options.error().message << "\n";
    return 1;
  }
  const server::MatchRunOptions& o = options.value();
  std::cout << path << ": a " << o.match.robots_per_team << " v " << o.match.robots_per_team << " match, "
            << o.match.blue << " against " << o.match.yellow << "; it can be played\n";
  return 0;
}

int print(const std::string& path) {
  const Result<server::LoadedConfig> loaded = load(path);
  if (!loaded) {
    std::cerr << "omniteam config print: " << loaded.error().message << "\n";
    return 1;
  }
  // Printed only if it can be played: a configuration that cannot is not "effective".
  if (Result<server::MatchRunOptions> options = server::match_run_options(loaded.value()); !options) {
    std::cerr << "omniteam config print: " << options.error().message << "\n";
    return 1;
  }
  std::cout << server::to_text(server::effective_match_config(loaded.value().config));
  return 0;
}

}  // namespace

void add_config_command(omni::cli::App& app, int* exit_code) {
  omni::cli::App* command = app.add_subcommand("config", "Check a match configuration file, or print the effective one");
  command->require_subcommand(1);
  auto check_path = std::make_shared<std::string>();
  omni::cli::App* check_command = command->add_subcommand("check", "Check FILE: can a match be played with it?");
  check_command->add_option("file", *check_path, "The configuration (protobuf text format)")->required();
  check_command->callback([check_path, exit_code] { *exit_code = check(*check_path); });
  auto print_path = std::make_shared<std::string>();
  omni::cli::App* print_command =
      command->add_subcommand("print", "Print the effective configuration of FILE (or the defaults), every field filled in");
  print_command->add_option("file", *print_path, "The configuration (protobuf text format); none: the defaults");
  print_command->callback([print_path, exit_code] { *exit_code = print(*print_path); });
}

}  // namespace omni::tools
