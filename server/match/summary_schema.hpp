#pragma once
// What the match summary (`omniteam match --summary-json`, omniteam-server's `summary:`
// line) and the replay summary (`omniteam replay --summary-json`) share: one versioned
// schema (README "Summaries"), and one rule for which health changes are listed.

#include <span>
#include <vector>

#include "server/match/health_monitor.hpp"

namespace omni::server {

/// The summaries' "schema": bumped when a key common to both changes meaning or goes.
inline constexpr int kSummarySchema = 1;

/// The health changes a summary lists: slip episodes come and go many times a match, so
/// they are counted (*slip_episodes), not listed, and neither are repeats of the state
/// listed last (the returns to healthy after a slip).
std::vector<RobotHealthRecord::Change> listed_health_changes(std::span<const RobotHealthRecord::Change> history,
                                                             int* slip_episodes);

}  // namespace omni::server
