#include "server/harness/inproc_link.hpp"

namespace omni::server {

Result<InprocLink> InprocLink::create(std::span<const proto::Welcome> welcomes, const agent::ControllerTuning& tuning) {
  std::vector<agent::AgentSession> sessions;
  for (std::size_t i = 0; i < welcomes.size(); ++i) {
    Result<agent::AgentSession> session = agent::AgentSession::create(welcomes[i], tuning);
    if (!session) return Error{"robot " + std::to_string(i) + ": " + session.error().message};
    sessions.push_back(std::move(session).value());
  }
  return InprocLink(std::move(sessions));
}

void InprocLink::exchange(std::span<const proto::ControlTick> ticks, std::span<proto::WheelOutput> outputs,
                          std::span<bool> received) {
  for (std::size_t i = 0; i < sessions_.size() && i < ticks.size(); ++i) {
    received[i] = sessions_[i].handle(ticks[i], &outputs[i]).ok();
  }
}

InprocLinkFactory inproc_agents(const agent::ControllerTuning& tuning) {
  return [tuning](std::span<const proto::Welcome> welcomes) -> Result<std::unique_ptr<AgentLink>> {
    Result<InprocLink> link = InprocLink::create(welcomes, tuning);
    if (!link) return link.error();
    return std::unique_ptr<AgentLink>(std::make_unique<InprocLink>(std::move(link).value()));
  };
}

}  // namespace omni::server
