#pragma once
// Where and how the live SSL-Vision output goes (proto/match_config.proto SslVisionConfig):
// the options a match runs with, apart from the publisher that acts on them.

#include <string>

#include "core/result.hpp"
#include "server/ssl/udp_sender.hpp"

namespace omni::server::ssl {

enum class OutputMode { off, unicast, multicast };
const char* to_string(OutputMode mode);

/// 127.0.0.1:10020, where grSim and the ER-Force simulator send vision.
inline constexpr UdpAddress kDefaultUnicastVision{0x7f000001u, 10020};
/// 224.5.23.2:10020 (ssl-vision itself sends on port 10006).
inline constexpr UdpAddress kDefaultMulticastVision{0xe0051702u, 10020};

/// Where and how vision goes out (proto/match_config.proto SslVisionConfig).
struct VisionOutputOptions {
  OutputMode mode = OutputMode::off;
  UdpAddress address = kDefaultUnicastVision;
  double rate_hz = 60.0;          ///< frames per camera per second of sim time
  int cameras = 1;                ///< 1, 2, 4 or 8
  double camera_overlap_m = 0.4;
  std::string multicast_interface;  ///< multicast: the interface's IPv4 address (empty: the route's)
  double drop_probability = 0.0;    ///< each detection left out independently
  /// Errors name what is wrong: a rate outside (0, 1000] Hz, a camera count, a unicast
  /// mode with a multicast address or the other way round, a drop probability outside 0 … 1.
  Status check() const;
};

}  // namespace omni::server::ssl
