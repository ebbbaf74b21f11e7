#include "replay/tools/recording.hpp"

#include <cstring>
#include <fstream>

#include "replay/tools/ssl_log.hpp"

namespace omni::replay {

double control_period_s(const proto::log::LogHeader& header) {
  const double period = header.settings().control_period_s();
  return period > 0.0 ? period : 0.001;
}

std::vector<int> wheel_counts(const proto::log::LogHeader& header) {
  std::vector<int> counts;
  for (const proto::log::RobotInfo& robot : header.robots()) {
    counts.push_back(std::min(robot.description().axis_angles_rad_size(), kMaxFrameWheels));
  }
  return counts;
}

std::string robot_name(const proto::log::LogHeader& header, std::size_t robot) {
  if (robot >= static_cast<std::size_t>(header.robots_size())) return "robot " + std::to_string(robot);
  const proto::log::RobotInfo& info = header.robots(static_cast<int>(robot));
  return info.team() + " " + std::to_string(info.number());
}

Result<LogKind> detect_log_kind(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"'" + path + "': cannot open: " + std::strerror(errno)};
  char first[12] = {};
  in.read(first, sizeof first);
  const auto got = static_cast<std::size_t>(in.gcount());
  if (got >= 8 && std::memcmp(first, kLogMagic.data(), 8) == 0) return LogKind::omlog;
  if (got >= 12 && std::memcmp(first, "SSL_LOG_FILE", 12) == 0) return LogKind::ssl;
  return Error{"'" + path + "': offset 0: neither an omniteam match log (\"OMNILOG\") nor an SSL log file (\"SSL_LOG_FILE\")"};
}

void Recording::note_frame(const WorldFrame& frame, bool keep_all) {
  ++frame_count;
  if (!first_frame) first_frame = frame;
  last_frame = frame;
  if (keep_all) frames.push_back(frame);
}

void Recording::note_event(proto::log::Event event) {
  if (event.kind() == "outside_order") {
    ++outside_orders;
  } else if (events.size() < kMaxEventsKept) {
    events.push_back(std::move(event));
  } else {
    ++events_not_kept;
  }
}

void read_omlog_records(LogReader& reader, Recording* out, const FrameVisitor& visit, KeepFrames keep) {
  FrameDecoder decoder(wheel_counts(reader.header()), control_period_s(reader.header()));
  LogRecord record;
  while (reader.next(&record)) {
    ++out->records;
    switch (record.type) {
      case RecordType::frame: {
        proto::log::Frame frame;
        WorldFrame decoded;
        if (!frame.ParseFromString(record.payload)) {
          out->stop = {false, record.offset, "frame record does not parse"};
          return;
        }
        if (Status s = decoder.decode(frame, &decoded); !s) {
          out->stop = {false, record.offset, s.error().message};
          return;
        }
        if (visit) visit(out->header, decoded);
        out->note_frame(decoded, keep == KeepFrames::yes);
        break;
      }
      case RecordType::events: {
        proto::log::Events events;
        if (!events.ParseFromString(record.payload)) {
          out->stop = {false, record.offset, "events record does not parse"};
          return;
        }
        for (proto::log::Event& e : *events.mutable_events()) out->note_event(std::move(e));
        break;
      }
      case RecordType::control:
        ++out->control_blocks;
        break;
      default:
        break;
    }
  }
  out->stop = reader.stop();
  if (reader.index()) out->end = reader.index()->end();
}

Result<Recording> read_recording(const std::string& path, const FrameVisitor& visit, KeepFrames keep) {
  Result<LogKind> kind = detect_log_kind(path);
  if (!kind) return kind.error();
  if (kind.value() == LogKind::ssl) return read_ssl_log(path, visit, keep);
  Result<LogReader> reader = LogReader::open(path);
  if (!reader) return reader.error();
  Recording recording;
  recording.kind = LogKind::omlog;
  recording.header = reader.value().header();
  recording.file_bytes = reader.value().file_size();
  recording.records = 1;  // the header, which open() read
  read_omlog_records(reader.value(), &recording, visit, keep);
  return recording;
}

}  // namespace omni::replay
