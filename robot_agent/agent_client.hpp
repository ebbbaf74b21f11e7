#pragma once
// The omniteam-agent process's network side: registers with the server over UDP (Asio),
// answers every ControlTick with a WheelOutput from its AgentSession, and exits cleanly
// on SIGINT/SIGTERM, when the server says the match is over, or when the server has been
// silent for a second.

#include <cstdint>
#include <functional>
#include <string>

#include "robot_agent/agent_session.hpp"

namespace omni::agent {

struct ClientConfig {
  std::string server_host = "127.0.0.1";
  std::uint16_t server_port = 0;
  std::string team = "blue";
  int robot_number = 0;
  std::string token;
  double hello_retry_s = 0.2;     ///< resend Hello this often until the server answers
  double server_silence_s = 1.0;  ///< once ticks flow: silence this long ⇒ motors off, exit
  /// Until the server answers, told once per waiting_notice_s what the agent waits for
  /// (omniteam-agent prints it to stderr); empty: silent.
  std::function<void(const std::string&)> notice;
  double waiting_notice_s = 1.0;
  ControllerTuning tuning{};
};

/// How the client ended, and why (for the exit code and the one-line message).
struct ClientExit {
  enum class Reason { match_over, signal, refused, server_silent, error };
  Reason reason = Reason::error;
  std::string message;
  int exit_code() const;
};

/// Runs the agent until it ends. Never throws; start-up errors come back as Reason::error.
ClientExit run_agent(const ClientConfig& config);

/// "host:port" → host, port; "localhost" is 127.0.0.1 (no name lookup). Errors name the text.
Status parse_endpoint(const std::string& text, std::string* host, std::uint16_t* port);

}  // namespace omni::agent
