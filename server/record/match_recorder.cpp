#include "server/record/match_recorder.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace omni::server {
namespace {

using Clock = std::chrono::steady_clock;

// Adds the wall time of its scope to *total.
class ScopeTimer {
 public:
  explicit ScopeTimer(double* total) : total_(total), start_(Clock::now()) {}
  ~ScopeTimer() { *total_ += std::chrono::duration<double>(Clock::now() - start_).count(); }
  ScopeTimer(const ScopeTimer&) = delete;
  ScopeTimer& operator=(const ScopeTimer&) = delete;

 private:
  double* total_;
  Clock::time_point start_;
};

std::vector<int> wheel_counts(const field::World& world) {
  std::vector<int> counts;
  for (int i = 0; i < world.robot_count(); ++i) counts.push_back(world.robot(i).wheel_count);
  return counts;
}

}  // namespace

Result<std::unique_ptr<MatchRecorder>> MatchRecorder::create(replay::LogWriter& writer, const field::World& world,
                                                             const Match& match, std::vector<ScheduledFault> faults,
                                                             ControlPeriod control_period, int min_missed_run) {
  if (world.robot_count() > replay::kMaxLoggedRobots) {
    return Error{"match log: " + std::to_string(world.robot_count()) + " robots; a log holds at most " +
                 std::to_string(replay::kMaxLoggedRobots)};
  }
  return std::unique_ptr<MatchRecorder>(
      new MatchRecorder(writer, world, match, std::move(faults), control_period, min_missed_run));
}

MatchRecorder::MatchRecorder(replay::LogWriter& writer, const field::World& world, const Match& match,
                             std::vector<ScheduledFault> faults, ControlPeriod control_period, int min_missed_run)
    : writer_(writer),
      world_(world),
      match_(match),
      faults_(std::move(faults)),
      fault_logged_(faults_.size(), false),
      control_period_(control_period),
      min_missed_run_(static_cast<std::uint64_t>(std::max(1, min_missed_run))),
      block_(wheel_counts(world)),
      frames_encoder_(kKeyframeInterval),
      missed_since_(static_cast<std::size_t>(world.robot_count()), 0),
      missed_count_(static_cast<std::size_t>(world.robot_count()), 0) {
  duties_.reserve(replay::kMaxDutyWheels);
}

void MatchRecorder::after_tick(const TickRecord& record, const field::World& world) {
  (void)world;
  const ScopeTimer timer(&recording_s_);
  const std::uint64_t tick = record.tick;
  last_tick_ = tick;
  block_.begin_tick(tick);
  for (int r = 0; r < world_.robot_count(); ++r) {
    const auto i = static_cast<std::size_t>(r);
    if (record.fates[i] == OutputFate::missed) {
      if (missed_count_[i]++ == 0) missed_since_[i] = tick;
      continue;
    }
    if (missed_count_[i] > 0) end_missed_run(r, "");
    const proto::WheelOutput& out = record.outputs[i];
    const field::MotorSpec& motor = world_.robot_spec(r).motor;
    const int wheels = world_.robot(r).wheel_count;
    // The first `wheels` voltages as PWM duties (missing ones 0); whether the loop applied
    // them is the record's fate.
    duties_.clear();
    for (int w = 0; w < wheels; ++w) {
      const double v = w < out.voltage_v_size() ? out.voltage_v(w) : 0.0;
      duties_.push_back(std::isfinite(v) ? field::pwm_duty(motor, v) : 0);
    }
    const std::uint64_t lag = tick >= out.tick() ? tick - out.tick() : 0;
    block_.add_answer(r, duties_, out.kick_speed_mps(), out.dribbler_on(), lag, out.status(),
                      record.fates[i] == OutputFate::refused);
  }
  for (const field::FieldEvent& f : record.field_events) {
    if (f.kind != field::FieldEvent::Kind::motor_timeout) continue;
    proto::log::Event e;  // rare: a silent agent, not every tick
    e.set_tick(tick);
    e.set_time_s(control_period_.time_at(tick + 1));
    e.set_kind(to_string(EventKind::motor_timeout));
    e.set_team(to_string(match_.team_of(f.robot)));
    e.set_robot(match_.number_of(f.robot));
    e.set_detail(kMotorTimeoutDetail);
    pending_events_.push_back(std::move(e));
  }
}

void MatchRecorder::end_missed_run(int robot, const char* until) {
  const auto i = static_cast<std::size_t>(robot);
  if (missed_count_[i] < min_missed_run_) {
    missed_count_[i] = 0;
    return;
  }
  proto::log::Event e;
  e.set_tick(missed_since_[i]);
  e.set_time_s(control_period_.time_at(missed_since_[i]));
  e.set_kind(to_string(EventKind::lost_packets));
  e.set_team(to_string(match_.team_of(robot)));
  e.set_robot(match_.number_of(robot));
  e.set_detail("no answer to " + std::to_string(missed_count_[i]) + " control tick(s)" + until);
  pending_events_.push_back(std::move(e));
  missed_count_[i] = 0;
}

