#pragma once
// Live SSL-Vision output: an observer of the tick loop that, at the vision rate of sim
// time, captures what each camera sees — with the realism's seeded noise, dropped
// detections and latency — and sends it as SSL_WrapperPacket datagrams, with the field's
// geometry first and then once a second. It reads the world and changes nothing: the
// match is the same with vision on or off (the pinned state hashes hold).

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "proto/ssl/ssl_vision.pb.h"
#include "server/runtime/tick_record.hpp"
#include "server/ssl/udp_sender.hpp"
#include "server/ssl/vision_options.hpp"
#include "server/ssl/vision_capture.hpp"
#include "server/ssl/vision_packets.hpp"

namespace omni::server::ssl {

struct VisionStats {
  std::uint64_t frames = 0;               ///< capture instants (each gives one packet per camera)
  std::uint64_t detection_packets = 0;    ///< sent or failed
  std::uint64_t geometry_packets = 0;
  std::uint64_t dropped_detections = 0;   ///< left out by drop_probability
  UdpSenderStats udp;
};

class VisionPublisher final : public TickObserver {
 public:
  /// One entry per world robot: its team and number (the SSL robot id).
  using Robot = RobotIdentity;
  /// epoch_s: the Unix time [s] that sim time 0 stands for (t_capture = epoch_s + sim time).
  /// Errors: options.check(), a robot list that does not match the world, a socket that
  /// cannot be opened.
  static Result<std::unique_ptr<VisionPublisher>> create(const VisionOutputOptions& options, const VisionRealism& realism,
                                                         const field::World& world, std::vector<Robot> robots, double epoch_s);

  void after_tick(const TickRecord& record, const field::World& world) override;

  VisionStats stats() const;
  /// Sends to another port of the same address from now on (the simulation protocol's
  /// SimulatorConfig.vision_port). Errors: port 0, or the socket cannot be opened (the old
  /// one is kept).
  Status set_port(std::uint32_t port);
  const UdpAddress& address() const { return options_.address; }
  const std::vector<CameraView>& cameras() const { return capture_.cameras(); }
  std::uint16_t local_port() const { return sender_.local_port(); }
  /// Packets captured and not yet sent (their latency has not passed).
  std::size_t in_flight() const { return pending_.size(); }

 private:
  VisionPublisher(const VisionOutputOptions& options, VisionCapture capture, UdpSender sender,
                  proto::ssl::SSL_WrapperPacket geometry);
  void capture(const field::World& world);

  VisionOutputOptions options_;
  VisionCapture capture_;
  UdpSender sender_;
  UdpSenderStats sent_before_;  // by the senders set_port replaced
  std::string geometry_bytes_;
  struct Pending {
    double due_s;
    std::string bytes;
  };
  std::deque<Pending> pending_;  // in flight, in capture order (due times never decrease): bounded by the latency
  std::uint64_t next_frame_ = 0;  // index on the rate's grid of the next capture
  double geometry_due_s_ = 0;     // sim time the geometry is next sent at
  google::protobuf::RepeatedPtrField<proto::ssl::SSL_DetectionFrame> frames_;  // reused
  proto::ssl::SSL_WrapperPacket packet_;  // reused
  VisionStats stats_;
};

}  // namespace omni::server::ssl
