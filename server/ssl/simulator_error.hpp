#pragma once
// One SimulatorError appended to a RobotControlResponse: the external team's command
// checks and the synchronous simulation's request checks answer with the same shape.

#include <optional>
#include <string>

#include "proto/ssl/ssl_simulation_robot.pb.h"

namespace omni::server::ssl {

inline void add_simulator_error(proto::ssl::RobotControlResponse& response, const std::string& code, const std::string& message,
                                std::optional<proto::ssl::SimulatorCapability> capability = std::nullopt) {
  proto::ssl::SimulatorError& e = *response.add_errors();
  e.set_code(code);
  e.set_message(message);
  if (capability) e.set_unsupported_capability(*capability);
}

}  // namespace omni::server::ssl
