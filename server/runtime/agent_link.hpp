#pragma once
// How the server's tick loop reaches its agents: one ControlTick out and one WheelOutput
// back per robot per control period. Implemented by the UDP hub (agent processes) and
// by the in-process link (agents as objects, same code, no sockets).

#include <functional>
#include <memory>
#include <span>
#include <string>

#include "core/result.hpp"
#include "proto/agent_link.pb.h"

namespace omni::server {

class AgentLink {
 public:
  virtual ~AgentLink() = default;
  /// Sends ticks[i] to robot i and collects its answer into outputs[i]; received[i] says
  /// whether an answer to this very tick arrived (else outputs[i] is left as it was).
  /// Must not throw. Lockstep links wait (up to their deadline); realtime ones do not.
  virtual void exchange(std::span<const proto::ControlTick> ticks, std::span<proto::WheelOutput> outputs,
                        std::span<bool> received) = 0;
  /// Per robot, why the link stopped waiting for its agent ("" while it waits; an empty
  /// span if the link never gives up on an agent). Read at vision rate, outside exchange().
  virtual std::span<const std::string> given_up() const { return {}; }
};

/// Makes a link whose agents run inside this process, one per Welcome. The server's own
/// libraries never link the firmware: the harness target (server/harness) provides this
/// (server::inproc_agents()) to the executables and tests that want in-process agents.
using InprocLinkFactory = std::function<Result<std::unique_ptr<AgentLink>>(std::span<const proto::Welcome>)>;

}  // namespace omni::server
