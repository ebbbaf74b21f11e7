#include "replay/tools/summary.hpp"

#include <cstdio>
#include <map>

#include "core/hex.hpp"
#include "server/match/summary_schema.hpp"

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
  j["schema"] = server::kSummarySchema;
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
  j["sim_time_s"] = duration;
  j["frames"] = r.frame_count;
  nlohmann::json events = nlohmann::json::array();
  nlohmann::json goals = nlohmann::json::array();
  std::map<std::string, std::vector<server::RobotHealthRecord::Change>> health;
  for (const proto::log::Event& e : r.events) {
    nlohmann::json event = {{"time_s", e.time_s()}, {"kind", e.kind()}, {"team", e.team()}, {"robot", e.robot()},
                            {"detail", e.detail()}};
    if (e.kind() == "goal") goals.push_back(event);
    if (e.kind() == "health") {
      // The detail is "state: reason" (the monitor's event).
      const std::string& detail = e.detail();
      const auto colon = detail.find(": ");
      const std::string state = detail.substr(0, colon);
      server::RobotHealthRecord::Change change{e.time_s(), strategy::RobotHealth::healthy,
                                               colon == std::string::npos ? std::string() : detail.substr(colon + 2)};
      bool known = false;
      for (int h = 0; h <= 4; ++h) {
        if (state == strategy::to_string(static_cast<strategy::RobotHealth>(h))) {
          change.state = static_cast<strategy::RobotHealth>(h);
          known = true;
        }
      }
      if (known) health[e.team() + ":" + std::to_string(e.robot())].push_back(std::move(change));
    }
    events.push_back(event);
  }
  j["events"] = events;
  if (r.events_not_kept > 0) j["events_not_kept"] = r.events_not_kept;
  if (r.outside_orders > 0) j["outside_orders"] = r.outside_orders;
  j["goals"] = goals;
  nlohmann::json robots = nlohmann::json::array();
  for (int i = 0; i < r.header.robots_size(); ++i) {
    const proto::log::RobotInfo& info = r.header.robots(i);
    const std::string key = info.team() + ":" + std::to_string(info.number());
    nlohmann::json robot = {{"team", info.team()}, {"number", info.number()}};
    if (r.kind == LogKind::omlog) {
      // The same health record as the match summary's (an SSL log holds no health).
      int slips = 0;
      nlohmann::json listed = nlohmann::json::array();
      for (const auto& change : server::listed_health_changes(health[key], &slips)) {
        listed.push_back({{"time_s", change.time_s}, {"state", strategy::to_string(change.state)}, {"reason", change.reason}});
      }
      robot["health_events"] = listed;
      robot["slip_episodes"] = slips;
      if (r.last_frame && static_cast<std::size_t>(i) < r.last_frame->robots.size()) {
        robot["state"] = health_name(r.last_frame->robots[static_cast<std::size_t>(i)].health);
      }
      robot["wheels"] = info.description().axis_angles_rad_size();
    }
    robots.push_back(robot);
  }
  j["robots"] = robots;
  j["log"] = {{"bytes", r.file_bytes}, {"records", r.records}, {"complete", r.stop.clean},
              {"stopped_at_offset", r.stop.offset}, {"stop_reason", r.stop.reason},
              {"ended", r.end ? r.end->ended() : std::string("not closed")}};
  if (r.end) j["state_hash"] = hex16(r.end->state_hash());  // hex, as everywhere: a 64-bit integer does not survive JSON readers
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
  add("Duration: %.2f s, %llu frames, %zu events%s\n", j["sim_time_s"].get<double>(),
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
    if (!robot.contains("health_events")) {  // an SSL log: no health
      add("  %-6s %2d\n", robot["team"].get<std::string>().c_str(), robot["number"].get<int>());
      continue;
    }
    std::string history;
    for (const auto& h : robot["health_events"]) {
      if (h["time_s"].get<double>() == 0.0 && h["state"] == "healthy") continue;  // how every robot starts
      char part[300];
      std::snprintf(part, sizeof part, "%s%.2f s %s: %s", history.empty() ? "" : "; ", h["time_s"].get<double>(),
                    h["state"].get<std::string>().c_str(), h["reason"].get<std::string>().c_str());
      history += part;
    }
    add("  %-6s %2d  %-20s %3d slips%s%s\n", robot["team"].get<std::string>().c_str(), robot["number"].get<int>(),
        robot.contains("state") ? robot["state"].get<std::string>().c_str() : "-", robot["slip_episodes"].get<int>(),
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
