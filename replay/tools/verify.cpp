#include "replay/tools/verify.hpp"

#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>

#include "replay/format/control_codec.hpp"
#include "replay/format/log_reader.hpp"
#include "replay/tools/recording.hpp"
#include "server/runtime/agent_link.hpp"
#include "server/record/match_log.hpp"
#include "server/runtime/tick_loop.hpp"
#include "strategy/plugin_loader.hpp"

namespace omni::replay {
namespace {

// The log, read forward once: control blocks for the link, frames for the checker.
class LogStream {
 public:
  explicit LogStream(LogReader& reader)
      : reader_(reader),
        frames_(wheel_counts(reader.header()), control_period_s(reader.header())),
        control_(wheel_counts(reader.header())) {}

  // Reads records until `want` holds something or the log ends.
  template <typename Want>
  bool fill(Want want) {
    LogRecord record;
    while (!want()) {
      if (!problem_.empty() || !reader_.next(&record)) {
        if (problem_.empty() && !reader_.stop().clean) {
          problem_ = "offset " + std::to_string(reader_.stop().offset) + ": " + reader_.stop().reason;
        }
        ended_ = true;
        return false;
      }
      if (record.type == RecordType::frame) {
        proto::log::Frame frame;
        WorldFrame decoded;
        if (!frame.ParseFromString(record.payload)) {
          problem_ = "offset " + std::to_string(record.offset) + ": frame does not parse";
          continue;
        }
        if (Status s = frames_.decode(frame, &decoded); !s) {
          problem_ = "offset " + std::to_string(record.offset) + ": " + s.error().message;
          continue;
        }
        newest_frame_tick_ = decoded.tick;
        control_after_frame_ = false;
        pending_frames_.push_back(std::move(decoded));
        ++frames_read_;
      } else if (record.type == RecordType::events) {
        proto::log::Events events;
        if (!events.ParseFromString(record.payload)) {
          problem_ = "offset " + std::to_string(record.offset) + ": events record does not parse";
          continue;
        }
        for (const proto::log::Event& e : events.events()) {
          if (e.kind() == "link_given_up" || e.kind() == "link_restored") link_events_.push_back(e);
          if (e.kind() == server::to_string(server::EventKind::outside_order) ||
              e.kind() == server::to_string(server::EventKind::outside_placement) ||
              e.kind() == server::to_string(server::EventKind::referee_call) ||
              e.kind() == server::to_string(server::EventKind::outside_fault)) {
            outside_events_.push_back(e);
          }
        }
      } else if (record.type == RecordType::control) {
        if (frames_read_ > 0) control_after_frame_ = true;
        proto::log::ControlBlock block;
        if (!block.ParseFromString(record.payload)) {
          problem_ = "offset " + std::to_string(record.offset) + ": control block does not parse";
          continue;
        }
        if (Status s = control_.load(block); !s) {
          problem_ = "offset " + std::to_string(record.offset) + ": " + s.error().message;
          continue;
        }
      }
    }
    return true;
  }

  /// True once everything the live run recorded at vision tick `tick` has been read: the
  /// frame of that tick and the records after it, up to the next control block.
  bool read_through_vision_tick(std::uint64_t tick) const {
    return frames_read_ > 0 && newest_frame_tick_ >= tick && (control_after_frame_ || newest_frame_tick_ > tick);
  }
  /// The link's give-ups and restorations read so far, oldest first (taken by the caller).
  std::deque<proto::log::Event>& link_events() { return link_events_; }
  /// The outside inputs read so far, in the order the live run made them (taken by the caller).
  std::deque<proto::log::Event>& outside_events() { return outside_events_; }
  ControlBlockDecoder& control() { return control_; }
  std::deque<WorldFrame>& frames() { return pending_frames_; }
  bool ended() const { return ended_; }
  const std::string& problem() const { return problem_; }
  std::uint64_t frames_read() const { return frames_read_; }

