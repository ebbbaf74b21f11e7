#pragma once
// The match viewer page, one for both uses: the replay tools embed a whole recording in it
// (a self-contained file, `omniteam replay --html`), and the server's live view serves it
// with no frames and streams them in as the match runs (`--view PORT`, server/view). The
// drawing — field, robots with their own wheels, health ring, heading and number, the ball
// with its trail, the selected robot's plots with axes, units and a wheel legend, the event
// list that follows the play — is the same script in both; each mode adds its controls
// (replay: slider, play and speed; live: pause, step, speed, drags and fault injection).
//
// The page keeps a machine-readable account of what it drew in <pre id="probe"> (for the
// viewer's tests and for scripts).

#include <cstdint>
#include <deque>
#include <ostream>
#include <vector>

#include <nlohmann/json.hpp>

#include "proto/match_log.pb.h"
#include "replay/format/frame_codec.hpp"

namespace omni::replay {

/// Canvas geometry: pixels per metre (the most; the page scales down to fit its window)
/// and the margin, the same in the page and its tests.
inline constexpr double kViewerPixelsPerMetre = 100.0;
inline constexpr double kViewerMarginPx = 10.0;

/// The page's frames, column by column, in whole numbers: t [s, 3 decimals], tick, ball x,
/// y [mm], game state, score (blue, yellow); per frame and robot: present, x, y [mm],
/// heading [mrad], health, slip residual [mm/s]; per robot, frame after frame, each wheel's
/// speed [0.01 rad/s], voltage [10 mV] and current [10 mA], each within ±327.67 (16 bits:
/// a wheel turns at most ≈ 200 rad/s, a motor sees at most its 24 V and 9 A). Stored in
/// chunks (no vector's doubling slack): a long recording costs what it holds.
class ViewerColumns {
 public:
  /// Numbers `frame` adds (what a page's size is counted in).
  static std::size_t numbers_of(const WorldFrame& frame);
  /// Adds a frame; the robots are the first frame's (a later frame with fewer: absent).
  void add(const WorldFrame& frame);
  std::size_t frames() const { return t_.size(); }
  std::size_t numbers() const { return numbers_; }
  /// Forgets the frames, keeps the storage and the robots.
  void clear();
  /// {"t":[…],"tick":[…],…}: one wheel list per robot of `robots` (empty for a robot no
  /// frame had). Numbers only: nothing in it can end a script element.
  void write_json(std::ostream& out, int robots) const;

 private:
  std::deque<double> t_;
  std::deque<std::uint64_t> tick_;
  std::deque<std::int32_t> ball_, state_, score_, robot_ints_;
  std::vector<std::deque<std::int16_t>> speeds_, volts_, amps_;
  std::size_t numbers_ = 0;
};

/// The page's description of a match, from its log header (the live view makes one for
/// the match it serves): field, robots (team, number, chassis radius, wheel count, motor
/// axis angles — at most kMaxFrameWheels, finite only), floor patches, a title.
nlohmann::json viewer_description(const proto::log::LogHeader& header);

enum class ViewerMode {
  replay,  ///< the description has "events"; the frames are the recording's
  live,    ///< no frames: the page reads them from the server's stream ("stream", "steer")
};

/// Writes the page: `description` (viewer_description's, with what the mode adds) and the
/// frames, embedded where no markup can end them early.
void write_viewer_page(std::ostream& out, ViewerMode mode, nlohmann::json description, const ViewerColumns& frames,
                       int robots);

}  // namespace omni::replay