void MatchRecorder::flush_block() {
  if (block_.empty()) return;
  (void)writer_.append(replay::RecordType::control, block_.block());
  block_.restart();
}

void MatchRecorder::write_events(std::span<const MatchEvent> events, bool final) {
  const double now = world_.time_s();
  for (std::size_t f = 0; f < faults_.size(); ++f) {
    if (fault_logged_[f] || faults_[f].time_s > now + 1e-9) continue;  // not yet due (or never, at the end)
    fault_logged_[f] = true;
    proto::log::Event e;
    e.set_time_s(faults_[f].time_s);
    e.set_tick(control_period_.tick_at(faults_[f].time_s));
    e.set_kind(to_string(EventKind::fault));
    e.set_team(to_string(match_.team_of(faults_[f].fault.robot)));
    e.set_robot(match_.number_of(faults_[f].fault.robot));
    e.set_detail("injected: " + faults_[f].text);
    pending_events_.push_back(std::move(e));
  }
  for (const MatchEvent& m : events) {
    proto::log::Event e;
    e.set_time_s(m.time_s);
    e.set_tick(control_period_.tick_at(m.time_s));
    e.set_kind(to_string(m.kind));
    e.set_team(m.team);
    e.set_robot(m.robot);
    e.set_detail(m.detail);
    for (double v : m.values) e.add_values(v);
    pending_events_.push_back(std::move(e));
  }
  if (final) {
    for (int r = 0; r < world_.robot_count(); ++r) {
      const auto i = static_cast<std::size_t>(r);
      if (missed_count_[i] > 0) end_missed_run(r, ", up to the end");
    }
  }
  if (pending_events_.empty()) return;
  proto::log::Events record;
  for (proto::log::Event& e : pending_events_) *record.add_events() = std::move(e);
  events_written_ += pending_events_.size();
  pending_events_.clear();
  (void)writer_.append(replay::RecordType::events, record);
}

void MatchRecorder::record_link_state(std::uint64_t tick, std::span<const std::string> given_up) {
  if (given_up.empty()) return;  // a link that never gives up
  if (link_given_up_.size() != given_up.size()) link_given_up_.resize(given_up.size());
  for (std::size_t r = 0; r < given_up.size(); ++r) {
    if (given_up[r] == link_given_up_[r]) continue;
    link_given_up_[r] = given_up[r];
    proto::log::Event e;
    e.set_tick(tick);
    e.set_time_s(control_period_.time_at(tick));
    e.set_kind(to_string(given_up[r].empty() ? EventKind::link_restored : EventKind::link_given_up));
    e.set_team(to_string(match_.team_of(static_cast<int>(r))));
    e.set_robot(match_.number_of(static_cast<int>(r)));
    e.set_detail(given_up[r].empty() ? "a fresh agent registered" : given_up[r]);
    pending_events_.push_back(std::move(e));
  }
}

void MatchRecorder::at_vision(const TickRecord& record, const field::World& world) {
  (void)world;
  record_link_state(record.tick, record.link_given_up);
  const ScopeTimer timer(&recording_s_);
  writer_.set_play_time(world_.time_s());  // bounds how much play the writer may trail by
  flush_block();
  capture_frame(world_, match_, record.outputs, record.commands, record.tick, control_period_, &frame_);
  frames_encoder_.encode(frame_, &encoded_);
  const bool keyframe = encoded_.keyframe();
  (void)writer_.append(replay::RecordType::frame, encoded_,
                       keyframe ? std::optional<std::uint64_t>(record.tick) : std::nullopt);
  ++frames_;
  write_events(record.events, false);
  if (!writer_.status().ok()) failed_ = true;
}

Status MatchRecorder::finish(std::string ended) {
  flush_block();
  write_events({}, true);
  proto::log::LogEnd end;
  end.set_ticks(last_tick_ + 1);
  end.set_duration_s(world_.time_s());
  end.set_blue_goals(static_cast<std::uint32_t>(match_.referee().goals(TeamColor::blue)));
  end.set_yellow_goals(static_cast<std::uint32_t>(match_.referee().goals(TeamColor::yellow)));
  end.set_frames(frames_);
  end.set_events(events_written_);
  end.set_state_hash(world_.state_hash());
  end.set_ended(std::move(ended));
  return writer_.close(end);
}

}  // namespace omni::server
