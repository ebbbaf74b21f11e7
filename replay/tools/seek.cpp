#include "replay/tools/seek.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>

namespace omni::replay {
namespace {

// Reads frames from the reader's position; calls `take` for each decoded frame until it
// returns false. Returns the number decoded; damage ends reading (note says where).
template <typename Take>
std::uint64_t read_frames(LogReader& reader, FrameDecoder& decoder, std::string* note, Take take) {
  LogRecord record;
  std::uint64_t decoded = 0;
  while (reader.next(&record)) {
    if (record.type != RecordType::frame) continue;
    proto::log::Frame frame;
    WorldFrame world;
    if (!frame.ParseFromString(record.payload)) {
      *note = "frame at offset " + std::to_string(record.offset) + " does not parse";
      return decoded;
    }
    if (Status s = decoder.decode(frame, &world); !s) {
      *note = "offset " + std::to_string(record.offset) + ": " + s.error().message;
      return decoded;
    }
    ++decoded;
    if (!take(std::move(world))) return decoded;
  }
  if (!reader.stop().clean) {
    *note = "reading stopped at offset " + std::to_string(reader.stop().offset) + ": " + reader.stop().reason;
  }
  return decoded;
}

// Positions the reader at the last keyframe at or before `tick` (index), or leaves it at
// the start. True if the index was used.
bool position_before(LogReader& reader, std::uint64_t tick, std::string* note) {
  if (!reader.index() || reader.index()->keyframes_size() == 0) {
    *note = "no index (" + reader.index_problem() + "): scanned from the start";
    return false;
  }
  const auto& keyframes = reader.index()->keyframes();
  auto it = std::upper_bound(keyframes.begin(), keyframes.end(), tick,
                             [](std::uint64_t t, const proto::log::IndexEntry& e) { return t < e.tick(); });
  if (it != keyframes.begin()) --it;
  reader.seek(it->offset());
  return true;
}

}  // namespace

Result<double> parse_time(const std::string& text) {
  std::string t = text;
  if (!t.empty() && t.back() == 's') t.pop_back();
  double minutes = 0;
  if (const auto colon = t.find(':'); colon != std::string::npos) {
    const std::string minutes_text = t.substr(0, colon);
    char* end = nullptr;
    minutes = std::strtod(minutes_text.c_str(), &end);
    if (colon == 0 || *end != '\0') return Error{"'" + text + "' is not a time (e.g. 41.5s or 1:05)"};
    t = t.substr(colon + 1);
  }
  char* end = nullptr;
  const double seconds = std::strtod(t.c_str(), &end);
  if (t.empty() || *end != '\0' || !std::isfinite(seconds) || !std::isfinite(minutes) || seconds < 0 || minutes < 0) {
    return Error{"'" + text + "' is not a time (e.g. 41.5s or 1:05)"};
  }
  // Longer than any match log (about 115 days): refused rather than overflow a tick count.
  if (minutes * 60 + seconds > 1e7) return Error{"'" + text + "' is later than any log can reach (at most 10000000 s)"};
  return minutes * 60 + seconds;
}

Result<std::size_t> find_robot(const proto::log::LogHeader& header, const std::string& name) {
  const auto colon = name.find(':');
  if (colon == std::string::npos) return Error{"robot '" + name + "': expected team:number, e.g. blue:3"};
  const std::string team = name.substr(0, colon);
  const std::string number = name.substr(colon + 1);
  if (team != "blue" && team != "yellow") return Error{"robot '" + name + "': team '" + team + "' is not blue or yellow"};
  for (int i = 0; i < header.robots_size(); ++i) {
    if (header.robots(i).team() == team && std::to_string(header.robots(i).number()) == number) {
      return static_cast<std::size_t>(i);
    }
  }
  return Error{"robot '" + name + "': the log has no " + team + " robot number " + number};
}

Result<SeekResult> frame_at(const std::string& path, double time_s) {
  Result<LogKind> kind = detect_log_kind(path);
  if (!kind) return kind.error();
  SeekResult result;
  if (kind.value() == LogKind::ssl) {
    // Streamed: the last frame at or before the moment (the first, before it).
    bool found = false;
    Result<Recording> recording = read_recording(path, [&](const proto::log::LogHeader&, const WorldFrame& f) {
      if (!found || f.time_s <= time_s) result.frame = f;
      found = true;
    });
    if (!recording) return recording.error();
    if (!found) return Error{"'" + path + "': no vision frame in the log"};
    result.header = recording.value().header;
    result.note = "SSL log: read from the start";
    result.frames_decoded = recording.value().frame_count;
    return result;
  }
  Result<LogReader> opened = LogReader::open(path);
  if (!opened) return opened.error();
  LogReader& reader = opened.value();
  result.header = reader.header();
  const double period = control_period_s(reader.header());
  const auto tick = static_cast<std::uint64_t>(std::max(0.0, std::floor(time_s / period + 1e-9)));
  result.used_index = position_before(reader, tick, &result.note);
  FrameDecoder decoder(wheel_counts(reader.header()), period);
  bool found = false;
  std::string stop_note;
  result.frames_decoded = read_frames(reader, decoder, &stop_note, [&](WorldFrame&& frame) {
    if (found && frame.tick > tick) return false;
    result.frame = std::move(frame);
    found = true;
    return true;
  });
  if (!stop_note.empty()) result.note += (result.note.empty() ? "" : "; ") + stop_note;
  if (!found) return Error{"'" + path + "': no frame could be read" + (result.note.empty() ? "" : " (" + result.note + ")")};
  return result;
}

Result<RobotSeries> robot_series(const std::string& path, const std::string& robot, double from_s, double to_s) {
  if (to_s < from_s) return Error{"--to comes before --from"};
  Result<LogKind> kind = detect_log_kind(path);
  if (!kind) return kind.error();
  RobotSeries series;
  if (kind.value() == LogKind::ssl) {
    // Streamed: the robot is found in the header (complete before the first frame), and
    // only its samples in the interval are kept.
    std::optional<std::size_t> index;
    std::string problem;
    Result<Recording> recording = read_recording(path, [&](const proto::log::LogHeader& header, const WorldFrame& f) {
      if (!index && problem.empty()) {
        Result<std::size_t> found = find_robot(header, robot);
        if (!found) {
          problem = found.error().message;
        } else {
          index = found.value();
        }
      }
      if (index && f.time_s >= from_s - 1e-9 && f.time_s <= to_s + 1e-9 && *index < f.robots.size()) {
        series.samples.push_back({f.time_s, f.robots[*index]});
      }
    });
    if (!recording) return recording.error();
    series.header = recording.value().header;
    Result<std::size_t> found = find_robot(series.header, robot);
    if (!found) return found.error();
    series.robot = found.value();
    return series;
  }
  Result<LogReader> opened = LogReader::open(path);
  if (!opened) return opened.error();
  LogReader& reader = opened.value();
  series.header = reader.header();
  Result<std::size_t> index = find_robot(series.header, robot);
  if (!index) return index.error();
  series.robot = index.value();
  const double period = control_period_s(reader.header());
  const auto from_tick = static_cast<std::uint64_t>(std::max(0.0, std::ceil(from_s / period - 1e-9)));
  (void)position_before(reader, from_tick, &series.note);
  FrameDecoder decoder(wheel_counts(reader.header()), period);
  std::string stop_note;
  (void)read_frames(reader, decoder, &stop_note, [&](WorldFrame&& frame) {
    if (frame.time_s > to_s + 1e-9) return false;
    if (frame.time_s >= from_s - 1e-9) series.samples.push_back({frame.time_s, frame.robots[series.robot]});
    return true;
  });
  if (!stop_note.empty()) series.note += (series.note.empty() ? "" : "; ") + stop_note;
  return series;
}

}  // namespace omni::replay
