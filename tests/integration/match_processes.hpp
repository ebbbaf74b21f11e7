#pragma once
// A match of real processes for the integration tests: omniteam-server --match with one
// omniteam-agent per robot, each a ChildProcess, and the server's summary line parsed.

#include <memory>
#include <regex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/child_process.hpp"

namespace omni::testing_support {

inline constexpr const char* kMatchToken = "match-processes-token";

struct MatchProcesses {
  std::unique_ptr<tools::ChildProcess> server;
  std::vector<std::unique_ptr<tools::ChildProcess>> agents;  ///< blue 0 … n−1, then yellow 0 … n−1
  int port = 0;

  tools::ChildProcess& agent(const std::string& team, int number, int robots_per_team) {
    return *agents[static_cast<std::size_t>((team == "blue" ? 0 : robots_per_team) + number)];
  }
};

inline std::unique_ptr<tools::ChildProcess> start_agent_process(int port, const std::string& team, int number,
                                                                const std::string& label) {
  return std::make_unique<tools::ChildProcess>(
      std::vector<std::string>{OMNITEAM_AGENT, "--server", "127.0.0.1:" + std::to_string(port), "--team", team, "--robot",
                               std::to_string(number)},
      label, std::vector<std::string>{std::string("OMNITEAM_TOKEN=") + kMatchToken});
}

/// Starts omniteam-server --match --robots-per-team n with `extra` options, and its agents.
/// port is 0 if the server did not say where it listens.
inline MatchProcesses start_match_processes(int robots_per_team, const std::vector<std::string>& extra,
                                            const std::string& label) {
  std::vector<std::string> argv = {OMNITEAM_SERVER, "--match", "--robots-per-team", std::to_string(robots_per_team)};
  argv.insert(argv.end(), extra.begin(), extra.end());
  MatchProcesses match;
  match.server = std::make_unique<tools::ChildProcess>(argv, label + "_server",
                                                       std::vector<std::string>{std::string("OMNITEAM_TOKEN=") + kMatchToken});
  if (!match.server->wait_for_output("listening on", 10.0)) return match;
  std::smatch found;
  const std::string out = match.server->output();
  if (!std::regex_search(out, found, std::regex("127\\.0\\.0\\.1:([0-9]+)"))) return match;
  match.port = std::stoi(found[1].str());
  for (const char* team : {"blue", "yellow"}) {
    for (int n = 0; n < robots_per_team; ++n) {
      match.agents.push_back(start_agent_process(match.port, team, n, label + "_" + team + std::to_string(n)));
    }
  }
  return match;
}

/// The JSON after the server's last "summary: " (null if there is none).
inline nlohmann::json server_summary(const tools::ChildProcess& server) {
  const std::string out = server.output();
  const auto at = out.rfind("summary: ");
  if (at == std::string::npos) return {};
  return nlohmann::json::parse(out.substr(at + 9, out.find('\n', at) - at - 9), nullptr, false);
}

/// The same match with the agents inside the server (no sockets): the reference a match of
/// processes must reproduce bit for bit in lockstep.
inline nlohmann::json inproc_reference(int robots_per_team, const std::vector<std::string>& extra) {
  std::vector<std::string> argv = {OMNITEAM_SERVER, "--match", "--agents", "inproc", "--robots-per-team",
                                   std::to_string(robots_per_team)};
  argv.insert(argv.end(), extra.begin(), extra.end());
  tools::ChildProcess server(argv, "inproc_reference");
  if (server.wait(240.0) != 0) return {};
  return server_summary(server);
}

inline const nlohmann::json* robot_entry(const nlohmann::json& summary, const std::string& team, int number) {
  if (!summary.contains("robots")) return nullptr;
  for (const auto& r : summary["robots"]) {
    if (r["team"] == team && r["number"] == number) return &r;
  }
  return nullptr;
}

}  // namespace omni::testing_support
