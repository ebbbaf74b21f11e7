#include "server/run/match_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>

#include "core/helper_thread.hpp"
#include "core/hex.hpp"
#include "server/link/link_report.hpp"
#include "server/match/summary_schema.hpp"
#include "server/record/match_recorder.hpp"
#include "server/run/clock_report.hpp"
#include "server/runtime/clock_driver.hpp"
#include "server/runtime/robot_description.hpp"
#include "server/runtime/tick_loop.hpp"
#include "strategy/plugin_loader.hpp"
#include "server/ssl/referee_publisher.hpp"
#include "server/ssl/vision_publisher.hpp"
#include "server/view/live_view.hpp"

namespace omni::server {
namespace {

using SteadyClock = std::chrono::steady_clock;

// The progress line: score, real-time factor and the degraded robots, once per interval
// of wall time, read at vision ticks.
class ProgressLine final : public TickObserver {
 public:
  ProgressLine(const Match& match, double interval_s, std::function<void(const std::string&)> print)
      : match_(match), interval_s_(interval_s), print_(std::move(print)), start_(SteadyClock::now()), last_(start_) {}

  void at_vision(const TickRecord& record, const field::World& world) override {
    (void)record;
    if (!print_ || interval_s_ <= 0) return;
    const auto now = SteadyClock::now();
    if (std::chrono::duration<double>(now - last_).count() < interval_s_) return;
    last_ = now;
    const double wall = std::chrono::duration<double>(now - start_).count();
    std::string degraded;
    for (int i = 0; i < world.robot_count(); ++i) {
      const auto state = match_.monitor().records()[static_cast<std::size_t>(i)].state;
      if (state == strategy::RobotHealth::healthy || state == strategy::RobotHealth::slipping) continue;
      degraded += (degraded.empty() ? "" : ", ") + std::string(to_string(match_.team_of(i))) + " " +
                  std::to_string(match_.number_of(i)) + " " + strategy::to_string(state);
    }
    char line[256];
    std::snprintf(line, sizeof line, "t %6.1f s  blue %d : %d yellow  %.1fx real time%s%s", world.time_s(),
                  match_.referee().goals(TeamColor::blue), match_.referee().goals(TeamColor::yellow),
                  wall > 0 ? world.time_s() / wall : 0.0, degraded.empty() ? "" : "  degraded: ", degraded.c_str());
    print_(line);
  }

 private:
  const Match& match_;
  double interval_s_;
  std::function<void(const std::string&)> print_;
  SteadyClock::time_point start_;
  SteadyClock::time_point last_;
};

// The motor drivers' timeouts, as events for the summary (the world reports them per
// physics step; the log records them itself).
class MotorTimeoutList final : public TickObserver {
 public:
  explicit MotorTimeoutList(const Match& match) : match_(match) {}

  void after_tick(const TickRecord& record, const field::World& world) override {
    for (const field::FieldEvent& e : record.field_events) {
      if (e.kind != field::FieldEvent::Kind::motor_timeout || e.robot < 0 || e.robot >= world.robot_count()) continue;
      events_.push_back({world.time_s(), EventKind::motor_timeout, to_string(match_.team_of(e.robot)), match_.number_of(e.robot),
                         kMotorTimeoutDetail});
    }
  }
  const std::vector<MatchEvent>& events() const { return events_; }

