#pragma once
// Random access into a log: the world at a moment, reached through a closed log's index
// (the nearest keyframe before it, then at most one keyframe interval of frames), and a
// robot's series over an interval.

#include <string>
#include <vector>

#include "core/result.hpp"
#include "replay/format/frame_codec.hpp"
#include "replay/tools/recording.hpp"

namespace omni::replay {

struct SeekResult {
  WorldFrame frame;              ///< the last frame at or before the moment (the first, before it)
  proto::log::LogHeader header;
  bool used_index = false;       ///< false: the log has no index and was scanned from the start
  std::uint64_t frames_decoded = 0;
  std::string note;              ///< why the index was not used, or where reading stopped early
};

/// The world at time_s. Errors: the log cannot be opened, or holds no frame.
Result<SeekResult> frame_at(const std::string& path, double time_s);

struct RobotSample {
  double time_s = 0;
  RobotFrame robot;
};

struct RobotSeries {
  proto::log::LogHeader header;
  std::size_t robot = 0;         ///< index in the header
  std::vector<RobotSample> samples;
  std::string note;
};

/// "blue:3" → the robot's index in the header. Errors name the team or number.
Result<std::size_t> find_robot(const proto::log::LogHeader& header, const std::string& name);

/// Every frame of one robot with from_s ≤ t ≤ to_s (through the index where there is one).
Result<RobotSeries> robot_series(const std::string& path, const std::string& robot, double from_s, double to_s);

/// "41.5s", "41.5", "1:05" (min:s) → seconds. Errors say what the text is not.
Result<double> parse_time(const std::string& text);

}  // namespace omni::replay
