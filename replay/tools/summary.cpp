#include "replay/tools/summary.hpp"

#include <cstdio>
#include <map>

namespace omni::replay {

const char* game_state_name(int state) {
  switch (state) {
    case 0: return "stopped";
    case 1: return "kickoff";
    case 2: return "running";
    case 3: return "free_kick";
    default: return "unknown";
  }
}

const char* health_name(int health) {
  switch (health) {
    case 0: return "healthy";
    case 1: return "slipping";
    case 2: return "degraded";
    case 3: return "non_omnidirectional";
    case 4: return "unresponsive";
    default: return "unknown";
  }
}

nlohmann::json summary_json(const Recording& r) {
  nlohmann::json j;
  const proto::log::MatchSettings& s = r.header.settings();
  j["source"] = r.header.source();
  j["software"] = r.header.software();
  j["created_utc"] = r.header.created_utc();
  j["blue"] = s.blue_strategy();
  j["yellow"] = s.yellow_strategy();
  j["robots_per_team"] = s.robots_per_team();
  j["seed"] = s.seed();
  j["clock"] = s.clock();
  int blue = 0;
  int yellow = 0;
  double duration = 0;
  if (r.last_frame) {
    blue = r.last_frame->blue_goals;
    yellow = r.last_frame->yellow_goals;
    duration = r.last_frame->time_s - r.first_frame->time_s;
  }
  if (r.end) {
    blue = static_cast<int>(r.end->blue_goals());
    yellow = static_cast<int>(r.end->yellow_goals());
    if (r.kind == LogKind::omlog) duration = r.end->duration_s();
  }
  j["score"] = {{"blue", blue}, {"yellow", yellow}};
  j["duration_s"] = duration;
  j["frames"] = r.frame_count;
  nlohmann::json events = nlohmann::json::array();
  nlohmann::json goals = nlohmann::json::array();
  std::map<std::string, nlohmann::json> health;
  for (const proto::log::Event& e : r.events) {
    nlohmann::json event = {{"time_s", e.time_s()}, {"kind", e.kind()}, {"team", e.team()}, {"robot", e.robot()},
                            {"detail", e.detail()}};
    if (e.kind() == "goal") goals.push_back(event);
    if (e.kind() == "health") health[e.team() + ":" + std::to_string(e.robot())].push_back({{"time_s", e.time_s()}, {"change", e.detail()}});
    events.push_back(event);
  }
  j["events"] = events;
  if (r.events_not_kept > 0) j["events_not_kept"] = r.events_not_kept;
  j["goals"] = goals;
  nlohmann::json robots = nlohmann::json::array();
  for (int i = 0; i < r.header.robots_size(); ++i) {
    const proto::log::RobotInfo& info = r.header.robots(i);
    const std::string key = info.team() + ":" + std::to_string(info.number());
    nlohmann::json robot = {{"team", info.team()}, {"number", info.number()}};
    robot["health_history"] = health.count(key) ? health[key] : nlohmann::json::array();
    if (r.last_frame && static_cast<std::size_t>(i) < r.last_frame->robots.size()) {
      robot["final_health"] = health_name(r.last_frame->robots[static_cast<std::size_t>(i)].health);
    }
    robots.push_back(robot);
  }
  j["robots"] = robots;
  j["log"] = {{"bytes", r.file_bytes}, {"records", r.records}, {"complete", r.stop.clean},
              {"stopped_at_offset", r.stop.offset}, {"stop_reason", r.stop.reason},
              {"ended", r.end ? r.end->ended() : std::string("not closed")}};
  if (r.end) j["state_hash"] = r.end->state_hash();
  return j;
}

std::string summary_text(const Recording& r) {
  const nlohmann::json j = summary_json(r);
  std::string out;
  char line[512];
  const auto add = [&](const char* format, auto... args) {
    std::snprintf(line, sizeof line, format, args...);
    out += line;
  };
  add("%s log, %s%s%s\n", r.kind == LogKind::omlog ? "omniteam match" : "SSL", r.header.software().c_str(),
      r.header.created_utc().empty() ? "" : ", recorded ", r.header.created_utc().c_str());
  const proto::log::MatchSettings& s = r.header.settings();
  if (r.kind == LogKind::omlog) {
    add("Teams: blue (%s) v yellow (%s), %u robots each; seed %llu, %s clock, %s agents\n", s.blue_strategy().c_str(),
        s.yellow_strategy().c_str(), s.robots_per_team(), static_cast<unsigned long long>(s.seed()), s.clock().c_str(),
        s.agents().c_str());
    for (const std::string& fault : s.faults()) add("Fault scheduled: %s\n", fault.c_str());
  } else {
    add("Teams: blue (%s) v yellow (%s)\n", s.blue_strategy().c_str(), s.yellow_strategy().c_str());
  }
  add("Score: blue %d : %d yellow\n", j["score"]["blue"].get<int>(), j["score"]["yellow"].get<int>());
  add("Duration: %.2f s, %llu frames, %zu events%s\n", j["duration_s"].get<double>(),
      static_cast<unsigned long long>(r.frame_count), r.events.size(),
      r.events_not_kept > 0 ? (" (and " + std::to_string(r.events_not_kept) + " more, not kept)").c_str() : "");
  if (!j["goals"].empty()) out += "Goals:\n";
  for (const auto& g : j["goals"]) {
    add("  %7.2f s  %-6s %s\n", g["time_s"].get<double>(), g["team"].get<std::string>().c_str(), g["detail"].get<std::string>().c_str());
  }
  int slips = 0;
  if (!r.events.empty()) out += "Timeline:\n";
  for (const proto::log::Event& e : r.events) {
    // Slip episodes come and go all match long: counted, not listed.
    if (e.kind() == "health" && (e.detail().rfind("slipping", 0) == 0 || e.detail().rfind("healthy", 0) == 0)) {
      slips += e.detail().rfind("slipping", 0) == 0;
      continue;
    }
    const std::string who = e.robot() >= 0 ? e.team() + " " + std::to_string(e.robot()) : e.team();
    add("  %7.2f s  %-14s %-9s %s\n", e.time_s(), e.kind().c_str(), who.c_str(), e.detail().c_str());
  }
  if (slips > 0) add("  (%d slip episodes, listed per robot below)\n", slips);
  out += "Robots (health history):\n";
  for (const auto& robot : j["robots"]) {
    std::string history;
    int robot_slips = 0;
    for (const auto& h : robot["health_history"]) {
      const std::string change = h["change"];
      if (change.rfind("slipping", 0) == 0) {
        ++robot_slips;
        continue;
      }
      if (change.rfind("healthy", 0) == 0) continue;  // recoveries: the next change shows them
      char part[300];
      std::snprintf(part, sizeof part, "%s%.2f s %s", history.empty() ? "" : "; ", h["time_s"].get<double>(), change.c_str());
      history += part;
    }
    add("  %-6s %2d  %-20s %3d slips%s%s\n", robot["team"].get<std::string>().c_str(), robot["number"].get<int>(),
        robot.contains("final_health") ? robot["final_health"].get<std::string>().c_str() : "-", robot_slips,
        history.empty() ? "" : "  — ", history.c_str());
  }
  if (r.stop.clean) {
    add("Log: %llu bytes, complete (%s)\n", static_cast<unsigned long long>(r.file_bytes),
        r.end ? r.end->ended().c_str() : "no index");
  } else {
    add("Log: %llu bytes, read up to offset %llu: %s\n", static_cast<unsigned long long>(r.file_bytes),
        static_cast<unsigned long long>(r.stop.offset), r.stop.reason.c_str());
  }
  return out;
}

}  // namespace omni::replay