 private:
  const Match& match_;
  std::vector<MatchEvent> events_;
};

// The match log, when one was asked for: opened before any agent connects, so a path that
// cannot be written stops the match before it starts.
struct Recording {
  std::unique_ptr<replay::LogWriter> log;
  std::unique_ptr<MatchRecorder> recorder;
};

Result<Recording> open_recording(const MatchRunOptions& options, const MatchSetup& setup, double vision_period_s) {
  Recording recording;
  if (options.log_path.empty()) return recording;
  Result<std::unique_ptr<replay::LogWriter>> opened =
      replay::LogWriter::open(options.log_path, make_log_header(options, setup, vision_period_s));
  if (!opened) return opened.error();
  recording.log = std::move(opened).value();
  Result<std::unique_ptr<MatchRecorder>> created =
      MatchRecorder::create(*recording.log, *setup.world, *setup.match, setup.faults, options.control_period,
                            options.clock.lost_run_ticks());
  if (!created) return created.error();
  recording.recorder = std::move(created).value();
  return recording;
}

// The agents: in process (the hooks' factory), or agent processes over the UDP hub, waited
// for until every robot has one.
struct Agents {
  std::unique_ptr<AgentHub> hub;
  std::unique_ptr<AgentLink> inproc;
  AgentLink& link() { return hub ? static_cast<AgentLink&>(*hub) : *inproc; }
};

Result<Agents> connect_agents(const MatchRunOptions& options, const MatchRunHooks& hooks, const MatchSetup& setup,
                              HelperThread* helper) {
  std::vector<RobotSlot> slots;
  for (int i = 0; i < setup.world->robot_count(); ++i) {
    slots.push_back({to_string(setup.match->team_of(i)), setup.match->number_of(i),
                     make_welcome(setup.spec.robots[static_cast<std::size_t>(i)].spec, options.control_period.seconds())});
  }
  Agents agents;
  if (options.inproc_agents) {
    std::vector<proto::Welcome> welcomes;
    for (const RobotSlot& slot : slots) welcomes.push_back(slot.welcome);
    Result<std::unique_ptr<AgentLink>> created = hooks.inproc(welcomes, helper);
    if (!created) return created.error();
    agents.inproc = std::move(created).value();
    return agents;
  }
  HubConfig config;
  config.port = options.port;
  config.token = options.token;
  config.clock = options.clock;
  config.chaos = options.link_chaos;
  Result<AgentHub> created = AgentHub::create(config, slots);
  if (!created) return created.error();
  agents.hub = std::make_unique<AgentHub>(std::move(created).value());
  if (hooks.listening) hooks.listening(agents.hub->port());
  if (Status s = agents.hub->wait_for_agents(options.register_timeout_s, hooks.stop, hooks.registered); !s) {
    agents.hub->send_match_over("the match could not start");
    return s.error();
  }
  return agents;
}

nlohmann::json robot_summary(const Match& match, const TickLoop& loop, const AgentHub* hub, int i) {
  const auto k = static_cast<std::size_t>(i);
  const RobotHealthRecord& record = match.monitor().records()[k];
  int slips = 0;
  nlohmann::json history = nlohmann::json::array();
  for (const auto& change : listed_health_changes(record.history, &slips)) {
    history.push_back({{"time_s", change.time_s}, {"state", strategy::to_string(change.state)}, {"reason", change.reason}});
  }
  nlohmann::json robot = {{"team", to_string(match.team_of(i))},
                          {"number", match.number_of(i)},
                          {"state", strategy::to_string(record.state)},
                          {"health_events", history},
                          {"slip_episodes", slips},
                          {"speed_scale", record.speed_scale},
                          {"omnidirectional", record.omnidirectional},
                          {"max_commanded_speed_mps_since_change", record.max_commanded_speed_mps_since_change},
                          {"answered", loop.stats()[k].answered},
                          {"missing", loop.stats()[k].missing},
                          {"motor_timeouts", loop.stats()[k].motor_timeouts}};
  if (hub != nullptr) {
    robot["packets"] = robot_link_report(hub->robot_counters()[k]);
    robot["taken_out"] = hub->given_up()[k];
  }
  return robot;
}

nlohmann::json match_summary(const MatchRunOptions& options, const MatchSetup& setup, const TickLoop& loop,
                             const AgentHub* hub, const MotorTimeoutList& timeouts, const ClockRun& run, bool stopped) {
  const field::World& world = *setup.world;
  const Match& match = *setup.match;
  nlohmann::json summary;
  summary["schema"] = kSummarySchema;
  summary["blue"] = options.match.blue;
  summary["yellow"] = options.match.yellow;
  summary["score"] = {{"blue", match.referee().goals(TeamColor::blue)}, {"yellow", match.referee().goals(TeamColor::yellow)}};
  summary["sim_time_s"] = world.time_s();
  add_clock_report(summary, run, world.time_s());
  summary["clock"] = to_string(options.clock.clock);
  summary["agents"] = options.inproc_agents ? "inproc" : "process";
  if (options.inproc_agents) summary["inproc_threads"] = options.inproc_threads;
  summary["finished"] = match.finished();
  summary["stopped"] = stopped;
  if (stopped) summary["stopped_at_s"] = world.time_s();
  summary["state_hash"] = hex16(world.state_hash());
  summary["seed"] = options.match.seed;
  nlohmann::json goals = nlohmann::json::array();
  for (const MatchEvent& g : match.referee().goals_scored()) {
    goals.push_back({{"time_s", g.time_s}, {"team", g.team}, {"scorer", g.robot}, {"detail", g.detail}});
  }
  summary["goals"] = goals;
  nlohmann::json robots = nlohmann::json::array();
  for (int i = 0; i < world.robot_count(); ++i) robots.push_back(robot_summary(match, loop, hub, i));
  summary["robots"] = robots;
  nlohmann::json events = nlohmann::json::array();
  for (const MatchEvent& e : match.events()) {
    if (e.routine()) continue;
    events.push_back(
        {{"time_s", e.time_s}, {"kind", to_string(e.kind)}, {"team", e.team}, {"robot", e.robot}, {"detail", e.detail}});
  }
  for (const MatchEvent& e : timeouts.events()) {
    events.push_back(
        {{"time_s", e.time_s}, {"kind", to_string(e.kind)}, {"team", e.team}, {"robot", e.robot}, {"detail", e.detail}});
  }
  for (const ScheduledFault& f : setup.faults) {
    if (f.time_s > world.time_s() + 1e-9) continue;  // never came due: the match ended first
    events.push_back({{"time_s", f.time_s}, {"kind", to_string(EventKind::fault)}, {"team", to_string(match.team_of(f.fault.robot))},
                      {"robot", match.number_of(f.fault.robot)}, {"detail", f.text}});
  }
  std::stable_sort(events.begin(), events.end(),
                   [](const nlohmann::json& a, const nlohmann::json& b) { return a["time_s"].get<double>() < b["time_s"].get<double>(); });
  summary["events"] = events;
  // Realtime never waits: an agent that misses ticks drives on old voltages. More than 1 %
  // missed is said out loud (a loaded machine, or an agent too slow for the period).
  nlohmann::json warnings = nlohmann::json::array();
  if (!options.clock.waits_for_answers()) {
    for (int i = 0; i < world.robot_count(); ++i) {
      const LinkStats& st = loop.stats()[static_cast<std::size_t>(i)];
      const std::uint64_t ticks = st.answered + st.missing;
      if (ticks == 0 || 100 * st.missing <= ticks) continue;
      char text[200];
      std::snprintf(text, sizeof text,
                    "%s %d missed %.1f %% of its control ticks (%llu of %llu): the machine may be too loaded for realtime",
                    to_string(match.team_of(i)), match.number_of(i), 100.0 * static_cast<double>(st.missing) / static_cast<double>(ticks),
                    static_cast<unsigned long long>(st.missing), static_cast<unsigned long long>(ticks));
      warnings.push_back(text);
    }
  }
  if (const std::optional<std::string> late = clock_warning(run)) warnings.push_back(*late);
  summary["warnings"] = warnings;
  if (hub != nullptr) summary["dropped"] = dropped_report(hub->counters());
  return summary;
}

// The match's vision realism, for the SSL outputs.
ssl::VisionRealism vision_realism(const MatchRunOptions& options, double vision_period_s) {
  ssl::VisionRealism realism;
  realism.noise_m = options.match.vision_noise_m;
  realism.noise_rad = options.match.vision_noise_rad;
  realism.latency_s = options.match.vision_latency_frames * vision_period_s;
  realism.seed = options.match.seed;
  return realism;
}

// Live SSL-Vision output, when asked for: the match's noise and latency, its own stream of
// the seed, t_capture in Unix time from the moment the match starts.
Result<std::unique_ptr<ssl::VisionPublisher>> open_vision(const MatchRunOptions& options, const MatchSetup& setup,
                                                          std::vector<ssl::RobotIdentity> robots, double vision_period_s,
                                                          double epoch_s) {
  return ssl::VisionPublisher::create(options.vision, vision_realism(options, vision_period_s), *setup.world, std::move(robots),
                                      epoch_s);
}

// The referee's state, as Referee messages, read at each vision tick right after the
// referee decided it (so a goal goes out in the frame it was scored in).
class RefereeOutput final : public TickObserver {
 public:
  RefereeOutput(const Match& match, std::unique_ptr<ssl::RefereePublisher> publisher)
      : match_(match), publisher_(std::move(publisher)) {}

