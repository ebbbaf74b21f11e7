#pragma once
// A recorded match in memory, from an .omlog or an SSL log file: the header, every world
// frame, the events, how the log ended and where reading stopped. What the summary, the
// viewer and the SSL export work from.

#include <optional>
#include <string>
#include <vector>

#include "kinematics/result.hpp"
#include "proto/match_log.pb.h"
#include "replay/format/frame_codec.hpp"
#include "replay/format/log_reader.hpp"

namespace omni::replay {

enum class LogKind { omlog, ssl };

struct Recording {
  LogKind kind = LogKind::omlog;
  proto::log::LogHeader header;
  std::vector<WorldFrame> frames;
  std::vector<proto::log::Event> events;
  std::optional<proto::log::LogEnd> end;  ///< a closed log's ending
  ReadStop stop;                          ///< where and why reading ended
  std::uint64_t records = 0;              ///< records read, the header's included (as the writer counts them); SSL: messages
  std::uint64_t control_blocks = 0;
  std::uint64_t file_bytes = 0;
};

/// What the file is, from its first bytes. Errors: unreadable, or neither kind (the
/// message says what the first bytes are not).
Result<LogKind> detect_log_kind(const std::string& path);

/// Reads a whole log of either kind. A damaged or cut log is read up to the damage
/// (stop says where and why); errors only when nothing can be read (not a log, another
/// version, no header).
Result<Recording> read_recording(const std::string& path);

/// Reads an .omlog's frames, events and end (LogReader positioned after the header);
/// damage ends reading and is recorded in out->stop.
void read_omlog_records(LogReader& reader, Recording* out);

/// The sim-time length of a control tick for the header (1 ms when unset).
double control_period_s(const proto::log::LogHeader& header);
/// Per robot wheel counts, from the header.
std::vector<int> wheel_counts(const proto::log::LogHeader& header);
/// "blue 3"
std::string robot_name(const proto::log::LogHeader& header, std::size_t robot);

}  // namespace omni::replay
