#include "server/ssl/vision_packets.hpp"

#include <cmath>
#include <numbers>
#include <string>

namespace omni::server::ssl {
namespace {

float mm(double m) { return static_cast<float>(m * 1000.0); }
std::int32_t whole_mm(double m) { return static_cast<std::int32_t>(std::lround(m * 1000.0)); }

constexpr double kLineThicknessM = 0.01;

}  // namespace

Result<std::vector<CameraView>> camera_layout(const field::FieldSpec& field, int cameras, double overlap_m) {
  int columns = 0;
  int rows = 0;
  switch (cameras) {
    case 1: columns = 1; rows = 1; break;
    case 2: columns = 2; rows = 1; break;
    case 4: columns = 2; rows = 2; break;
    case 8: columns = 4; rows = 2; break;
    default: return Error{std::to_string(cameras) + " cameras: the SSL fields' layouts have 1, 2, 4 or 8"};
  }
  const double half_x = field.length_m / 2 + field.boundary_width_m;
  const double half_y = field.width_m / 2 + field.boundary_width_m;
  const double share_x = 2 * half_x / columns;
  const double share_y = 2 * half_y / rows;
  if (!(std::isfinite(overlap_m) && overlap_m >= 0 && overlap_m <= 2.0)) {
    return Error{"camera overlap " + std::to_string(overlap_m) + " m is not 0 … 2 m"};
  }
  if ((columns > 1 && overlap_m >= share_x) || (rows > 1 && overlap_m >= share_y)) {
    return Error{"camera overlap " + std::to_string(overlap_m) + " m is as wide as a camera's share of the floor"};
  }
  std::vector<CameraView> views;
  for (int row = 0; row < rows; ++row) {
    for (int column = 0; column < columns; ++column) {
      CameraView v;
      v.id = static_cast<std::uint32_t>(row * columns + column);
      v.min_field = {-half_x + column * share_x - (column > 0 ? overlap_m / 2 : 0.0),
                     -half_y + row * share_y - (row > 0 ? overlap_m / 2 : 0.0)};
      v.max_field = {-half_x + (column + 1) * share_x + (column + 1 < columns ? overlap_m / 2 : 0.0),
                     -half_y + (row + 1) * share_y + (row + 1 < rows ? overlap_m / 2 : 0.0)};
      // The outer edges reach past the walls: whatever is on the floor is seen.
      if (column == 0) v.min_field.x -= 1.0;
      if (column + 1 == columns) v.max_field.x += 1.0;
      if (row == 0) v.min_field.y -= 1.0;
      if (row + 1 == rows) v.max_field.y += 1.0;
      views.push_back(v);
    }
  }
  return views;
}

proto::ssl::SSL_WrapperPacket geometry_packet(const field::FieldSpec& field, double ball_radius_m, double max_robot_radius_m) {
  using proto::ssl::SSL_FieldShapeType;
  proto::ssl::SSL_WrapperPacket packet;
  proto::ssl::SSL_GeometryFieldSize& f = *packet.mutable_geometry()->mutable_field();
  f.set_field_length(whole_mm(field.length_m));
  f.set_field_width(whole_mm(field.width_m));
  f.set_goal_width(whole_mm(field.goal_width_m));
  f.set_goal_depth(whole_mm(field.goal_depth_m));
  f.set_boundary_width(whole_mm(field.boundary_width_m));
  f.set_penalty_area_depth(whole_mm(field.defense_area_depth_m));
  f.set_penalty_area_width(whole_mm(field.defense_area_width_m));
  f.set_center_circle_radius(whole_mm(field.centre_circle_radius_m));
  f.set_line_thickness(whole_mm(kLineThicknessM));
  f.set_ball_radius(mm(ball_radius_m));
  f.set_max_robot_radius(mm(max_robot_radius_m));
  const double lx = field.length_m / 2;
  const double ly = field.width_m / 2;
  const double dx = field.defense_area_depth_m;
  const double dy = field.defense_area_width_m / 2;
  const auto line = [&](const char* name, SSL_FieldShapeType type, double x1, double y1, double x2, double y2) {
    proto::ssl::SSL_FieldLineSegment& s = *f.add_field_lines();
    s.set_name(name);
    s.mutable_p1()->set_x(mm(x1));
    s.mutable_p1()->set_y(mm(y1));
    s.mutable_p2()->set_x(mm(x2));
    s.mutable_p2()->set_y(mm(y2));
    s.set_thickness(mm(kLineThicknessM));
    s.set_type(type);
  };
  line("TopTouchLine", proto::ssl::TopTouchLine, -lx, ly, lx, ly);
  line("BottomTouchLine", proto::ssl::BottomTouchLine, -lx, -ly, lx, -ly);
  line("LeftGoalLine", proto::ssl::LeftGoalLine, -lx, -ly, -lx, ly);
  line("RightGoalLine", proto::ssl::RightGoalLine, lx, -ly, lx, ly);
  line("HalfwayLine", proto::ssl::HalfwayLine, 0, -ly, 0, ly);
  line("CenterLine", proto::ssl::CenterLine, -lx, 0, lx, 0);
  line("LeftPenaltyStretch", proto::ssl::LeftPenaltyStretch, -lx + dx, -dy, -lx + dx, dy);
  line("RightPenaltyStretch", proto::ssl::RightPenaltyStretch, lx - dx, -dy, lx - dx, dy);
  line("LeftFieldLeftPenaltyStretch", proto::ssl::LeftFieldLeftPenaltyStretch, -lx, -dy, -lx + dx, -dy);
  line("LeftFieldRightPenaltyStretch", proto::ssl::LeftFieldRightPenaltyStretch, -lx, dy, -lx + dx, dy);
  line("RightFieldLeftPenaltyStretch", proto::ssl::RightFieldLeftPenaltyStretch, lx, -dy, lx - dx, -dy);
  line("RightFieldRightPenaltyStretch", proto::ssl::RightFieldRightPenaltyStretch, lx, dy, lx - dx, dy);
  proto::ssl::SSL_FieldCircularArc& arc = *f.add_field_arcs();
  arc.set_name("CenterCircle");
  arc.mutable_center()->set_x(0);
  arc.mutable_center()->set_y(0);
  arc.set_radius(mm(field.centre_circle_radius_m));
  arc.set_a1(0);
  arc.set_a2(static_cast<float>(2 * std::numbers::pi));
  arc.set_thickness(mm(kLineThicknessM));
  arc.set_type(proto::ssl::CenterCircle);
  return packet;
}

void add_robot(proto::ssl::SSL_DetectionFrame& frame, const SeenRobot& robot) {
  proto::ssl::SSL_DetectionRobot& d = robot.blue ? *frame.add_robots_blue() : *frame.add_robots_yellow();
  d.set_confidence(1.0f);
  d.set_robot_id(robot.id);
  d.set_x(mm(robot.position_field.x));
  d.set_y(mm(robot.position_field.y));
  d.set_orientation(static_cast<float>(std::remainder(robot.orientation_rad, 2 * std::numbers::pi)));  // −π … π
  d.set_pixel_x(0);
  d.set_pixel_y(0);
  d.set_height(mm(kReportedRobotHeightM));
}

void add_ball(proto::ssl::SSL_DetectionFrame& frame, field::Vec2 position_field) {
  proto::ssl::SSL_DetectionBall& b = *frame.add_balls();
  b.set_confidence(1.0f);
  b.set_x(mm(position_field.x));
  b.set_y(mm(position_field.y));
  b.set_z(0);
  b.set_pixel_x(0);
  b.set_pixel_y(0);
}

}  // namespace omni::server::ssl
