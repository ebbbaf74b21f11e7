#include "server/harness/inproc_link.hpp"

namespace omni::server {

Result<InprocLink> InprocLink::create(std::span<const proto::Welcome> welcomes, const agent::ControllerTuning& tuning,
                                      HelperThread* helper) {
  std::vector<agent::AgentSession> sessions;
  for (std::size_t i = 0; i < welcomes.size(); ++i) {
    Result<agent::AgentSession> session = agent::AgentSession::create(welcomes[i], tuning);
    if (!session) return Error{"robot " + std::to_string(i) + ": " + session.error().message};
    sessions.push_back(std::move(session).value());
  }
  return InprocLink(std::move(sessions), helper);
}

void InprocLink::handle(std::size_t begin, std::size_t end, std::span<const proto::ControlTick> ticks,
                        std::span<proto::WheelOutput> outputs, std::span<bool> received) {
  for (std::size_t i = begin; i < end; ++i) received[i] = sessions_[i].handle(ticks[i], &outputs[i]).ok();
}

void InprocLink::exchange(std::span<const proto::ControlTick> ticks, std::span<proto::WheelOutput> outputs,
                          std::span<bool> received) {
  const std::size_t n = std::min(sessions_.size(), ticks.size());
  if (!helper_) return handle(0, n, ticks, outputs, received);
  // Each robot's session, tick, output and flag are its own: the two halves share nothing.
  helper_->share(n, split_, [&](std::size_t begin, std::size_t end) { handle(begin, end, ticks, outputs, received); });
}

InprocLinkFactory inproc_agents(const agent::ControllerTuning& tuning) {
  return [tuning](std::span<const proto::Welcome> welcomes, HelperThread* helper) -> Result<std::unique_ptr<AgentLink>> {
    Result<InprocLink> link = InprocLink::create(welcomes, tuning, helper);
    if (!link) return link.error();
    return std::unique_ptr<AgentLink>(std::make_unique<InprocLink>(std::move(link).value()));
  };
}

}  // namespace omni::server
