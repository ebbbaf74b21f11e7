#pragma once
// A recorded match, from an .omlog or an SSL log file, read in one streaming pass: the
// header, the events, how the log ended and where reading stopped are kept; the world
// frames are handed one at a time to a FrameVisitor (the summary, the viewer and the SSL
// export each take what they need), so what a tool holds does not grow with the log.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "proto/match_log.pb.h"
#include "replay/format/frame_codec.hpp"
#include "replay/format/log_reader.hpp"

namespace omni::replay {

enum class LogKind { omlog, ssl };

/// Called with each frame as it is read, with the log's header (complete by then, for an
/// SSL log too). Nothing keeps the frame after the call.
using FrameVisitor = std::function<void(const proto::log::LogHeader& header, const WorldFrame& frame)>;

/// Events kept in a Recording; beyond, they are counted (events_not_kept), not kept.
inline constexpr std::size_t kMaxEventsKept = 100000;

struct Recording {
  LogKind kind = LogKind::omlog;
  proto::log::LogHeader header;
  std::uint64_t frame_count = 0;
  std::optional<WorldFrame> first_frame;
  std::optional<WorldFrame> last_frame;
  /// Every frame, only when read with KeepFrames::yes (tests, small logs); the tools stream.
  std::vector<WorldFrame> frames;
  std::vector<proto::log::Event> events;  ///< the first kMaxEventsKept (outside orders not among them)
  std::uint64_t events_not_kept = 0;
  /// outside_order events: an external team's orders, each time one changed (up to 60 a
  /// second per robot) — inputs for `--verify`, counted here, not kept with the match's events.
  std::uint64_t outside_orders = 0;
  std::optional<proto::log::LogEnd> end;  ///< a closed log's ending
  ReadStop stop;                          ///< where and why reading ended
  std::uint64_t records = 0;              ///< records read, the header's included (as the writer counts them); SSL: messages
  std::uint64_t control_blocks = 0;
  std::uint64_t file_bytes = 0;

  /// Takes one more frame: counts it, keeps the first and the last (and all, if asked).
  void note_frame(const WorldFrame& frame, bool keep_all);
  /// Takes one more event, or counts it once kMaxEventsKept are kept (an outside order: counted).
  void note_event(proto::log::Event event);
};

enum class KeepFrames { no, yes };

/// What the file is, from its first bytes. Errors: unreadable, or neither kind (the
/// message says what the first bytes are not).
Result<LogKind> detect_log_kind(const std::string& path);

/// Reads a whole log of either kind in one pass (an SSL log: two, the first for the
/// robots it saw), handing every frame to `visit`. A damaged or cut log is read up to the
/// damage (stop says where and why); errors only when nothing can be read (not a log,
/// another version, no header).
Result<Recording> read_recording(const std::string& path, const FrameVisitor& visit = {},
                                 KeepFrames keep = KeepFrames::no);

/// Reads an .omlog's frames, events and end (LogReader positioned after the header);
/// damage ends reading and is recorded in out->stop.
void read_omlog_records(LogReader& reader, Recording* out, const FrameVisitor& visit = {},
                        KeepFrames keep = KeepFrames::no);

/// The sim-time length of a control tick for the header (1 ms when unset).
double control_period_s(const proto::log::LogHeader& header);
/// Per robot wheel counts, from the header.
std::vector<int> wheel_counts(const proto::log::LogHeader& header);
/// "blue 3"
std::string robot_name(const proto::log::LogHeader& header, std::size_t robot);

}  // namespace omni::replay
