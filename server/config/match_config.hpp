#pragma once
// The match configuration (proto/match_config.proto): read from protobuf text format,
// every default filled in, checked, and turned into the options a match runs with — and
// back, so that the log header holds the very configuration a match ran. Errors name the
// file, the line, the field's path and its value:
//   match.txtpb:12:5: blue.robots[1].wheel_angles_deg: 9 wheels; a robot has 3 … 8

#include <string>
#include <string_view>

#include "core/result.hpp"
#include "proto/match_config.pb.h"
#include "server/match/match_setup.hpp"

namespace omni::server {

/// A configuration as read, with where each of its fields was written (for messages).
struct LoadedConfig {
  proto::MatchConfig config;
  std::string name;          ///< the file's path, or "<command line>"
  struct Impl;               // the parser's field locations
  std::shared_ptr<const Impl> locations;
};

/// Parses protobuf text format. Errors: "NAME:LINE:COLUMN: what the parser found".
Result<LoadedConfig> parse_match_config(std::string_view text, const std::string& name);
/// Reads and parses a file. Errors also: the file cannot be read, or is larger than 1 MiB.
Result<LoadedConfig> read_match_config(const std::string& path);

/// The default configuration with every field filled in: a 6 v 6 match of the default
/// robot on a Division B field (what `omniteam config print` shows for an empty file).
proto::MatchConfig default_match_config();
/// `config` with every left-out field taken from the defaults (team robots: from the
/// default robot; per-robot entries keep only what differs, as written).
proto::MatchConfig effective_match_config(const proto::MatchConfig& config);

/// Checks the configuration and builds the options it describes. A configuration that
/// cannot be met (a wheel count outside 3 … 8, a degenerate layout, a robot wider than
/// the rules allow, a patch off the field, an unknown strategy name or clock, a fault on
/// a robot that does not exist, …) is refused with one line naming where
/// (`loaded.name:line:column`, when known), the field path and the value.
Result<MatchRunOptions> match_run_options(const LoadedConfig& loaded);
Result<MatchRunOptions> match_run_options(const proto::MatchConfig& config);

/// The configuration (every field filled in) that runs `options`: written to the log
/// header and handed from `omniteam match` to `omniteam-server`.
/// match_run_options(match_config_of(o)) runs the same match as o.
proto::MatchConfig match_config_of(const MatchRunOptions& options);

/// Text format, fields in schema order.
std::string to_text(const proto::MatchConfig& config);

/// The widest chassis the SSL rules allow: 0.18 m diameter.
inline constexpr double kMaxChassisRadiusM = 0.09;

}  // namespace omni::server
