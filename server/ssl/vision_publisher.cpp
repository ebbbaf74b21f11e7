#include "server/ssl/vision_publisher.hpp"

#include <algorithm>
#include <cmath>

#include "core/checks.hpp"

namespace omni::server::ssl {
namespace {

// Half a physics step: a capture due at t happens at the first tick ending at or after t.
constexpr double kTimeSlackS = 0.5e-3;

}  // namespace

Result<std::unique_ptr<VisionPublisher>> VisionPublisher::create(const VisionOutputOptions& options, const VisionRealism& realism,
                                                                 const field::World& world, std::vector<Robot> robots,
                                                                 double epoch_s) {
  if (options.mode == OutputMode::off) return Error{"vision output is off"};
  if (Status s = options.check(); !s) return s.error();
  if (static_cast<int>(robots.size()) != world.robot_count()) {
    return Error{"vision output: " + std::to_string(robots.size()) + " robot identities for a world of " +
                 std::to_string(world.robot_count()) + " robots"};
  }
  for (const Robot& r : robots) {
    if (r.number < 0 || r.number > 15) return Error{"vision output: robot number " + std::to_string(r.number) + " is not an SSL id 0 … 15"};
  }
  Result<std::vector<CameraView>> cameras = camera_layout(world.field(), options.cameras, options.camera_overlap_m);
  if (!cameras) return Error{"vision output: " + cameras.error().message};
  Result<UdpSender> sender = UdpSender::open(options.address, options.multicast_interface);
  if (!sender) return Error{"vision output: " + sender.error().message};
  double widest = 0;
  for (int i = 0; i < world.robot_count(); ++i) widest = std::max(widest, world.robot_spec(i).chassis_radius_m);
  VisionCapture capture(std::move(cameras).value(), std::move(robots), realism, options.drop_probability, epoch_s);
  return std::unique_ptr<VisionPublisher>(new VisionPublisher(options, std::move(capture), std::move(sender).value(),
                                                              geometry_packet(world.field(), world.ball_spec().radius_m, widest)));
}

VisionPublisher::VisionPublisher(const VisionOutputOptions& options, VisionCapture capture, UdpSender sender,
                                 proto::ssl::SSL_WrapperPacket geometry)
    : options_(options),
      capture_(std::move(capture)),
      sender_(std::move(sender)),
      geometry_bytes_(geometry.SerializeAsString()) {}

VisionStats VisionPublisher::stats() const {
  VisionStats s = stats_;
  s.frames = capture_.frames();
  s.dropped_detections = capture_.dropped();
  s.udp = sender_.stats();
  s.udp.datagrams += sent_before_.datagrams;
  s.udp.bytes += sent_before_.bytes;
  s.udp.failed += sent_before_.failed;
  return s;
}

Status VisionPublisher::set_port(std::uint32_t port) {
  if (port < 1 || port > 65535) return Error{"vision port " + std::to_string(port) + " is not 1 … 65535"};
  UdpAddress to = options_.address;
  to.port = static_cast<std::uint16_t>(port);
  Result<UdpSender> sender = UdpSender::open(to, options_.multicast_interface);
  if (!sender) return Error{"vision output to " + to.text() + ": " + sender.error().message};
  const UdpSenderStats& old = sender_.stats();
  sent_before_.datagrams += old.datagrams;
  sent_before_.bytes += old.bytes;
  sent_before_.failed += old.failed;
  sender_ = std::move(sender).value();
  options_.address = to;
  geometry_due_s_ = 0;  // the new receiver gets the geometry first
  return Status::success();
}

void VisionPublisher::after_tick(const TickRecord& record, const field::World& world) {
  (void)record;
  const double now = world.time_s();
  // The geometry first, then once a second of sim time.
  if (geometry_due_s_ <= now + kTimeSlackS) {
    sender_.send(geometry_bytes_);
    ++stats_.geometry_packets;
    geometry_due_s_ = std::floor(now + kTimeSlackS) + 1.0;  // the next whole second
  }
  if (static_cast<double>(next_frame_) / options_.rate_hz <= now + kTimeSlackS) {
    capture(world);
    // The next instant of the rate's grid (a tick longer than a frame skips frames).
    next_frame_ = static_cast<std::uint64_t>(std::floor((now + kTimeSlackS) * options_.rate_hz)) + 1;
  }
  while (!pending_.empty() && pending_.front().due_s <= now + kTimeSlackS) {
    sender_.send(pending_.front().bytes);
    ++stats_.detection_packets;
    pending_.pop_front();
  }
}

void VisionPublisher::capture(const field::World& world) {
  capture_.capture(world, frames_);
  const double due_s = world.time_s() + capture_.realism().latency_s;
  for (proto::ssl::SSL_DetectionFrame& frame : frames_) {
    packet_.Clear();
    packet_.mutable_detection()->Swap(&frame);
    pending_.push_back({due_s, packet_.SerializeAsString()});
  }
}

}  // namespace omni::server::ssl
