#pragma once
// SSL log files (ANCHORS.md): "SSL_LOG_FILE", int32 version 1, then per message an int64
// receive timestamp [ns], int32 type, int32 size and the payload, all big-endian. Types:
// 2 and 4 vision (SSL_WrapperPacket; omniteam writes 4), 3 referee, 5 tracker, 6 index.
//
// Export writes one vision packet per frame (field geometry first and once a second),
// millimetres and radians as ssl-vision does, and a referee message at 10 Hz and at every
// change. Import merges the cameras' detections into frames at up to 60 Hz and takes the
// score, stage and commands from the referee messages, so the summary, --at and the viewer
// work on real RoboCup logs too.

#include <fstream>
#include <optional>
#include <string>

#include "core/result.hpp"
#include "replay/tools/recording.hpp"

namespace omni::replay {

inline constexpr int kSslVision2010 = 2;
inline constexpr int kSslReferee2013 = 3;
inline constexpr int kSslVision2014 = 4;
inline constexpr int kSslTracker2020 = 5;
inline constexpr int kSslIndex2021 = 6;

/// Writes an SSL log frame by frame, so an export holds one frame whatever the log's length.
class SslLogWriter {
 public:
  /// Errors: the file cannot be created.
  static Result<SslLogWriter> create(const std::string& path);
  /// The next frame of the log whose header this is (the first call's header is used).
  void add(const proto::log::LogHeader& header, const WorldFrame& frame);
  /// Writes the last frame (stage POST_GAME if the log was closed) and closes the file.
  /// Errors: a write failed.
  Status finish(bool log_closed);
  std::uint64_t frames() const { return frames_ + (pending_ ? 1 : 0); }

 private:
  SslLogWriter() = default;
  void write(const WorldFrame& frame, bool last);
  std::string path_;
  std::ofstream out_;
  proto::log::LogHeader header_;
  bool have_header_ = false;
  std::optional<WorldFrame> pending_;
  std::uint64_t frames_ = 0;
  std::uint32_t counter_ = 0;
  int last_state_ = -1;
  int last_blue_ = -1;
  int last_yellow_ = -1;
  std::uint64_t command_time_us_ = 0;
};

/// A recording read with KeepFrames::yes, written as an SSL log. Errors: the file cannot be written.
Status export_ssl_log(const Recording& recording, const std::string& path);

/// Reads an SSL log in two streaming passes (the first finds the robots it holds, so the
/// header is complete before the first frame), handing each frame to `visit`. Errors: not
/// an SSL log, an unsupported version; damage later in the file ends reading (stop says
/// where and why).
Result<Recording> read_ssl_log(const std::string& path, const FrameVisitor& visit = {}, KeepFrames keep = KeepFrames::no);

}  // namespace omni::replay
