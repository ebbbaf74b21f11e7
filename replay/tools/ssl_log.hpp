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

#include <string>

#include "kinematics/result.hpp"
#include "replay/tools/recording.hpp"

namespace omni::replay {

inline constexpr int kSslVision2010 = 2;
inline constexpr int kSslReferee2013 = 3;
inline constexpr int kSslVision2014 = 4;
inline constexpr int kSslTracker2020 = 5;
inline constexpr int kSslIndex2021 = 6;

/// Errors: the file cannot be written.
Status export_ssl_log(const Recording& recording, const std::string& path);

/// Reads an SSL log. Errors: not an SSL log, an unsupported version; damage later in the
/// file ends reading (stop says where and why).
Result<Recording> read_ssl_log(const std::string& path);

}  // namespace omni::replay
