#pragma once
// Agents inside the server process: the same AgentSession code the agent process runs,
// called directly. For tests, batch runs and learning; identical results to agent
// processes in lockstep. Its own small target (omni::harness), which links the server's
// runtime and the firmware on purpose: the server's libraries never link the firmware.

#include <vector>

#include "core/helper_thread.hpp"
#include "robot_agent/agent_session.hpp"
#include "server/runtime/agent_link.hpp"

namespace omni::server {

class InprocLink final : public AgentLink {
 public:
  /// One session per robot, from the same Welcome the UDP hub would send. With a helper
  /// thread (not owned; it must outlive the link), half of the robots' ticks run on it —
  /// the same results as without.
  static Result<InprocLink> create(std::span<const proto::Welcome> welcomes, const agent::ControllerTuning& tuning = {},
                                   HelperThread* helper = nullptr);
  void exchange(std::span<const proto::ControlTick> ticks, std::span<proto::WheelOutput> outputs,
                std::span<bool> received) override;
  /// Held between ticks (a pause, a synchronous client's wait): in-process agents hear no
  /// silence; the helper's trials are told, so the hold is not timed as work.
  void keep_alive() override {
    if (helper_ != nullptr) helper_->note_pause();
  }
  agent::AgentSession& session(int robot) { return sessions_[static_cast<std::size_t>(robot)]; }

 private:
  InprocLink(std::vector<agent::AgentSession> sessions, HelperThread* helper)
      : sessions_(std::move(sessions)), helper_(helper) {}
  void handle(std::size_t begin, std::size_t end, std::span<const proto::ControlTick> ticks,
              std::span<proto::WheelOutput> outputs, std::span<bool> received);
  std::vector<agent::AgentSession> sessions_;
  HelperThread* helper_;  // null: one thread
  HelperThread::Split split_;
};

/// The factory run_match uses for in-process agents (MatchRunHooks::inproc).
InprocLinkFactory inproc_agents(const agent::ControllerTuning& tuning = {});

}  // namespace omni::server
