#include "replay/tools/html_viewer.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

namespace omni::replay {

void ViewerBuilder::add(const proto::log::LogHeader& header, const WorldFrame& frame) {
  (void)header;
  // Frames at up to 30 per second of play.
  if (truncated_ || frame.time_s - last_s_ < 1.0 / 30 - 1e-3) return;
  if (columns_.numbers() + ViewerColumns::numbers_of(frame) > kViewerMaxNumbers) {
    truncated_ = true;
    return;
  }
  last_s_ = frame.time_s;
  columns_.add(frame);
}

void ViewerBuilder::write_page(const Recording& rec, std::ostream& out) const {
  nlohmann::json data = viewer_description(rec.header);
  if (truncated_) {
    char shown[96];
    std::snprintf(shown, sizeof shown, " (the first %.0f s of play: the rest is beyond the viewer's size)", last_s_);
    data["title"] = data["title"].get<std::string>() + shown;
  }
  nlohmann::json events = nlohmann::json::array();
  for (const proto::log::Event& e : rec.events) events.push_back({e.time_s(), e.kind(), e.team(), e.robot(), e.detail()});
  data["events"] = events;
  write_viewer_page(out, ViewerMode::replay, std::move(data), columns_, rec.header.robots_size());
}

Status ViewerBuilder::write(const Recording& recording, const std::string& html_path) const {
  std::ofstream out(html_path, std::ios::trunc);
  if (!out) return Error{"'" + html_path + "': cannot create: " + std::strerror(errno)};
  write_page(recording, out);
  out.close();
  if (!out) return Error{"'" + html_path + "': write failed"};
  return Status::success();
}

std::string html_viewer(const Recording& recording) {
  ViewerBuilder builder;
  for (const WorldFrame& frame : recording.frames) builder.add(recording.header, frame);
  std::ostringstream page;
  builder.write_page(recording, page);
  return page.str();
}

Status write_html_viewer(const std::string& log_path, const std::string& html_path) {
  ViewerBuilder builder;
  Result<Recording> recording =
      read_recording(log_path, [&](const proto::log::LogHeader& header, const WorldFrame& frame) { builder.add(header, frame); });
  if (!recording) return recording.error();
  return builder.write(recording.value(), html_path);
}

}  // namespace omni::replay
