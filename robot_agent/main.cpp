// omniteam-agent: one robot's firmware as its own process.
//   OMNITEAM_TOKEN=T omniteam-agent --server 127.0.0.1:PORT --team blue --robot 3
// Every option can also come from the environment: OMNITEAM_SERVER, OMNITEAM_TEAM,
// OMNITEAM_ROBOT. The match token is a secret and comes from OMNITEAM_TOKEN only (a
// command line is readable by every local user in /proc/PID/cmdline).
#include <cstdlib>
#include <iostream>

#include "proto/protobuf_log.hpp"
#include "robot_agent/agent_client.hpp"
#include "tools/cli_checks.hpp"

int main(int argc, char** argv) {
  omni::proto::count_protobuf_log_messages();  // datagrams are outside input: never a line per datagram
  omni::cli::App app{"omniteam-agent: the firmware of one omni-wheel robot"};
  std::string server;
  omni::agent::ClientConfig config;
  app.add_option("--server", server, "Server endpoint host:port")->envname("OMNITEAM_SERVER")->required();
  app.add_option("--team", config.team, "blue or yellow")
      ->envname("OMNITEAM_TEAM")
      ->check(omni::cli::is_member({"blue", "yellow"}))
      ->required();
  app.add_option("--robot", config.robot_number, "Robot number")->envname("OMNITEAM_ROBOT")->check(omni::cli::range(0, 15))->required();
  std::string token_on_command_line;
  app.add_option("--token", token_on_command_line)->group("");  // hidden: refused below with the reason
  if (int code = 0; !app.parse(argc, argv, "omniteam-agent", &code)) return code;
  if (!token_on_command_line.empty()) {
    std::cerr << "omniteam-agent: --token is not accepted: a command line is readable by every local user; "
                 "pass the match token in the environment variable OMNITEAM_TOKEN\n";
    return 1;
  }
  const char* token = std::getenv("OMNITEAM_TOKEN");
  if (token == nullptr || *token == '\0') {
    std::cerr << "omniteam-agent: the match token is required in the environment variable OMNITEAM_TOKEN\n";
    return 1;
  }
  config.token = token;

  if (omni::Status s = omni::agent::parse_endpoint(server, &config.server_host, &config.server_port); !s) {
    std::cerr << "omniteam-agent: --server: " << s.error().message << "\n";
    return 1;
  }
  config.notice = [&config](const std::string& text) {
    std::cerr << "omniteam-agent " << config.team << " " << config.robot_number << ": " << text << "\n";
  };
  const omni::agent::ClientExit exit = omni::agent::run_agent(config);
  std::cerr << "omniteam-agent " << config.team << " " << config.robot_number << ": " << exit.message << "\n";
  return exit.exit_code();
}
