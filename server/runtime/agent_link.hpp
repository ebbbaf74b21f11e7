#pragma once
// How the server's tick loop reaches its agents: one ControlTick out and one WheelOutput
// back per robot per control period. Implemented by the UDP hub (agent processes) and
// by the in-process link (agents as objects, same code, no sockets).

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <thread>

#include "core/result.hpp"
#include "proto/agent_link.pb.h"

namespace omni {
class HelperThread;  // core/helper_thread.hpp
}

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
  /// span if the link never gives up on an agent). Read at each vision tick (`tick`),
  /// before its exchange.
  virtual std::span<const std::string> given_up_at(std::uint64_t tick) {
    (void)tick;
    return {};
  }
  /// Per robot, answers of the last exchange that arrived but must not drive the motors:
  /// a replayed link marks the answers the live run refused. Live links: an empty span
  /// (the loop refuses what the world does not accept).
  virtual std::span<const bool> refused_upstream() const { return {}; }
  /// The match took the robot out of play: stop expecting its agent (a fresh agent may
  /// register for it later). Links without registration ignore it.
  virtual void release(int robot) { (void)robot; }
  /// Realtime, between ticks: waits until `deadline` (one wake-up per tick; the UDP hub
  /// takes in the answers that came meanwhile at the next exchange).
  virtual void idle_until(std::chrono::steady_clock::time_point deadline) { std::this_thread::sleep_until(deadline); }
  /// While the clock is held from outside (the synchronous simulation waiting for its
  /// client's next request, the live view's pause), called every few tens of
  /// milliseconds: keeps the agents from hearing silence, never blocking. The UDP hub sends the last tick again
  /// once 200 ms have passed since it last sent one (an agent answers a repeated tick
  /// with the answer it gave, which is not used again); links without a silence limit do
  /// nothing.
  virtual void keep_alive() {}
};

/// Makes a link whose agents run inside this process, one per Welcome. The server's own
/// libraries never link the firmware: the harness target (server/harness) provides this
/// (server::inproc_agents()) to the executables and tests that want in-process agents.
/// `helper`: a second thread for half of the robots' ticks (see InprocLink), or null.
using InprocLinkFactory =
    std::function<Result<std::unique_ptr<AgentLink>>(std::span<const proto::Welcome>, HelperThread* helper)>;

/// A robot's agent registered (process agents): the robot's name ("blue 0"), and how many of
/// how many robots have an agent now. AgentHub::wait_for_agents tells it; the runners pass it on.
using RegisteredNotice = std::function<void(const std::string& robot, int registered, int robots)>;

}  // namespace omni::server
