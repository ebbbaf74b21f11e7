#include "server/match/summary_schema.hpp"

namespace omni::server {

std::vector<RobotHealthRecord::Change> listed_health_changes(std::span<const RobotHealthRecord::Change> history,
                                                             int* slip_episodes) {
  std::vector<RobotHealthRecord::Change> listed;
  int slips = 0;
  for (const RobotHealthRecord::Change& change : history) {
    if (change.state == strategy::RobotHealth::slipping) {
      ++slips;
      continue;
    }
    if (!listed.empty() && listed.back().state == change.state) continue;
    listed.push_back(change);
  }
  if (slip_episodes != nullptr) *slip_episodes = slips;
  return listed;
}

}  // namespace omni::server
