#include "server/ssl/vision_capture.hpp"

namespace omni::server::ssl {

VisionCapture::VisionCapture(std::vector<CameraView> cameras, std::vector<RobotIdentity> robots, const VisionRealism& realism,
                             double drop_probability, double epoch_s)
    : cameras_(std::move(cameras)),
      robots_(std::move(robots)),
      realism_(realism),
      drop_probability_(drop_probability),
      epoch_s_(epoch_s),
      rng_(realism.seed * 0x9e3779b97f4a7c15ull + 0x55c1),  // its own stream of the match seed
      frame_numbers_(cameras_.size(), 0) {}

void VisionCapture::capture(const field::World& world, google::protobuf::RepeatedPtrField<proto::ssl::SSL_DetectionFrame>& frames) {
  ++frames_;
  frames.Clear();
  const double now = world.time_s();
  const auto noisy = [&](double value, double sigma) { return sigma > 0 ? value + sigma * gauss_(rng_) : value; };
  const auto dropped = [&]() {
    if (drop_probability_ <= 0 || uniform_(rng_) >= drop_probability_) return false;
    ++dropped_;
    return true;
  };
  const field::BallState ball = world.ball();
  for (const CameraView& camera : cameras_) {
    proto::ssl::SSL_DetectionFrame& frame = *frames.Add();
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
      const RobotIdentity& who = robots_[static_cast<std::size_t>(i)];
      add_robot(frame, {who.blue, static_cast<std::uint32_t>(who.number),
                        {noisy(at.x, realism_.noise_m), noisy(at.y, realism_.noise_m)},
                        noisy(r.pose_field.orientation_rad, realism_.noise_rad)});
    }
  }
}

}  // namespace omni::server::ssl