 private:
  LogReader& reader_;
  FrameDecoder frames_;
  ControlBlockDecoder control_;
  std::deque<WorldFrame> pending_frames_;
  std::deque<proto::log::Event> link_events_;
  std::deque<proto::log::Event> outside_events_;
  std::uint64_t newest_frame_tick_ = 0;
  bool control_after_frame_ = false;
  bool ended_ = false;
  std::string problem_;
  std::uint64_t frames_read_ = 0;
};

// The agents, as the log remembers them: their answers, the answers the live loop refused,
// and the robots the live link had given up on (its link_given_up / link_restored events).
class ReplayLink final : public server::AgentLink {
 public:
  ReplayLink(LogStream& stream, const field::World& world, const server::Match& match)
      : stream_(stream),
        world_(world),
        match_(match),
        robots_(static_cast<std::size_t>(world.robot_count())),
        refused_(std::make_unique<bool[]>(robots_)) {}

  std::span<const std::string> given_up_at(std::uint64_t tick) override {
    // Everything the live run recorded at this vision tick has to be read first.
    (void)stream_.fill([&] { return stream_.read_through_vision_tick(tick); });
    auto& link_events = stream_.link_events();
    while (!link_events.empty() && link_events.front().tick() <= tick) {
      const proto::log::Event& e = link_events.front();
      if (given_up_.empty()) given_up_.resize(static_cast<std::size_t>(world_.robot_count()));
      for (int r = 0; r < world_.robot_count(); ++r) {
        if (server::to_string(match_.team_of(r)) == e.team() && match_.number_of(r) == e.robot()) {
          given_up_[static_cast<std::size_t>(r)] =
              e.kind() == server::to_string(server::EventKind::link_given_up) ? e.detail() : std::string();
        }
      }
      link_events.pop_front();
    }
    return given_up_;
  }
  std::span<const bool> refused_upstream() const override {
    return {refused_.get(), robots_};
  }

  void exchange(std::span<const proto::ControlTick> ticks, std::span<proto::WheelOutput> outputs,
                std::span<bool> received) override {
    if (ticks.empty()) return;
    const std::uint64_t tick = ticks[0].tick();
    ControlBlockDecoder& control = stream_.control();
    if (!stream_.fill([&] { return control.has_tick(); }) || control.tick() != tick) {
      if (!exhausted_) {
        exhausted_ = true;
        exhausted_at_ = tick;
      }
      for (std::size_t i = 0; i < received.size(); ++i) received[i] = false;
      return;
    }
    control.advance();
    for (int r = 0; r < world_.robot_count(); ++r) {
      const auto i = static_cast<std::size_t>(r);
      received[i] = control.received(r);
      refused_[i] = false;
      if (!received[i]) continue;
      const LoggedAnswer& answer = control.answer(r);
      proto::WheelOutput& out = outputs[i];
      out.set_tick(tick - answer.output_tick_lag);
      out.clear_voltage_v();
      const field::MotorSpec& motor = world_.robot_spec(r).motor;
      for (int w = 0; w < world_.robot(r).wheel_count; ++w) {
        out.add_voltage_v(field::pwm_voltage(motor, answer.duty[static_cast<std::size_t>(w)]));
      }
      refused_[i] = answer.refused;
      out.set_kick_speed_mps(answer.kick_speed_mps);
      out.set_dribbler_on(answer.dribbler_on);
      proto::AgentStatus& status = *out.mutable_status();
      status.mutable_wheel_health()->CopyFrom(answer.status.wheel_health());
      if (answer.status.has_capability()) {
        *status.mutable_capability() = answer.status.capability();
      } else {
        status.clear_capability();
      }
    }
  }
  bool exhausted() const { return exhausted_; }
  std::uint64_t exhausted_at() const { return exhausted_at_; }

 private:
  LogStream& stream_;
  const field::World& world_;
  const server::Match& match_;
  std::size_t robots_;
  std::unique_ptr<bool[]> refused_;  // per robot, for the last exchange (std::vector<bool> cannot be a span)
  std::vector<std::string> given_up_;   // per robot, from the log's link events (empty: none yet)
  bool exhausted_ = false;
  std::uint64_t exhausted_at_ = 0;
};

// What outside software did to the live match — an external team's orders, teleports, an
// outside game controller's calls, the live view's drags and faults — as the log recorded
// it, made again at the same command phase (a request source: drained first, as the live
// sources were). The link has read the log through the vision tick by then (given_up_at
// comes first).
class LoggedInputs final : public server::RequestSource {
 public:
  LoggedInputs(LogStream& stream, server::Match& match, ControlPeriod period) : stream_(stream), match_(match), period_(period) {}

