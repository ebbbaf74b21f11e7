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
  return std::unique_ptr<VisionPublisher>(new VisionPublisher(options, realism, std::move(cameras).value(), std::move(robots),
                                                              epoch_s, std::move(sender).value(),
                                                              geometry_packet(world.field(), world.ball_spec().radius_m, widest)));
}

VisionPublisher::VisionPublisher(const VisionOutputOptions& options, const VisionRealism& realism, std::vector<CameraView> cameras,
                                 std::vector<Robot> robots, double epoch_s, UdpSender sender,
                                 proto::ssl::SSL_WrapperPacket geometry)
    : options_(options),
      realism_(realism),
      cameras_(std::move(cameras)),
      robots_(std::move(robots)),
      epoch_s_(epoch_s),
      sender_(std::move(sender)),
      geometry_bytes_(geometry.SerializeAsString()),
      rng_(realism.seed * 0x9e3779b97f4a7c15ull + 0x55c1),  // its own stream of the match seed
      frame_numbers_(cameras_.size(), 0) {}

VisionStats VisionPublisher::stats() const {
  VisionStats s = stats_;
  s.udp = sender_.stats();
  return s;
}

void VisionPublisher::after_tick(const TickRecord& record, const field::World& world) {
  (void)record;
  const double now = world.time_s();
  // The geometry first, then once a second of sim time.
  if (static_cast<double>(stats_.geometry_packets) <= now + kTimeSlackS) {
    sender_.send(geometry_bytes_);
    ++stats_.geometry_packets;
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
  ++stats_.frames;
  const double now = world.time_s();
  const auto noisy = [&](double value, double sigma) { return sigma > 0 ? value + sigma * gauss_(rng_) : value; };
  const auto dropped = [&]() {
    if (options_.drop_probability <= 0 || uniform_(rng_) >= options_.drop_probability) return false;
    ++stats_.dropped_detections;
    return true;
  };
  const field::BallState ball = world.ball();
  for (const CameraView& camera : cameras_) {
    packet_.Clear();
    proto::ssl::SSL_DetectionFrame& frame = *packet_.mutable_detection();
    frame.set_frame_number(frame_numbers_[camera.id]++);
    frame.set_t_capture(epoch_s_ + now);
    frame.set_t_sent(epoch_s_ + now + realism_.latency_s);
    frame.set_camera_id(camera.id);
    if (camera.sees(ball.position_field) && !dropped()) {
      add_ball(frame, {noisy(ball.position_field.x, realism_.noise_m), noisy(ball.position_field.y, realism_.noise_m)});
    }
    for (int i = 0; i < world.robot_count(); ++i) {
      const field::RobotState& r = world.robot(i);
      const field::Vec2 at{r.pose_field.x_m, r.pose_field.y_m};
      if (!r.present || !camera.sees(at) || dropped()) continue;
      const Robot& who = robots_[static_cast<std::size_t>(i)];
      add_robot(frame, {who.blue, static_cast<std::uint32_t>(who.number),
                        {noisy(at.x, realism_.noise_m), noisy(at.y, realism_.noise_m)},
                        noisy(r.pose_field.orientation_rad, realism_.noise_rad)});
    }
    pending_.push_back({now + realism_.latency_s, packet_.SerializeAsString()});
  }
}

}  // namespace omni::server::ssl
