#include "replay/format/frame_codec.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace omni::replay {
namespace {

std::int32_t q(double value, double unit) {
  const double scaled = std::round(value / unit);
  if (!(scaled > -2.0e9)) return std::isnan(value) ? 0 : -2000000000;  // NaN → 0, saturate far out
  if (scaled > 2.0e9) return 2000000000;
  return static_cast<std::int32_t>(scaled);
}

double wrap(double angle) { return std::remainder(angle, 2 * std::numbers::pi); }

constexpr double kMm = 1e-3;
constexpr double kWheel = 1e-2;

void to_ints(const RobotFrame& r, std::vector<std::int32_t>* out) {
  out->push_back(r.present ? 1 : 0);
  out->push_back(q(r.x_m, kMm));
  out->push_back(q(r.y_m, kMm));
  out->push_back(q(wrap(r.orientation_rad), kMm));
  out->push_back(q(r.vx_mps, kMm));
  out->push_back(q(r.vy_mps, kMm));
  out->push_back(q(r.omega_radps, kMm));
  out->push_back(q(r.cmd_vx_mps, kMm));
  out->push_back(q(r.cmd_vy_mps, kMm));
  out->push_back(q(r.cmd_omega_radps, kMm));
  out->push_back(r.health);
  out->push_back(q(r.slip_residual_mps, kMm));
  out->push_back(r.watchdog_braking ? 1 : 0);
  for (int w = 0; w < r.wheel_count; ++w) {
    const auto i = static_cast<std::size_t>(w);
    out->push_back(q(r.wheel_speed_radps[i], kWheel));
    out->push_back(q(r.voltage_v[i], kWheel));
    out->push_back(q(r.current_a[i], kWheel));
    out->push_back(r.wheel_health[i]);
  }
}

void from_ints(const std::int32_t* in, int wheels, RobotFrame* r) {
  r->present = in[0] != 0;
  r->x_m = in[1] * kMm;
  r->y_m = in[2] * kMm;
  r->orientation_rad = in[3] * kMm;
  r->vx_mps = in[4] * kMm;
  r->vy_mps = in[5] * kMm;
  r->omega_radps = in[6] * kMm;
  r->cmd_vx_mps = in[7] * kMm;
  r->cmd_vy_mps = in[8] * kMm;
  r->cmd_omega_radps = in[9] * kMm;
  r->health = in[10];
  r->slip_residual_mps = in[11] * kMm;
  r->watchdog_braking = in[12] != 0;
  r->wheel_count = wheels;
  r->wheel_speed_radps.fill(0);
  r->voltage_v.fill(0);
  r->current_a.fill(0);
  r->wheel_health.fill(0);
  for (int w = 0; w < wheels; ++w) {
    const std::int32_t* wheel = in + kRobotFixedInts + kIntsPerWheel * w;
    const auto i = static_cast<std::size_t>(w);
    r->wheel_speed_radps[i] = wheel[0] * kWheel;
    r->voltage_v[i] = wheel[1] * kWheel;
    r->current_a[i] = wheel[2] * kWheel;
    r->wheel_health[i] = wheel[3];
  }
}

std::array<std::int32_t, 4> ball_ints(const BallFrame& b) {
  return {q(b.x_m, kMm), q(b.y_m, kMm), q(b.vx_mps, kMm), q(b.vy_mps, kMm)};
}

}  // namespace

WorldFrame quantised(const WorldFrame& frame) {
  WorldFrame out = frame;
  std::vector<std::int32_t> ints;
  for (RobotFrame& r : out.robots) {
    ints.clear();
    to_ints(r, &ints);
    from_ints(ints.data(), r.wheel_count, &r);
  }
  const auto b = ball_ints(frame.ball);
  out.ball = {b[0] * kMm, b[1] * kMm, b[2] * kMm, b[3] * kMm};
  return out;
}

proto::log::Frame FrameEncoder::encode(const WorldFrame& frame) {
  proto::log::Frame record;
  encode(frame, &record);
  return record;
}