  void drain(const field::World& world, server::Requests& requests) override {
    const std::uint64_t tick = period_.tick_at(world.time_s());
    auto& events = stream_.outside_events();
    while (!events.empty() && events.front().tick() <= tick && problem_.empty()) {
      const proto::log::Event& logged = events.front();
      server::MatchEvent e;
      e.time_s = world.time_s();
      e.team = logged.team();
      e.robot = logged.robot();
      e.detail = logged.detail();
      e.values.assign(logged.values().begin(), logged.values().end());
      Status applied = Status::success();
      if (logged.kind() == server::to_string(server::EventKind::outside_placement)) {
        e.kind = server::EventKind::outside_placement;
        applied = server::apply_outside_placement(e, requests);
      } else if (logged.kind() == server::to_string(server::EventKind::outside_fault)) {
        e.kind = server::EventKind::outside_fault;
        applied = server::apply_outside_fault(e, requests);
      } else if (logged.kind() == server::to_string(server::EventKind::referee_call)) {
        e.kind = server::EventKind::referee_call;
        Result<server::RefereeCall> call = server::referee_call_of(e);
        if (call) {
          match_.follow_referee(call.value(), world.time_s());
          requests.report(std::move(e));
        } else {
          applied = call.error();
        }
      } else {
        const server::TeamColor team = logged.team() == "yellow" ? server::TeamColor::yellow : server::TeamColor::blue;
        if (e.values.size() != 5 || (logged.team() != "blue" && logged.team() != "yellow")) {
          applied = Error{"an outside order needs a team and vx, vy, ω, kick, dribbler"};
        } else {
          applied = match_.set_replayed_order(team, logged.robot(),
                                              {e.values[0], e.values[1], e.values[2], e.values[3], e.values[4] != 0.0});
        }
      }
      if (!applied) {
        char at[96];
        std::snprintf(at, sizeof at, "t = %.3f s (tick %llu): the recorded %s ", world.time_s(),
                      static_cast<unsigned long long>(logged.tick()), logged.kind().c_str());
        problem_ = at + std::string("cannot be made again: ") + applied.error().message;
      }
      events.pop_front();
    }
  }
  /// Why a recorded input could not be made again ("" if every one could).
  const std::string& problem() const { return problem_; }

