#pragma once
// What `omniteam replay LOG` prints: teams and strategies, score, the timeline of goals
// and events, every robot's health history, and how the log ended; also as JSON
// (--summary-json: at least score, duration_s, frames, events).

#include <string>

#include <nlohmann/json.hpp>

#include "replay/tools/recording.hpp"

namespace omni::replay {

nlohmann::json summary_json(const Recording& recording);
std::string summary_text(const Recording& recording);

/// "stopped", "running", … for strategy::GameState numbers; "healthy", … for RobotHealth.
const char* game_state_name(int state);
const char* health_name(int health);

}  // namespace omni::replay
