#pragma once
// The server's side of the match log: the header that describes a match completely
// (so a replay can rebuild it), the frame the recorder captures at vision rate, and the
// way back from a header to the options that ran the match.

#include <span>
#include <string>

#include "core/sim_time.hpp"
#include "proto/match_log.pb.h"
#include "replay/format/frame_codec.hpp"
#include "server/match/match_setup.hpp"

namespace omni::server {

inline constexpr int kKeyframeInterval = 60;  ///< one keyframe per second at 60 Hz vision

/// The header for a match about to run with these options and this setup.
proto::log::LogHeader make_log_header(const MatchRunOptions& options, const MatchSetup& setup, double vision_period_s);

/// The options that ran the match a header describes. Errors: a header from another
/// source (an imported SSL log), or values the server refuses.
Result<MatchRunOptions> options_from_header(const proto::log::LogHeader& header);

/// What the log records of this moment: ground truth, the commands just sent, each
/// agent's last status and the monitor's view.
replay::WorldFrame capture_frame(const field::World& world, const Match& match,
                                 std::span<const proto::WheelOutput> outputs, std::span<const HighLevelCommand> commands,
                                 std::uint64_t tick, ControlPeriod control_period);
/// The same into *frame, reusing its storage (the recorder's: nothing allocated per frame).
void capture_frame(const field::World& world, const Match& match, std::span<const proto::WheelOutput> outputs,
                   std::span<const HighLevelCommand> commands, std::uint64_t tick, ControlPeriod control_period,
                   replay::WorldFrame* frame);

}  // namespace omni::server