 private:
  LogStream& stream_;
  server::Match& match_;
  ControlPeriod period_;
  std::string problem_;
};

std::string describe_difference(const WorldFrame& recorded, const WorldFrame& now, const proto::log::LogHeader& header) {
  // The body whose position differs most (then velocity), in the log's resolution.
  double worst = -1;
  std::string text;
  char line[400];
  for (std::size_t r = 0; r < recorded.robots.size() && r < now.robots.size(); ++r) {
    const RobotFrame& a = recorded.robots[r];
    const RobotFrame& b = now.robots[r];
    // A heading error counts as the distance the chassis edge moves.
    const double radius = static_cast<int>(r) < header.robots_size() ? header.robots(static_cast<int>(r)).chassis_radius_m() : 0.0;
    const double d = std::hypot(a.x_m - b.x_m, a.y_m - b.y_m) +
                     std::abs(std::remainder(a.orientation_rad - b.orientation_rad, 6.283185307179586)) * radius +
                     1e-3 * std::hypot(a.vx_mps - b.vx_mps, a.vy_mps - b.vy_mps) + (a.present != b.present ? 1.0 : 0.0);
    if (d > worst) {
      worst = d;
      std::snprintf(line, sizeof line,
                    "robot %s: recorded (x %.3f m, y %.3f m, heading %.3f rad, v %.3f/%.3f m/s%s), re-simulated "
                    "(x %.3f m, y %.3f m, heading %.3f rad, v %.3f/%.3f m/s%s)",
                    robot_name(header, r).c_str(), a.x_m, a.y_m, a.orientation_rad, a.vx_mps, a.vy_mps,
                    a.present ? "" : ", off the field", b.x_m, b.y_m, b.orientation_rad, b.vx_mps, b.vy_mps,
                    b.present ? "" : ", off the field");
      text = line;
    }
  }
  const double ball = std::hypot(recorded.ball.x_m - now.ball.x_m, recorded.ball.y_m - now.ball.y_m) +
                      1e-3 * std::hypot(recorded.ball.vx_mps - now.ball.vx_mps, recorded.ball.vy_mps - now.ball.vy_mps);
  if (ball > worst) {
    std::snprintf(line, sizeof line, "ball: recorded (x %.3f m, y %.3f m, v %.3f/%.3f m/s), re-simulated (x %.3f m, y %.3f m, v %.3f/%.3f m/s)",
                  recorded.ball.x_m, recorded.ball.y_m, recorded.ball.vx_mps, recorded.ball.vy_mps, now.ball.x_m,
                  now.ball.y_m, now.ball.vx_mps, now.ball.vy_mps);
    text = line;
    worst = ball;
  }
  if (worst <= 0.0) {
    // Equal at the log's resolution: the first wheel that differs, or below the resolution.
    for (std::size_t r = 0; r < recorded.robots.size() && r < now.robots.size(); ++r) {
      const RobotFrame& a = recorded.robots[r];
      const RobotFrame& b = now.robots[r];
      for (int w = 0; w < a.wheel_count; ++w) {
        const auto k = static_cast<std::size_t>(w);
        if (a.wheel_speed_radps[k] != b.wheel_speed_radps[k] || a.voltage_v[k] != b.voltage_v[k]) {
          std::snprintf(line, sizeof line,
                        "robot %s wheel %d: recorded (%.2f rad/s, %.3f V), re-simulated (%.2f rad/s, %.3f V)",
                        robot_name(header, r).c_str(), w + 1, a.wheel_speed_radps[k], a.voltage_v[k],
                        b.wheel_speed_radps[k], b.voltage_v[k]);
          return line;
        }
      }
    }
    return "every body is equal at the log's resolution (1 mm); the difference is smaller";
  }
  return text;
}

// What the server decided that differs between a recorded and a re-simulated frame of the
// same world ("" if nothing does), at the log's resolution.
std::string describe_decisions(const WorldFrame& recorded, const WorldFrame& now, const proto::log::LogHeader& header) {
  char line[300];
  if (recorded.blue_goals != now.blue_goals || recorded.yellow_goals != now.yellow_goals) {
    std::snprintf(line, sizeof line, "the score: recorded %d:%d, re-simulated %d:%d", recorded.blue_goals, recorded.yellow_goals,
                  now.blue_goals, now.yellow_goals);
    return line;
  }
  for (std::size_t r = 0; r < recorded.robots.size() && r < now.robots.size(); ++r) {
    const RobotFrame& a = recorded.robots[r];
    const RobotFrame& b = now.robots[r];
    if (a.cmd_vx_mps != b.cmd_vx_mps || a.cmd_vy_mps != b.cmd_vy_mps || a.cmd_omega_radps != b.cmd_omega_radps) {
      std::snprintf(line, sizeof line, "robot %s's command: recorded (%.3f, %.3f m/s, %.3f rad/s), re-simulated (%.3f, %.3f m/s, %.3f rad/s)",
                    robot_name(header, r).c_str(), a.cmd_vx_mps, a.cmd_vy_mps, a.cmd_omega_radps, b.cmd_vx_mps, b.cmd_vy_mps,
                    b.cmd_omega_radps);
      return line;
    }
    if (a.health != b.health) {
      std::snprintf(line, sizeof line, "robot %s's health: recorded %s, re-simulated %s", robot_name(header, r).c_str(),
                    strategy::to_string(static_cast<strategy::RobotHealth>(a.health)),
                    strategy::to_string(static_cast<strategy::RobotHealth>(b.health)));
      return line;
    }
  }
  return "";
}

// Checks each frame the re-simulation reaches against the log (an observer of the loop).
class FrameChecker final : public server::TickObserver {
 public:
  FrameChecker(const server::Match& match, LogStream& stream, const proto::log::LogHeader& header, ControlPeriod period)
      : match_(match), stream_(stream), header_(header), period_(period) {}

