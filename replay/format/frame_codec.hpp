#pragma once
// World frames in the log: plain values (SI units) on one side, the Frame record's
// quantised integers on the other. Resolution: 1 mm, 1 mrad, 1 mm/s, 1 mrad/s,
// 0.01 rad/s wheel speed, 10 mV, 10 mA. A keyframe holds absolute numbers; the frames
// after it hold differences to the previous frame, so a reader starts at a keyframe.
//
// Per robot, in order: present, x, y, orientation, vx, vy, ω (field frame F), the command
// sent vx, vy, ω (robot frame R), health (strategy::RobotHealth), slip residual [mm/s],
// watchdog braking, then per wheel: speed, voltage, current, wheel health.

#include <array>
#include <cstdint>
#include <vector>

#include "core/result.hpp"
#include "proto/match_log.pb.h"

namespace omni::replay {

inline constexpr int kMaxFrameWheels = 8;
inline constexpr int kRobotFixedInts = 13;
inline constexpr int kIntsPerWheel = 4;

struct RobotFrame {
  bool present = true;
  double x_m = 0, y_m = 0, orientation_rad = 0;
  double vx_mps = 0, vy_mps = 0, omega_radps = 0;               ///< frame F
  double cmd_vx_mps = 0, cmd_vy_mps = 0, cmd_omega_radps = 0;   ///< the command sent, frame R
  int health = 0;                  ///< strategy::RobotHealth
  double slip_residual_mps = 0;    ///< the agent's ‖(I − D D⁺) m‖
  bool watchdog_braking = false;
  int wheel_count = 0;
  std::array<double, kMaxFrameWheels> wheel_speed_radps{};
  std::array<double, kMaxFrameWheels> voltage_v{};
  std::array<double, kMaxFrameWheels> current_a{};
  std::array<int, kMaxFrameWheels> wheel_health{};  ///< proto::WheelHealth as the agent reports it
  bool operator==(const RobotFrame&) const = default;
};

struct BallFrame {
  double x_m = 0, y_m = 0, vx_mps = 0, vy_mps = 0;
  bool operator==(const BallFrame&) const = default;
};

struct WorldFrame {
  std::uint64_t tick = 0;
  double time_s = 0;  ///< tick × control period
  std::uint64_t state_hash = 0;
  int blue_goals = 0, yellow_goals = 0;
  int game_state = 0;  ///< strategy::GameState
  std::vector<RobotFrame> robots;  ///< in the header's robot order
  BallFrame ball;
  bool operator==(const WorldFrame&) const = default;
};

/// Rounds a frame to the log's resolution (what a reader gets back).
WorldFrame quantised(const WorldFrame& frame);

class FrameEncoder {
 public:
  explicit FrameEncoder(int keyframe_interval) : keyframe_interval_(keyframe_interval < 1 ? 1 : keyframe_interval) {}
  /// The next record; every keyframe_interval-th (from the first) is a keyframe.
  proto::log::Frame encode(const WorldFrame& frame);
  /// The same into *record, reusing its storage (and the encoder's): once warm, encoding
  /// a frame of the same robots allocates nothing.
  void encode(const WorldFrame& frame, proto::log::Frame* record);

 private:
  int keyframe_interval_;
  std::uint64_t count_ = 0;
  std::vector<std::int32_t> ints_;  // this frame's, reused
  std::vector<std::int32_t> previous_robots_;
  std::array<std::int32_t, 4> previous_ball_{};
};

class FrameDecoder {
 public:
  /// wheel_counts: per robot, from the header.
  explicit FrameDecoder(std::vector<int> wheel_counts, double control_period_s);
  /// Decodes the next frame. Errors: a difference frame without its keyframe, a robot
  /// block of the wrong size.
  Status decode(const proto::log::Frame& record, WorldFrame* out);
  /// Forget the previous frame (after a seek, the next frame must be a keyframe).
  void reset() { have_previous_ = false; }

 private:
  std::vector<int> wheel_counts_;
  std::size_t ints_ = 0;
  double control_period_s_;
  bool have_previous_ = false;
  std::vector<std::int32_t> robots_;
  std::array<std::int32_t, 4> ball_{};
};

}  // namespace omni::replay