void FrameEncoder::encode(const WorldFrame& frame, proto::log::Frame* out) {
  proto::log::Frame& record = *out;
  record.Clear();
  const bool keyframe = count_ % static_cast<std::uint64_t>(keyframe_interval_) == 0;
  ++count_;
  record.set_tick(frame.tick);
  record.set_keyframe(keyframe);
  record.set_state_hash(frame.state_hash);
  record.set_blue_goals(static_cast<std::uint32_t>(frame.blue_goals));
  record.set_yellow_goals(static_cast<std::uint32_t>(frame.yellow_goals));
  record.set_game_state(static_cast<std::uint32_t>(frame.game_state));
  ints_.clear();
  for (const RobotFrame& r : frame.robots) to_ints(r, &ints_);
  const auto ball = ball_ints(frame.ball);
  const bool delta = !keyframe && previous_robots_.size() == ints_.size();
  if (!keyframe && !delta) record.set_keyframe(true);  // a layout change: start afresh
  record.mutable_robots()->Reserve(static_cast<int>(ints_.size()));
  for (std::size_t i = 0; i < ints_.size(); ++i) {
    // Differences wrap in 32 bits (the decoder adds them back the same way).
    record.add_robots(delta ? static_cast<std::int32_t>(static_cast<std::uint32_t>(ints_[i]) -
                                                        static_cast<std::uint32_t>(previous_robots_[i]))
                            : ints_[i]);
  }
  for (std::size_t i = 0; i < 4; ++i) {
    record.add_ball(delta ? static_cast<std::int32_t>(static_cast<std::uint32_t>(ball[i]) -
                                                      static_cast<std::uint32_t>(previous_ball_[i]))
                          : ball[i]);
  }
  previous_robots_.swap(ints_);
  previous_ball_ = ball;
}

FrameDecoder::FrameDecoder(std::vector<int> wheel_counts, double control_period_s)
    : wheel_counts_(std::move(wheel_counts)), control_period_s_(control_period_s) {
  for (int w : wheel_counts_) ints_ += static_cast<std::size_t>(kRobotFixedInts + kIntsPerWheel * w);
  robots_.assign(ints_, 0);
}

Status FrameDecoder::decode(const proto::log::Frame& record, WorldFrame* out) {
  if (static_cast<std::size_t>(record.robots_size()) != ints_ || record.ball_size() != 4) {
    return Error{"frame at tick " + std::to_string(record.tick()) + " holds " + std::to_string(record.robots_size()) +
                 " robot numbers and " + std::to_string(record.ball_size()) + " ball numbers; the header's robots need " +
                 std::to_string(ints_) + " and 4"};
  }
  if (!record.keyframe() && !have_previous_) {
    return Error{"frame at tick " + std::to_string(record.tick()) + " is a difference frame without its keyframe"};
  }
  for (std::size_t i = 0; i < ints_; ++i) {
    const std::int32_t v = record.robots(static_cast<int>(i));
    robots_[i] = record.keyframe() ? v
                                   : static_cast<std::int32_t>(static_cast<std::uint32_t>(robots_[i]) +
                                                               static_cast<std::uint32_t>(v));
  }
  for (std::size_t i = 0; i < 4; ++i) {
    const std::int32_t v = record.ball(static_cast<int>(i));
    ball_[i] = record.keyframe() ? v
                                 : static_cast<std::int32_t>(static_cast<std::uint32_t>(ball_[i]) + static_cast<std::uint32_t>(v));
  }
  have_previous_ = true;
  out->tick = record.tick();
  out->time_s = static_cast<double>(record.tick()) * control_period_s_;
  out->state_hash = record.state_hash();
  out->blue_goals = static_cast<int>(record.blue_goals());
  out->yellow_goals = static_cast<int>(record.yellow_goals());
  out->game_state = static_cast<int>(record.game_state());
  out->robots.resize(wheel_counts_.size());
  std::size_t at = 0;
  for (std::size_t r = 0; r < wheel_counts_.size(); ++r) {
    from_ints(robots_.data() + at, wheel_counts_[r], &out->robots[r]);
    at += static_cast<std::size_t>(kRobotFixedInts + kIntsPerWheel * wheel_counts_[r]);
  }
  out->ball = {ball_[0] * kMm, ball_[1] * kMm, ball_[2] * kMm, ball_[3] * kMm};
  return Status::success();
}

}  // namespace omni::replay
