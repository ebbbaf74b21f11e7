#pragma once
// What the cameras see at one instant: one SSL_DetectionFrame per camera, numbered per
// camera, with the realism's seeded position and angle noise and dropped detections. The
// live vision output sends these; the synchronous simulation answers with them.

#include <cstdint>
#include <random>
#include <vector>

#include <google/protobuf/repeated_ptr_field.h>

#include "field/world.hpp"
#include "proto/ssl/ssl_vision.pb.h"
#include "server/ssl/vision_packets.hpp"

namespace omni::server::ssl {

/// The vision's realism and identity, from the match.
struct VisionRealism {
  double noise_m = 0.0;     ///< Gaussian on every detected position, per camera
  double noise_rad = 0.0;   ///< on every detected orientation
  double latency_s = 0.0;   ///< capture → send, sim time (rounded up to the ticks that pass)
  std::uint64_t seed = 1;   ///< the match's seed; vision draws from its own stream of it
};

class VisionCapture {
 public:
  /// robots: one entry per world robot, its SSL identity. epoch_s: the Unix time [s] that
  /// sim time 0 stands for (t_capture = epoch_s + sim time; t_sent adds the latency).
  VisionCapture(std::vector<CameraView> cameras, std::vector<RobotIdentity> robots, const VisionRealism& realism,
                double drop_probability, double epoch_s);

  /// Replaces `frames` with what each camera sees of the world now (one frame per camera,
  /// in camera order).
  void capture(const field::World& world, google::protobuf::RepeatedPtrField<proto::ssl::SSL_DetectionFrame>& frames);

  const std::vector<CameraView>& cameras() const { return cameras_; }
  const VisionRealism& realism() const { return realism_; }
  std::uint64_t frames() const { return frames_; }              ///< capture instants
  std::uint64_t dropped() const { return dropped_; }            ///< detections left out

 private:
  std::vector<CameraView> cameras_;
  std::vector<RobotIdentity> robots_;
  VisionRealism realism_;
  double drop_probability_;
  double epoch_s_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::vector<std::uint32_t> frame_numbers_;  // per camera
  std::uint64_t frames_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace omni::server::ssl
