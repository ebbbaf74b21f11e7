#pragma once
// The match viewer: one self-contained HTML file (no network access, no external
// script) with the recording embedded. The field to scale, robots with number, heading
// and a health colour, the ball with a short trail, a time slider, play/pause and speed,
// a clickable event list, and for a selected robot plots of its wheel speeds, slip
// residual and health over the match.
//
// The page opens at the moment in its URL fragment (viewer.html#t=41.5&robot=blue:3)
// and keeps a machine-readable account of what it drew in <pre id="probe"> (for the
// viewer's own test and for scripts).

#include <string>

#include "kinematics/result.hpp"
#include "replay/tools/recording.hpp"

namespace omni::replay {

/// Canvas geometry: pixels per metre and the margin, the same in the page and its test.
inline constexpr double kViewerPixelsPerMetre = 100.0;
inline constexpr double kViewerMarginPx = 10.0;

/// The page for a recording (frames are embedded at up to 30 per second of play).
std::string html_viewer(const Recording& recording);

/// Writes the viewer of a recording. Errors: the file cannot be written.
Status write_html_viewer(const Recording& recording, const std::string& html_path);
/// Reads the log (either kind) and writes the viewer. Errors: unreadable log, unwritable file.
Status write_html_viewer(const std::string& log_path, const std::string& html_path);

}  // namespace omni::replay