  void at_vision(const server::TickRecord& record, const field::World& world) override {
    const std::uint64_t tick = record.tick;
    auto& frames = stream_.frames();
    if (!stream_.fill([&] { return !frames.empty(); })) {
      done_ = true;
      return;
    }
    WorldFrame recorded = std::move(frames.front());
    frames.pop_front();
    if (recorded.tick != tick) {
      diverged_ = true;
      char line[200];
      std::snprintf(line, sizeof line, "t = %.3f s: the log's next frame is at tick %llu, the re-simulation is at tick %llu",
                    world.time_s(), static_cast<unsigned long long>(recorded.tick), static_cast<unsigned long long>(tick));
      divergence_ = line;
      return;
    }
    ++checked_;
    last_time_s_ = world.time_s();
    const WorldFrame now =
        quantised(server::capture_frame(world, match_, record.outputs, record.commands, tick, period_));
    if (recorded.state_hash == world.state_hash()) {
      // The world is the same; so must be what the server decided: each robot's command
      // (the strategies', an outside team's recorded orders, the monitor's adaptation), its
      // health, the score.
      const std::string decided = describe_decisions(recorded, now, header_);
      if (decided.empty()) return;
      diverged_ = true;
      char head[120];
      std::snprintf(head, sizeof head, "t = %.3f s (tick %llu): the same world, but ", world.time_s(),
                    static_cast<unsigned long long>(tick));
      divergence_ = head + decided;
      return;
    }
    diverged_ = true;
    char head[160];
    std::snprintf(head, sizeof head, "t = %.3f s (tick %llu): state hash %016llx recorded, %016llx re-simulated; ",
                  world.time_s(), static_cast<unsigned long long>(tick), static_cast<unsigned long long>(recorded.state_hash),
                  static_cast<unsigned long long>(world.state_hash()));
    divergence_ = head + describe_difference(recorded, now, header_);
  }
  bool halted() const override { return done_ || diverged_; }

  bool diverged() const { return diverged_; }
  const std::string& divergence() const { return divergence_; }
  std::uint64_t checked() const { return checked_; }
  double last_time_s() const { return last_time_s_; }

