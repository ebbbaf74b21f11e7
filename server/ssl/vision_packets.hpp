#pragma once
// The world as SSL-Vision describes it (proto/ssl/ssl_vision.proto): the cameras' views of
// the field, the geometry packet, and detections. Units and frames: millimetres and
// radians in the field frame F (docs/frames.md), which is SSL-Vision's: x along the
// field's length, y along its width, the origin at the centre spot, a robot's orientation
// the angle of its forward (kicker) axis counter-clockwise from x. Blue defends −x.
// Used by the live vision output and by the SSL log export alike.

#include <cstdint>
#include <vector>

#include "core/result.hpp"
#include "field/field_spec.hpp"
#include "proto/ssl/ssl_vision.pb.h"

namespace omni::server::ssl {

/// What one camera sees: a rectangle of the floor in F (the field and its boundary, split
/// in a grid, each part widened into its neighbours by half the overlap).
struct CameraView {
  std::uint32_t id = 0;
  field::Vec2 min_field{};
  field::Vec2 max_field{};
  bool sees(field::Vec2 p_field) const {
    return p_field.x >= min_field.x && p_field.x <= max_field.x && p_field.y >= min_field.y && p_field.y <= max_field.y;
  }
};

/// The camera layouts of the SSL fields: 1 (the whole floor), 2 (one per half), 4 (a
/// 2 × 2 grid) or 8 (4 along the length × 2 across). Camera ids count from the −x, −y
/// corner along x, then along y. Neighbours overlap by overlap_m (an object in the strip
/// is seen by both, as on a real field). Errors: another count, an overlap outside
/// 0 … 2 m or wider than a camera's share of the floor.
Result<std::vector<CameraView>> camera_layout(const field::FieldSpec& field, int cameras, double overlap_m);

/// The geometry packet: field, goal, boundary and penalty-area sizes, the field lines and
/// the centre circle named as ssl-vision names them, line thickness 10 mm, the ball's
/// radius and the widest robot's.
proto::ssl::SSL_WrapperPacket geometry_packet(const field::FieldSpec& field, double ball_radius_m, double max_robot_radius_m);

/// Which robot a world robot is, in the SSL's terms: its team and its number (the id).
struct RobotIdentity {
  bool blue = true;
  int number = 0;
};

/// One robot as a camera sees it.
struct SeenRobot {
  bool blue = true;
  std::uint32_t id = 0;       ///< the robot's number in its team (SSL ids are 0 … 15)
  field::Vec2 position_field{};
  double orientation_rad = 0;
};

/// Adds a detection (confidence 1, height 150 mm, pixel coordinates 0: there is no image).
void add_robot(proto::ssl::SSL_DetectionFrame& frame, const SeenRobot& robot);
void add_ball(proto::ssl::SSL_DetectionFrame& frame, field::Vec2 position_field);

/// Height every robot is reported with: the SSL rules' maximum [m].
inline constexpr double kReportedRobotHeightM = 0.15;

}  // namespace omni::server::ssl
