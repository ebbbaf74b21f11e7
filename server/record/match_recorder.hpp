#pragma once
// Records a match as it runs (DESIGN.md "Match logs"): decorators around the tick loop's
// agent link (every control tick: the agents' outputs) and its scenario (every vision
// tick: a world frame and the new events), writing through a replay::LogWriter. The
// tick thread only encodes and hands over; the writer thread compresses and writes.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "replay/format/control_codec.hpp"
#include "replay/format/frame_codec.hpp"
#include "replay/format/log_writer.hpp"
#include "server/runtime/agent_link.hpp"
#include "server/record/match_log.hpp"

namespace omni::server {

class MatchRecorder {
 public:
  /// world, match and writer must outlive the recorder. A run of at least min_missed_run
  /// control ticks without an answer from a robot is a lost_packets event: 1 in lockstep
  /// (every miss cost a deadline); more in realtime, where an answer that comes a tick
  /// late is normal. Errors: more robots than a log holds.
  static Result<std::unique_ptr<MatchRecorder>> create(replay::LogWriter& writer, const field::World& world,
                                                       const Match& match, std::vector<ScheduledFault> faults,
                                                       double control_period_s, int min_missed_run = 1);

  /// After the exchange of control tick `tick`.
  void record_outputs(std::uint64_t tick, std::span<const proto::WheelOutput> outputs, std::span<const bool> received);
  /// At a vision tick, before the match decides: which robots the link gave up on (the
  /// monitor takes them out), so that a re-simulation sees the same. Each change is a
  /// link_given_up (detail: the reason) or link_restored event at this tick.
  void record_link_state(std::uint64_t tick, std::span<const std::string> given_up);
  /// At a vision tick, after the match decided the commands.
  void record_frame(std::uint64_t tick, const ScenarioContext& context, std::span<const HighLevelCommand> commands);
  /// Writes what is pending, the index and closes the log. `ended`: why the match ended.
  Status finish(std::string ended);

  /// The writer's sticky error (polled each vision tick to stop the match).
  Status status() const { return writer_.status(); }
  std::uint64_t frames() const { return frames_; }
  /// Wall time the tick thread spent recording (outputs, frames, events) so far [s].
  double recording_s() const { return recording_s_; }
  std::uint64_t events() const { return events_written_; }

 private:
  MatchRecorder(replay::LogWriter& writer, const field::World& world, const Match& match,
                std::vector<ScheduledFault> faults, double control_period_s, int min_missed_run);
  void write_events(bool final);
  void flush_block();
  void end_missed_run(int robot, const char* until);  // a lost_packets event for the run of misses

  replay::LogWriter& writer_;
  const field::World& world_;
  const Match& match_;
  std::vector<ScheduledFault> faults_;
  std::vector<bool> fault_logged_;
  double control_period_s_;
  std::uint64_t min_missed_run_;
  replay::ControlBlockEncoder block_;
  replay::FrameEncoder frames_encoder_;
  std::vector<std::int32_t> duties_;
  std::size_t match_events_logged_ = 0;
  std::vector<std::uint64_t> missed_since_;  // per robot: first tick of the current run of misses
  std::vector<std::uint64_t> missed_count_;
  std::vector<proto::log::Event> pending_events_;
  std::vector<std::string> link_given_up_;  // per robot, as last recorded
  std::uint64_t frames_ = 0;
  std::uint64_t events_written_ = 0;
  std::uint64_t last_tick_ = 0;
  double recording_s_ = 0.0;
};

/// The link, recording every exchange.
class RecordingLink final : public AgentLink {
 public:
  RecordingLink(AgentLink& inner, MatchRecorder& recorder) : inner_(inner), recorder_(recorder) {}
  void exchange(std::span<const proto::ControlTick> ticks, std::span<proto::WheelOutput> outputs,
                std::span<bool> received) override;
  std::span<const std::string> given_up() const override { return inner_.given_up(); }

 private:
  AgentLink& inner_;
  MatchRecorder& recorder_;
};

/// The scenario, recording a frame after each command phase; finishes the match when
/// the log cannot be written.
class RecordingScenario final : public Scenario {
 public:
  RecordingScenario(Scenario& inner, MatchRecorder& recorder, double control_period_s)
      : inner_(inner), recorder_(recorder), control_period_s_(control_period_s) {}
  void command(field::World& world, const ScenarioContext& context, std::span<HighLevelCommand> commands) override;
  bool finished() const override { return failed_ || inner_.finished(); }
  bool failed() const { return failed_; }

 private:
  Scenario& inner_;
  MatchRecorder& recorder_;
  double control_period_s_;
  bool failed_ = false;
};

}  // namespace omni::server