  void at_vision(const TickRecord& record, const field::World& world) override {
    (void)record;
    using Play = ssl::RefereeSnapshot::Play;
    const Referee& referee = match_.referee();
    const auto play_of = [](strategy::GameState state) {
      switch (state) {
        case strategy::GameState::kickoff: return Play::kickoff;
        case strategy::GameState::running: return Play::running;
        case strategy::GameState::free_kick: return Play::free_kick;
        case strategy::GameState::stopped: break;
      }
      return Play::stopped;
    };
    snapshot_.time_s = world.time_s();
    snapshot_.play = referee.finished() ? Play::finished : play_of(referee.state());
    snapshot_.upcoming = play_of(referee.upcoming());
    snapshot_.blue_kicks = referee.kicking_team() == TeamColor::blue;
    const double timeout = referee.state() == strategy::GameState::kickoff ? referee.config().kickoff_timeout_s
                                                                          : referee.config().free_kick_timeout_s;
    snapshot_.action_time_left_s = timeout - (world.time_s() - referee.state_since_s());
    snapshot_.blue_goals = referee.goals(TeamColor::blue);
    snapshot_.yellow_goals = referee.goals(TeamColor::yellow);
    snapshot_.half = referee.half();
    snapshot_.half_s = referee.config().half_s;
    if (snapshot_.blue_name.empty()) {
      snapshot_.blue_name = match_.strategy_name(TeamColor::blue);
      snapshot_.yellow_name = match_.strategy_name(TeamColor::yellow);
    }
    publisher_->update(snapshot_);
  }
  const ssl::RefereePublisher& publisher() const { return *publisher_; }