 private:
  const server::Match& match_;
  LogStream& stream_;
  const proto::log::LogHeader& header_;
  ControlPeriod period_;
  bool done_ = false;
  bool diverged_ = false;
  std::string divergence_;
  std::uint64_t checked_ = 0;
  double last_time_s_ = 0;
};

}  // namespace

// The strategy to re-simulate a team with: a built-in by its recorded name; a plug-in only
// from the path the user named (the log's path is shown, never loaded).
Status choose_strategy(const char* team, const std::string& given, std::string* strategy) {
  if (strategy::is_plugin_path(*strategy)) {
    if (given.empty()) {
      return Error{std::string("the ") + team + " team played the plug-in strategy '" + *strategy +
                   "'; a log never decides which code runs: name the library to re-simulate it with, --plugin " + team +
                   "=PATH"};
    }
    *strategy = given;
  } else if (!given.empty()) {
    return Error{std::string("--plugin ") + team + ": the " + team + " team played the built-in strategy '" + *strategy +
                 "', not a plug-in"};
  }
  return Status::success();
}

Result<VerifyReport> verify_log(const std::string& path, const VerifyPlugins& plugins) {
  Result<LogKind> kind = detect_log_kind(path);
  if (!kind) return kind.error();
  if (kind.value() == LogKind::ssl) return Error{"'" + path + "' is an SSL log: only omniteam match logs can be re-simulated"};
  Result<LogReader> opened = LogReader::open(path);
  if (!opened) return opened.error();
  LogReader& reader = opened.value();
  Result<server::MatchRunOptions> options = server::options_from_header(reader.header());
  if (!options) return Error{"'" + path + "': " + options.error().message};
  if (Status s = choose_strategy("blue", plugins.blue, &options.value().match.blue); !s) {
    return Error{"'" + path + "': " + s.error().message};
  }
  if (Status s = choose_strategy("yellow", plugins.yellow, &options.value().match.yellow); !s) {
    return Error{"'" + path + "': " + s.error().message};
  }
  // Outside inputs are in the log (as events) since outside_inputs_recorded; an older log
  // of a match that took them cannot be re-simulated.
  const server::MatchRunOptions& o = options.value();
  const char* outside = o.match.blue == server::kExternalStrategy || o.match.yellow == server::kExternalStrategy
                            ? "outside software's commands (an external team)"
                        : o.match.referee.external     ? "an outside game controller's calls (referee external)"
                        : o.simulation_control.enabled ? "the simulation control's teleports"
                        : o.grsim.enabled              ? "grSim's packets"
                        : o.synchronous.enabled        ? "a synchronous client's steps and commands"
                        : o.view.enabled               ? "the live view's drags and faults"
                                                       : nullptr;
  if (outside != nullptr && !reader.header().outside_inputs_recorded()) {
    return Error{"'" + path + "': the match took " + outside + ", and the omniteam that wrote this log (" +
                 reader.header().software() + ") did not record them, so it cannot be re-simulated"};
  }
  // A team played from outside is re-simulated from its recorded orders: its strategy,
  // here, only stands in (it is not run).
  const server::StrategyFactory factory = [](const std::string& name, server::TeamColor) {
    return strategy::make_strategy(name == server::kExternalStrategy ? std::string("idle") : name);
  };
  Result<server::MatchSetup> setup = server::setup_match(options.value(), factory);
  if (!setup) return Error{"'" + path + "': the match cannot be rebuilt: " + setup.error().message};
  field::World& world = *setup.value().world;
  if (static_cast<int>(reader.header().robots_size()) != world.robot_count()) {
    return Error{"'" + path + "': the header lists " + std::to_string(reader.header().robots_size()) +
                 " robots; the rebuilt match has " + std::to_string(world.robot_count())};
  }
  LogStream stream(reader);
  server::Match& match = *setup.value().match;
  for (const server::TeamColor team : {server::TeamColor::blue, server::TeamColor::yellow}) {
    if (match.strategy_name(team) == server::kExternalStrategy) match.replay_orders_of(team);
  }
  ReplayLink link(stream, world, match);
  LoggedInputs inputs(stream, match, options.value().control_period);
  FrameChecker checker(match, stream, reader.header(), options.value().control_period);
  server::TickLoopConfig config;
  config.control_period = options.value().control_period;
  if (reader.header().vision_period_s() > 0) config.vision_period_s = reader.header().vision_period_s();
  Result<server::TickLoop> loop = server::TickLoop::create(world, link, match, config);
  if (!loop) return Error{"'" + path + "': " + loop.error().message};
  loop.value().observe(checker);
  loop.value().take_requests_from(inputs);
  const double max_s = 2 * options.value().match.referee.half_s + 1.0;
  const std::uint64_t max_ticks = config.control_period.ticks_in(max_s);
  while (loop.value().control_tick() < max_ticks && !loop.value().finished() && !link.exhausted()) loop.value().tick();

  VerifyReport report;
  report.frames_checked = checker.checked();
  report.frames_in_log = stream.frames_read();
  report.sim_time_s = checker.last_time_s();
  report.matches = !checker.diverged() && checker.checked() > 0;
  report.divergence = checker.diverged() ? checker.divergence() : checker.checked() == 0 ? "the log holds no frame" : "";
  if (!inputs.problem().empty()) {
    report.matches = false;
    report.divergence = inputs.problem() + (report.divergence.empty() ? "" : "; then " + report.divergence);
  }
  if (!stream.problem().empty()) {
    report.note = "the log ends early: " + stream.problem();
  } else if (!reader.index()) {
    // Cut exactly at a record boundary, or never closed (a killed server): the records
    // read, but the log's end is missing, so the whole match is not proven.
    report.note = "the log ends early: it was never closed (" + reader.index_problem() + ")";
  }
  return report;
}

}  // namespace omni::replay
