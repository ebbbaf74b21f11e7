#include "server/run/match_runner.hpp"

#include <chrono>
#include <cstdio>
#include <memory>

#include "core/hex.hpp"
#include "server/runtime/clock_driver.hpp"
#include "server/link/link_report.hpp"
#include "server/record/match_recorder.hpp"
#include "server/runtime/robot_description.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::server {
namespace {

// Realtime: answers are taken as they come, so one arriving a tick or two late is
// normal; this many control ticks in a row without any answer is a lost-packets event.
constexpr int kRealtimeLostRunTicks = 10;

// Ticks the loop, but also shows progress and stops on request.
class ProgressScenario final : public Scenario {
 public:
  ProgressScenario(Match& match, std::function<void()> tick) : match_(match), tick_(std::move(tick)) {}
  void command(field::World& world, const ScenarioContext& context, std::span<HighLevelCommand> commands) override {
    match_.command(world, context, commands);
    tick_();
  }
  bool finished() const override { return match_.finished(); }

 private:
  Match& match_;
  std::function<void()> tick_;
};

}  // namespace

Result<nlohmann::json> run_match(const MatchRunOptions& options, const MatchRunHooks& hooks) {
  const volatile bool* stop = hooks.stop;
  const std::function<void(std::uint16_t)>& listening = hooks.listening;
  const std::function<void(const std::string&)>& progress = hooks.progress;
  if (options.inproc_agents && !hooks.inproc) {
    return Error{"in-process agents: this program was built without them (no server::inproc_agents())"};
  }
  Result<MatchSetup> setup_result = setup_match(options);
  if (!setup_result) return setup_result.error();
  MatchSetup& setup = setup_result.value();
  const field::WorldSpec& spec = setup.spec;
  field::World& world = *setup.world;
  Match& match = *setup.match;
  const std::vector<ScheduledFault>& faults = setup.faults;
  const TickLoopConfig loop_config{options.control_period_s, TickLoopConfig{}.vision_period_s};

  // The log is opened before any agent connects: a path that cannot be written stops
  // the match before it starts.
  std::unique_ptr<replay::LogWriter> log;
  std::unique_ptr<MatchRecorder> recorder;
  if (!options.log_path.empty()) {
    Result<std::unique_ptr<replay::LogWriter>> opened =
        replay::LogWriter::open(options.log_path, make_log_header(options, setup, loop_config.vision_period_s));
    if (!opened) return opened.error();
    log = std::move(opened).value();
    Result<std::unique_ptr<MatchRecorder>> created =
        MatchRecorder::create(*log, world, match, faults, options.control_period_s,
                              options.clock == Clock::lockstep ? 1 : kRealtimeLostRunTicks);
    if (!created) return created.error();
    recorder = std::move(created).value();
  }

  std::vector<RobotSlot> slots;
  for (int i = 0; i < world.robot_count(); ++i) {
    slots.push_back({to_string(match.team_of(i)), match.number_of(i), make_welcome(spec.robots[static_cast<std::size_t>(i)].spec,
                                                                                    options.control_period_s)});
  }
  std::unique_ptr<AgentHub> hub;
  std::unique_ptr<AgentLink> inproc;
  AgentLink* link = nullptr;
  if (options.inproc_agents) {
    std::vector<proto::Welcome> welcomes;
    for (const RobotSlot& slot : slots) welcomes.push_back(slot.welcome);
    Result<std::unique_ptr<AgentLink>> created = hooks.inproc(welcomes);
    if (!created) return created.error();
    inproc = std::move(created).value();
    link = inproc.get();
  } else {
    HubConfig config;
    config.port = options.port;
    config.token = options.token;
    config.clock = options.clock;
    config.lockstep_deadline_s = options.lockstep_deadline_s;
    config.slow_answer_budget_s = options.slow_answer_budget_s;
    config.retransmit_after_s = options.retransmit_after_s;
    config.chaos = options.link_chaos;
    Result<AgentHub> created = AgentHub::create(config, slots);
    if (!created) return created.error();
    hub = std::make_unique<AgentHub>(std::move(created).value());
    link = hub.get();
    if (listening) listening(hub->port());
    if (Status s = hub->wait_for_agents(options.register_timeout_s, stop); !s) {
      hub->send_match_over("the match could not start");
      if (recorder) (void)recorder->finish("the match could not start: " + s.error().message);
      return s.error();
    }
    match.on_robot_removed([&hub](int robot) { hub->release(robot); });
  }

  const auto start = std::chrono::steady_clock::now();
  auto last_progress = start;
  ProgressScenario scenario(match, [&] {
    if (!progress || options.progress_interval_s <= 0) return;
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_progress).count() < options.progress_interval_s) return;
    last_progress = now;
    const double wall = std::chrono::duration<double>(now - start).count();
    std::string degraded;
    for (int i = 0; i < world.robot_count(); ++i) {
      const auto state = match.monitor().records()[static_cast<std::size_t>(i)].state;
      if (state == strategy::RobotHealth::healthy || state == strategy::RobotHealth::slipping) continue;
      degraded += (degraded.empty() ? "" : ", ") + std::string(to_string(match.team_of(i))) + " " +
                  std::to_string(match.number_of(i)) + " " + strategy::to_string(state);
    }
    char line[256];
    std::snprintf(line, sizeof line, "t %6.1f s  blue %d : %d yellow  %.1fx real time%s%s", world.time_s(),
                  match.referee().goals(TeamColor::blue), match.referee().goals(TeamColor::yellow),
                  wall > 0 ? world.time_s() / wall : 0.0, degraded.empty() ? "" : "  degraded: ", degraded.c_str());
    progress(line);
  });
  std::unique_ptr<RecordingLink> recording_link;
  std::unique_ptr<RecordingScenario> recording_scenario;
  AgentLink* loop_link = link;
  Scenario* loop_scenario = &scenario;
  if (recorder) {
    recording_link = std::make_unique<RecordingLink>(*link, *recorder);
    recording_scenario = std::make_unique<RecordingScenario>(scenario, *recorder, options.control_period_s);
    loop_link = recording_link.get();
    loop_scenario = recording_scenario.get();
  }
  Result<TickLoop> loop = TickLoop::create(world, *loop_link, *loop_scenario, loop_config);
  if (!loop) return loop.error();
  const double max_s = 2 * options.match.referee.half_s + 1.0;
  const double wall_s = options.clock == Clock::lockstep
                            ? run_lockstep(loop.value(), max_s, options.control_period_s, stop)
                            : run_realtime(loop.value(), max_s, options.control_period_s, stop,
                                           [&](std::chrono::steady_clock::time_point until) { hub->receive_until(until); });
  const bool stopped = stop != nullptr && *stop;
  if (recording_scenario && recording_scenario->failed()) {
    if (hub) hub->send_match_over("the match log could not be written");
    char when[64];
    std::snprintf(when, sizeof when, "%.2f", world.time_s());
    return Error{recorder->status().error().message + "; the match was stopped at t = " + when +
                 " s (the log holds what was written before)"};
  }
  if (hub) hub->send_match_over(stopped ? "the match was stopped" : "final whistle");
  nlohmann::json log_summary;
  if (recorder) {
    if (Status s = recorder->finish(stopped ? "stopped" : match.finished() ? "final whistle" : "time limit"); !s) {
      return s.error();
    }
    const replay::LogWriterStats stats = log->stats();
    log_summary = {{"path", options.log_path}, {"bytes", stats.file_bytes}, {"payload_bytes", stats.payload_bytes},
                   {"records", stats.records}, {"frames", recorder->frames()}, {"events", recorder->events()},
                   {"append_waits", stats.append_waits}, {"tick_thread_s", recorder->recording_s()},
                   {"writer_cpu_s", stats.writer_cpu_s}};
  }

  // The summary.
  nlohmann::json summary;
  summary["blue"] = options.match.blue;
  summary["yellow"] = options.match.yellow;
  summary["score"] = {{"blue", match.referee().goals(TeamColor::blue)}, {"yellow", match.referee().goals(TeamColor::yellow)}};
  summary["sim_time_s"] = world.time_s();
  summary["wall_time_s"] = wall_s;
  summary["real_time_factor"] = wall_s > 0 ? world.time_s() / wall_s : 0.0;
  summary["clock"] = to_string(options.clock);
  summary["agents"] = options.inproc_agents ? "inproc" : "process";
  summary["finished"] = match.finished();
  summary["stopped"] = stopped;
  if (recorder) summary["log"] = log_summary;
  summary["state_hash"] = hex16(world.state_hash());
  summary["seed"] = options.match.seed;
  nlohmann::json goals = nlohmann::json::array();
  for (const MatchEvent& g : match.referee().goals_scored()) {
    goals.push_back({{"time_s", g.time_s}, {"team", g.team}, {"scorer", g.robot}, {"detail", g.detail}});
  }
  summary["goals"] = goals;
  nlohmann::json robots = nlohmann::json::array();
  for (int i = 0; i < world.robot_count(); ++i) {
    const RobotHealthRecord& record = match.monitor().records()[static_cast<std::size_t>(i)];
    // Slip episodes come and go many times a match: they are counted, not listed, and so
    // are the returns to healthy after them.
    nlohmann::json history = nlohmann::json::array();
    std::string listed;
    for (const auto& change : record.history) {
      if (change.state == strategy::RobotHealth::slipping) continue;
      const std::string state = strategy::to_string(change.state);
      if (state == listed) continue;
      listed = state;
      history.push_back({{"time_s", change.time_s}, {"state", state}, {"reason", change.reason}});
    }
    int slips = 0;
    for (const auto& change : record.history) slips += change.state == strategy::RobotHealth::slipping;
    nlohmann::json robot = {{"team", to_string(match.team_of(i))},
                            {"number", match.number_of(i)},
                            {"state", strategy::to_string(record.state)},
                            {"health_events", history},
                            {"slip_episodes", slips},
                            {"speed_scale", record.speed_scale},
                            {"omnidirectional", record.omnidirectional},
                            {"max_commanded_speed_mps_since_change", record.max_commanded_speed_mps_since_change},
                            {"answered", loop.value().stats()[static_cast<std::size_t>(i)].answered},
                            {"missing", loop.value().stats()[static_cast<std::size_t>(i)].missing}};
    if (hub) {
      robot["packets"] = robot_link_report(hub->robot_counters()[static_cast<std::size_t>(i)]);
      robot["taken_out"] = hub->given_up()[static_cast<std::size_t>(i)];
    }
    robots.push_back(robot);
  }
  summary["robots"] = robots;
  nlohmann::json events = nlohmann::json::array();
  for (const MatchEvent& e : match.events()) {
    if (e.kind == "health" && e.detail.rfind("slipping", 0) == 0) continue;
    if (e.kind == "health" && e.detail.rfind("healthy", 0) == 0) continue;
    events.push_back({{"time_s", e.time_s}, {"kind", e.kind}, {"team", e.team}, {"robot", e.robot}, {"detail", e.detail}});
  }
  for (const ScheduledFault& f : faults) {
    events.push_back({{"time_s", f.time_s}, {"kind", "fault"}, {"team", to_string(match.team_of(f.fault.robot))},
                      {"robot", match.number_of(f.fault.robot)}, {"detail", f.text}});
  }
  summary["events"] = events;
  if (hub) summary["dropped"] = dropped_report(hub->counters());
  return summary;
}

}  // namespace omni::server