 private:
  const Match& match_;
  std::unique_ptr<ssl::RefereePublisher> publisher_;
  ssl::RefereeSnapshot snapshot_;
};

// Teams played by outside software: their strategies, made here so the run can feed them
// the world and report on them (the match's strategy host owns them).
struct ExternalTeams {
  ssl::ExternalTeam* blue = nullptr;
  ssl::ExternalTeam* yellow = nullptr;
  StrategyFactory factory(const MatchRunOptions& options) {
    return [this, &options](const std::string& name, TeamColor team) -> Result<std::unique_ptr<strategy::Strategy>> {
      if (name != kExternalStrategy) return strategy::make_strategy(name);
      std::vector<kinematics::WheelLayout> layouts;
      for (int n = 0; n < options.match.robots_per_team; ++n) layouts.push_back(match_robot(options, team, n).layout);
      const bool is_blue = team == TeamColor::blue;
      if (options.synchronous.enabled) {
        // Commanded through the synchronous simulation's requests: no port of its own.
        std::unique_ptr<ssl::ExternalTeam> made = ssl::ExternalTeam::synchronous(is_blue, layouts);
        (is_blue ? blue : yellow) = made.get();
        return std::unique_ptr<strategy::Strategy>(std::move(made));
      }
      Result<std::unique_ptr<ssl::ExternalTeam>> opened =
          ssl::ExternalTeam::open(is_blue ? options.blue_external : options.yellow_external, is_blue, layouts);
      if (!opened) return opened.error();
      (is_blue ? blue : yellow) = opened.value().get();
      return std::unique_ptr<strategy::Strategy>(std::move(opened).value());
    };
  }
};

// Feeds the external teams what their feedback reports, after every tick.
class ExternalFeed final : public TickObserver {
 public:
  ExternalFeed(const ExternalTeams& teams, int per_team) : teams_(teams), per_team_(per_team) {}
  void after_tick(const TickRecord& record, const field::World& world) override {
    if (teams_.blue) teams_.blue->observe(world, 0, record.outputs);
    if (teams_.yellow) teams_.yellow->observe(world, per_team_, record.outputs);
  }

