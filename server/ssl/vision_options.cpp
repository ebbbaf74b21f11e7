#include "server/ssl/vision_options.hpp"

#include <cmath>

#include "core/checks.hpp"

namespace omni::server::ssl {

const char* to_string(OutputMode mode) {
  switch (mode) {
    case OutputMode::off: return "off";
    case OutputMode::unicast: return "unicast";
    case OutputMode::multicast: return "multicast";
  }
  return "?";
}

Status VisionOutputOptions::check() const {
  if (!(std::isfinite(rate_hz) && rate_hz > 0 && rate_hz <= 1000)) {
    return Error{"rate_hz: " + number_text(rate_hz) + " Hz is not in (0, 1000]"};
  }
  if (cameras != 1 && cameras != 2 && cameras != 4 && cameras != 8) {
    return Error{"cameras: " + std::to_string(cameras) + "; the SSL fields' layouts have 1, 2, 4 or 8"};
  }
  if (!(std::isfinite(camera_overlap_m) && camera_overlap_m >= 0 && camera_overlap_m <= 2)) {
    return Error{"camera_overlap_m: " + number_text(camera_overlap_m) + " m is not 0 … 2"};
  }
  if (!(std::isfinite(drop_probability) && drop_probability >= 0 && drop_probability <= 1)) {
    return Error{"vision_drop_probability: " + number_text(drop_probability) + " is not 0 … 1"};
  }
  if (mode == OutputMode::multicast && !address.multicast()) {
    return Error{"address: " + address.text() + " is not a multicast address (224.0.0.0 … 239.255.255.255) for mode multicast"};
  }
  if (mode == OutputMode::unicast && address.multicast()) {
    return Error{"address: " + address.text() + " is a multicast address; mode multicast sends there (it is opt-in)"};
  }
  if (mode != OutputMode::multicast && !multicast_interface.empty()) {
    return Error{"multicast_interface: " + multicast_interface + " is for mode multicast only"};
  }
  return Status::success();
}

}  // namespace omni::server::ssl
