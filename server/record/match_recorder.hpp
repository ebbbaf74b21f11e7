#pragma once
// Records a match as it runs (DESIGN.md "Match logs"): an observer of the tick loop's
// record — every control tick the agents' outputs and their fates, every vision tick a
// world frame and the tick's events — writing through a replay::LogWriter. The tick
// thread only encodes and hands over; the writer thread compresses and writes.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "replay/format/control_codec.hpp"
#include "replay/format/frame_codec.hpp"
#include "replay/format/log_writer.hpp"
#include "core/sim_time.hpp"
#include "server/runtime/tick_record.hpp"
#include "server/record/match_log.hpp"

namespace omni::server {

class MatchRecorder final : public TickObserver {
 public:
  /// world, match and writer must outlive the recorder. A run of at least min_missed_run
  /// control ticks without an answer from a robot is a lost_packets event: 1 in lockstep
  /// (every miss cost a deadline); more in realtime, where an answer that comes a tick
  /// late is normal. Errors: more robots than a log holds.
  static Result<std::unique_ptr<MatchRecorder>> create(replay::LogWriter& writer, const field::World& world,
                                                       const Match& match, std::vector<ScheduledFault> faults,
                                                       ControlPeriod control_period, int min_missed_run = 1);

  /// At a vision tick: the link's give-ups as they changed (a link_given_up or
  /// link_restored event each, so a re-simulation takes out the same robots), the frame,
  /// the tick's events and the faults that came due.
  void at_vision(const TickRecord& record, const field::World& world) override;
  /// Every tick: each robot's answer and what the loop did with it (record.fates).
  void after_tick(const TickRecord& record, const field::World& world) override;
  /// The log could not be written: the match stops (checked at vision ticks).
  bool halted() const override { return failed_; }
  /// Writes what is pending, the index and closes the log. `ended`: why the match ended.
  Status finish(std::string ended);

  /// The writer's sticky error.
  Status status() const { return writer_.status(); }
  std::uint64_t frames() const { return frames_; }
  /// Wall time the tick thread spent recording (outputs, frames, events) so far [s].
  double recording_s() const { return recording_s_; }
  std::uint64_t events() const { return events_written_; }

 private:
  MatchRecorder(replay::LogWriter& writer, const field::World& world, const Match& match,
                std::vector<ScheduledFault> faults, ControlPeriod control_period, int min_missed_run);
  void record_link_state(std::uint64_t tick, std::span<const std::string> given_up);
  void write_events(std::span<const MatchEvent> events, bool final);
  void flush_block();
  void end_missed_run(int robot, const char* until);  // a lost_packets event for the run of misses

  replay::LogWriter& writer_;
  const field::World& world_;
  const Match& match_;
  std::vector<ScheduledFault> faults_;
  std::vector<bool> fault_logged_;
  ControlPeriod control_period_;
  std::uint64_t min_missed_run_;
  replay::ControlBlockEncoder block_;
  replay::FrameEncoder frames_encoder_;
  replay::WorldFrame frame_;      // reused at every vision tick
  proto::log::Frame encoded_;     // reused at every vision tick
  std::vector<std::int32_t> duties_;
  std::vector<std::uint64_t> missed_since_;  // per robot: first tick of the current run of misses
  std::vector<std::uint64_t> missed_count_;
  std::vector<proto::log::Event> pending_events_;
  std::vector<std::string> link_given_up_;  // per robot, as last recorded
  std::uint64_t frames_ = 0;
  std::uint64_t events_written_ = 0;
  std::uint64_t last_tick_ = 0;
  double recording_s_ = 0.0;
  bool failed_ = false;
};

}  // namespace omni::server