 private:
  const ExternalTeams& teams_;
  int per_team_;
};

// Follows an outside game controller: its newest call, drained first in each command phase.
class RefereeFollower final : public RequestSource {
 public:
  RefereeFollower(Match& match, std::unique_ptr<ssl::RefereeInput> input) : match_(match), input_(std::move(input)) {}
  void drain(const field::World& world, Requests& requests) override {
    const std::optional<ssl::ExternalCall> call = input_->poll();
    if (!call) return;
    using Play = ssl::RefereeSnapshot::Play;
    RefereeCall c;
    c.state = call->play == Play::kickoff     ? strategy::GameState::kickoff
              : call->play == Play::running   ? strategy::GameState::running
              : call->play == Play::free_kick ? strategy::GameState::free_kick
                                              : strategy::GameState::stopped;
    c.kicking = call->blue_kicks ? TeamColor::blue : TeamColor::yellow;
    c.blue_goals = call->blue_goals;
    c.yellow_goals = call->yellow_goals;
    c.finished = call->play == Play::finished;
    match_.follow_referee(c, world.time_s());
    requests.report(referee_call_event(c, world.time_s()));  // recorded: the match re-simulates
  }
  const ssl::RefereeInput& input() const { return *input_; }

 private:
  Match& match_;
  std::unique_ptr<ssl::RefereeInput> input_;
};

nlohmann::json external_summary(const ssl::ExternalTeam& team) {
  const ssl::ExternalTeamStats& s = team.stats();
  return {{"port", team.port()},
          {"controller", team.controller() ? team.controller()->text() : ""},
          {"messages", s.messages},
          {"robot_commands", s.robot_commands},
          {"refused_peers", s.refused_peers},
          {"malformed", s.malformed},
          {"errors", s.errors},
          {"responses", s.responses}};
}

nlohmann::json vision_summary(const MatchRunOptions& options, const ssl::VisionPublisher& vision) {
  const ssl::VisionStats s = vision.stats();
  return {{"mode", ssl::to_string(options.vision.mode)}, {"address", options.vision.address.text()},
          {"cameras", options.vision.cameras},         {"rate_hz", options.vision.rate_hz},
          {"frames", s.frames},                         {"detection_packets", s.detection_packets},
          {"geometry_packets", s.geometry_packets},     {"dropped_detections", s.dropped_detections},
          {"datagrams_sent", s.udp.datagrams},          {"bytes_sent", s.udp.bytes},
          {"send_failures", s.udp.failed}};
}

// The SSL endpoints a run opens, as its options ask (null: not asked for).
struct SslEndpoints {
  std::unique_ptr<ssl::VisionPublisher> vision;
  std::unique_ptr<ssl::RefereePublisher> referee_publisher;
  std::unique_ptr<ssl::SimulationControlPort> simulation_control;
  std::unique_ptr<ssl::GrSimPort> grsim;
  std::unique_ptr<ssl::RefereeInput> referee_input;
  std::unique_ptr<ssl::SynchronousSimulation> synchronous;
};

// Errors: the first endpoint that cannot be opened (a port in use, say).
Result<SslEndpoints> open_ssl(const MatchRunOptions& options, const MatchSetup& setup, const ExternalTeams& externals,
                              double vision_period_s, double epoch_s, ClockPace* pace) {
  std::vector<ssl::RobotIdentity> robots;
  for (int i = 0; i < setup.world->robot_count(); ++i) {
    robots.push_back({setup.match->team_of(i) == TeamColor::blue, setup.match->number_of(i)});
  }
  SslEndpoints e;
  const auto take = [](auto& slot, auto opened) -> Status {
    if (!opened) return opened.error();
    slot = std::move(opened).value();
    return Status::success();
  };
  if (options.vision.mode != ssl::OutputMode::off) {
    if (Status s = take(e.vision, open_vision(options, setup, robots, vision_period_s, epoch_s)); !s) return s.error();
  }
  if (options.referee_output.mode != ssl::OutputMode::off) {
    if (Status s = take(e.referee_publisher, ssl::RefereePublisher::create(options.referee_output, epoch_s)); !s) return s.error();
  }
  if (options.simulation_control.enabled) {
    ssl::SimulatorTargets targets;
    targets.pace = options.clock.clock == Clock::realtime ? pace : nullptr;
    targets.vision = e.vision.get();
    if (Status s = take(e.simulation_control, ssl::SimulationControlPort::open(options.simulation_control, robots, targets)); !s) {
      return s.error();
    }
  }
  if (options.grsim.enabled) {
    if (Status s = take(e.grsim, ssl::GrSimPort::open(options.grsim, robots, externals.blue, externals.yellow)); !s) {
      return s.error();
    }
  }
  if (options.match.referee.external) {
    if (Status s = take(e.referee_input, ssl::RefereeInput::open(options.referee_input)); !s) return s.error();
  }
  if (options.synchronous.enabled) {
    // The responses' detections: the match's vision (cameras, noise, drops), stamped in sim
    // time (t_capture from 0), so that the same requests get the same bytes back.
    Result<std::vector<ssl::CameraView>> cameras =
        ssl::camera_layout(setup.world->field(), options.vision.cameras, options.vision.camera_overlap_m);
    if (!cameras) return Error{"synchronous simulation: " + cameras.error().message};
    ssl::VisionCapture capture(std::move(cameras).value(), robots, vision_realism(options, vision_period_s),
                               options.vision.drop_probability, 0.0);
    ssl::ExternalTeam* team = externals.blue != nullptr ? externals.blue : externals.yellow;
    if (Status s = take(e.synchronous, ssl::SynchronousSimulation::open(options.synchronous, robots, std::move(capture), team,
                                                                        e.vision.get()));
        !s) {
      return s.error();
    }
  }
  return e;
}

// What each SSL endpoint did, in the summary.
void add_ssl_summary(nlohmann::json& summary, const MatchRunOptions& options, const SslEndpoints& ssl,
                     const ExternalTeams& externals, const RefereeFollower* follower, const RefereeOutput* referee_output,
                     const ClockPace& pace) {
  if (ssl.vision) summary["vision"] = vision_summary(options, *ssl.vision);
  if (ssl.simulation_control) {
    const ssl::SimulationControlPort& port = *ssl.simulation_control;
    const ssl::SimulationControlStats& st = port.stats();
    summary["simulation_control"] = {{"port", port.port()},
                                     {"controller", port.controller() ? port.controller()->text() : ""},
                                     {"commands", st.commands},
                                     {"teleports", st.teleports},
                                     {"refused_peers", st.refused_peers},
                                     {"malformed", st.malformed},
                                     {"errors", st.errors},
                                     {"responses", st.responses},
                                     {"speed", pace.speed}};
  }
  if (follower) {
    const ssl::RefereeInputStats& st = follower->input().stats();
    summary["referee_input"] = {{"port", follower->input().port()}, {"messages", st.messages},
                                {"refused_peers", st.refused_peers}, {"malformed", st.malformed}};
  }
  if (ssl.grsim) {
    const ssl::GrSimStats& g = ssl.grsim->stats();
    summary["grsim"] = {{"port", ssl.grsim->port()},         {"packets", g.packets},
                        {"robot_commands", g.robot_commands},     {"classic_commands", g.classic_commands},
                        {"replacements", g.replacements},         {"refused_peers", g.refused_peers},
                        {"malformed", g.malformed},               {"refused_commands", g.refused_commands}};
  }
  if (externals.blue || externals.yellow) {
    nlohmann::json external;
    if (externals.blue) external["blue"] = external_summary(*externals.blue);
    if (externals.yellow) external["yellow"] = external_summary(*externals.yellow);
    summary["external"] = external;
  }
  if (ssl.synchronous) {
    const ssl::SynchronousSimulation& sync = *ssl.synchronous;
    const ssl::SynchronousStats& st = sync.stats();
    summary["synchronous"] = {{"port", sync.port()},
                              {"controller", sync.controller() ? sync.controller()->text() : ""},
                              {"requests", st.requests},
                              {"ticks", st.ticks},
                              {"teleports", st.teleports},
                              {"refused_peers", st.refused_peers},
                              {"malformed", st.malformed},
                              {"errors", st.errors},
                              {"responses", st.responses},
                              {"waiting_s", st.waiting_s},
                              {"went_quiet", st.went_quiet}};
  }
  if (referee_output) {
    const ssl::RefereePublisher& p = referee_output->publisher();
    summary["referee_output"] = {{"mode", ssl::to_string(options.referee_output.mode)},
                                 {"address", options.referee_output.address.text()},
                                 {"messages", p.messages()},
                                 {"commands", p.command_counter()},
                                 {"send_failures", p.udp().failed}};
  }
}

// The live view, when asked for: opened before the agents connect, so that its address
// being taken stops the match before it starts, and the link is printed early.
Result<std::unique_ptr<view::LiveView>> open_view(const MatchRunOptions& options, const MatchSetup& setup,
                                                  const TickLoopConfig& loop_config) {
  view::LiveView::Setup s;
  s.options = options.view;
  s.header = make_log_header(options, setup, loop_config.vision_period_s);
  s.match = setup.match.get();
  for (int i = 0; i < setup.world->robot_count(); ++i) {
    s.robots.push_back({setup.match->team_of(i) == TeamColor::blue, setup.match->number_of(i)});
    s.wheel_counts.push_back(setup.world->robot(i).wheel_count);
  }
  s.field = setup.world->field();
  s.clock = options.clock.clock;
  s.control_period = options.control_period;
  s.ticks_per_vision =
      std::max(1, static_cast<int>(std::lround(loop_config.vision_period_s / options.control_period.seconds())));
  return view::LiveView::open(std::move(s));
}

nlohmann::json view_summary(const view::LiveView& live) {
  const view::LiveViewStats s = live.stats();
  const view::HttpStats h = live.http_stats();
  return {{"address", live.watching_link()},
          {"frames", s.frames},
          {"steering", {{"accepted", s.accepted}, {"forbidden", s.forbidden}, {"invalid", s.invalid}, {"busy", s.busy},
                        {"placements", s.placements}, {"faults", s.faults}, {"clock_changes", s.clock_changes}}},
          {"http", {{"connections", h.connections}, {"pages", h.pages}, {"streams", h.streams},
                    {"messages_sent", h.messages_sent}, {"frames_skipped", h.latest_skipped},
                    {"refused_busy", h.refused_busy}, {"bad_requests", h.bad_requests}}}};
}

}  // namespace

Result<nlohmann::json> run_match(const MatchRunOptions& options, const MatchRunHooks& hooks) {
  if (options.inproc_agents && !hooks.inproc) {
    return Error{"in-process agents: this program was built without them (no server::inproc_agents())"};
  }
  if (options.inproc_threads != 1 && options.inproc_threads != 2) {
    return Error{"in-process agents: inproc_threads " + std::to_string(options.inproc_threads) + " is not 1 or 2"};
  }
  // Declared first, so it outlives the world and the link that share their work with it.
  std::unique_ptr<HelperThread> helper;
  ExternalTeams externals;
  Result<MatchSetup> setup_result = setup_match(options, externals.factory(options));
  if (!setup_result) return setup_result.error();
  MatchSetup& setup = setup_result.value();
  field::World& world = *setup.world;
  if (options.inproc_agents && options.inproc_threads == 2) {
    helper = std::make_unique<HelperThread>();
    world.share_steps_with(helper.get());
  }
  Match& match = *setup.match;
  const TickLoopConfig loop_config{options.control_period, TickLoopConfig{}.vision_period_s};

  Result<Recording> recording_result = open_recording(options, setup, loop_config.vision_period_s);
  if (!recording_result) return recording_result.error();
  Recording& recording = recording_result.value();
  // SSL outputs stamp their messages with the Unix time the match's sim time 0 stands for.
  const double epoch_s = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  ClockPace pace;  // realtime: the simulation control may change it
  Result<SslEndpoints> ssl_result = open_ssl(options, setup, externals, loop_config.vision_period_s, epoch_s, &pace);
  if (!ssl_result) {
    if (recording.recorder) (void)recording.recorder->finish("the match could not start: " + ssl_result.error().message);
    return ssl_result.error();
  }
  SslEndpoints& ssl = ssl_result.value();
  std::unique_ptr<view::LiveView> live;
  if (options.view.enabled) {
    Result<std::unique_ptr<view::LiveView>> opened = open_view(options, setup, loop_config);
    if (!opened) {
      if (recording.recorder) (void)recording.recorder->finish("the match could not start: " + opened.error().message);
      return opened.error();
    }
    live = std::move(opened).value();
    if (hooks.view_ready) hooks.view_ready(live->steering_link(), live->watching_link());
  }
  Result<Agents> agents_result = connect_agents(options, hooks, setup, helper.get());
  if (!agents_result) {
    if (recording.recorder) (void)recording.recorder->finish("the match could not start: " + agents_result.error().message);
    return agents_result.error();
  }
  Agents& agents = agents_result.value();
  AgentHub* hub = agents.hub.get();

  Result<TickLoop> created = TickLoop::create(world, agents.link(), match, loop_config);
  if (!created) return created.error();
  TickLoop& loop = created.value();
  ProgressLine progress(match, options.progress_interval_s, hooks.progress);
  loop.observe(progress);
  if (recording.recorder) loop.observe(*recording.recorder);
  MotorTimeoutList timeouts(match);
  loop.observe(timeouts);
  if (ssl.vision) loop.observe(*ssl.vision);
  if (ssl.simulation_control) loop.take_requests_from(*ssl.simulation_control);
  if (ssl.grsim) loop.take_requests_from(*ssl.grsim);
  std::unique_ptr<RefereeFollower> follower;
  if (ssl.referee_input) {
    follower = std::make_unique<RefereeFollower>(match, std::move(ssl.referee_input));
    loop.take_requests_from(*follower);
  }
  ExternalFeed external_feed(externals, options.match.robots_per_team);
  if (externals.blue || externals.yellow) loop.observe(external_feed);
  std::unique_ptr<RefereeOutput> referee_output;
  if (ssl.referee_publisher) {
    referee_output = std::make_unique<RefereeOutput>(match, std::move(ssl.referee_publisher));
    loop.observe(*referee_output);
  }

  if (live) {
    loop.observe(*live);
    loop.take_requests_from(*live);
  }

  const double max_s = 2 * options.match.referee.half_s + 1.0;
  if (ssl.synchronous) loop.take_requests_from(*ssl.synchronous);
  const ClockRun run = ssl.synchronous ? ClockRun{ssl.synchronous->serve(loop, world, max_s, hooks.stop)}
                                       : run_clock(loop, options.clock, max_s, hooks.stop, &pace, live.get());
  const bool stopped = hooks.stop != nullptr && *hooks.stop;
  if (live) live->finish(world, stopped ? "stopped" : match.finished() ? "final whistle" : "time limit");
  if (recording.recorder && recording.recorder->halted()) {
    if (hub) hub->send_match_over("the match log could not be written");
    char when[64];
    std::snprintf(when, sizeof when, "%.2f", world.time_s());
    return Error{recording.recorder->status().error().message + "; the match was stopped at t = " + when +
                 " s (the log holds what was written before)"};
  }
  if (hub) hub->send_match_over(stopped ? "the match was stopped" : "final whistle");
  nlohmann::json summary = match_summary(options, setup, loop, hub, timeouts, run, stopped);
  if (helper) {
    // How much of the shareable work the helper thread did take half of (HelperThread's trials).
    summary["inproc_helper"] = {{"shared_pieces", helper->shared_pieces()}, {"alone_pieces", helper->alone_pieces()}};
  }
  add_ssl_summary(summary, options, ssl, externals, follower.get(), referee_output.get(), pace);
  if (live) summary["view"] = view_summary(*live);
  if (recording.recorder) {
    MatchRecorder& recorder = *recording.recorder;
    const bool went_quiet = ssl.synchronous && ssl.synchronous->stats().went_quiet;
    if (Status s = recorder.finish(stopped      ? "stopped"
                                   : went_quiet ? "the synchronous client went quiet"
                                   : match.finished() ? "final whistle"
                                                      : "time limit");
        !s) {
      return s.error();
    }
    const replay::LogWriterStats stats = recording.log->stats();
    summary["log"] = {{"path", options.log_path}, {"bytes", stats.file_bytes}, {"payload_bytes", stats.payload_bytes},
                      {"records", stats.records}, {"frames", recorder.frames()}, {"events", recorder.events()},
                      {"append_waits", stats.append_waits}, {"tick_thread_s", recorder.recording_s()},
                      {"writer_cpu_s", stats.writer_cpu_s}};
  }
  return summary;
}

}  // namespace omni::server
