#pragma once
// The match viewer as a file: one self-contained HTML page (no network access, no external
// script) with the recording embedded (the page itself: replay/viewer/viewer_page.hpp,
// shared with the server's live view). The field to scale, robots with number, heading
// and a health colour, the ball with a short trail, a time slider, play/pause and speed,
// a clickable event list, and for a selected robot plots of its wheel speeds, motor
// voltages and currents, slip residual and health over the match.
//
// The page opens at the moment in its URL fragment (viewer.html#t=41.5&robot=blue:3)
// and keeps a machine-readable account of what it drew in <pre id="probe"> (for the
// viewer's own test and for scripts).

#include <cstdint>
#include <ostream>
#include <string>

#include "core/result.hpp"
#include "replay/tools/recording.hpp"
#include "replay/viewer/viewer_page.hpp"

namespace omni::replay {

/// The viewer holds at most this many numbers of frame data (more would make a page no
/// browser opens; 16 million is about 25 minutes of 11 v 11 at 30 frames per second).
inline constexpr std::size_t kViewerMaxNumbers = 16'000'000;

/// The viewer's data, gathered frame by frame as a log streams past (30 frames per second
/// of play; beyond kViewerMaxNumbers the page shows the play up to there and says so).
class ViewerBuilder {
 public:
  void add(const proto::log::LogHeader& header, const WorldFrame& frame);
  /// The page: the recording's header and events, and the frames added.
  void write_page(const Recording& recording, std::ostream& out) const;
  /// The page to a file. Errors: it cannot be written.
  Status write(const Recording& recording, const std::string& html_path) const;
  bool truncated() const { return truncated_; }

 private:
  ViewerColumns columns_;
  double last_s_ = -1e9;
  bool truncated_ = false;
};

/// The page for a recording read with KeepFrames::yes.
std::string html_viewer(const Recording& recording);

/// Reads the log (either kind) in one streaming pass and writes the viewer. Errors:
/// unreadable log, unwritable file.
Status write_html_viewer(const std::string& log_path, const std::string& html_path);

}  // namespace omni::replay
