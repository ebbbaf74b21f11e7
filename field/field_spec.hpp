#pragma once
// Field geometry from the RoboCup SSL rules, in field frame F (docs/frames.md): origin
// at the centre spot, x along the length (through both goals), y along
// the width. All lengths in metres.

#include "core/result.hpp"

namespace omni::field {

/// A 2-D point or vector in some frame; the variable name says which.
struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

/// The field's geometry. An aggregate read at start-up; check it with validate().
/// Defaults are SSL Division B (rules 2024: 9 × 6 m, 0.3 m boundary, 1.0 m goals,
/// 2 × 1 m defense areas, 0.18 m deep goals); division_a() gives Division A.
struct FieldSpec {
  double length_m = 9.0;               ///< playing area along x (goal line to goal line)
  double width_m = 6.0;                ///< playing area along y (touch line to touch line)
  double boundary_width_m = 0.3;       ///< run-off margin outside the lines, up to the walls
  double goal_width_m = 1.0;           ///< inner width between the posts
  double goal_depth_m = 0.18;          ///< inner depth behind the goal line
  double goal_wall_thickness_m = 0.02; ///< posts, side and back walls of the goals
  double defense_area_depth_m = 1.0;   ///< from the goal line into the field (along x)
  double defense_area_width_m = 2.0;   ///< along the goal line (along y)
  double centre_circle_radius_m = 0.5;
  double wall_thickness_m = 0.05;      ///< boundary walls (thick enough that nothing tunnels)

  /// SSL Division A: 12 × 9 m, 1.8 m goals, 3.6 × 1.8 m defense areas.
  static FieldSpec division_a();
  /// SSL Division B (the defaults).
  static FieldSpec division_b() { return {}; }

  /// Checks every length is finite and positive and the parts fit: goals inside the
  /// boundary margin and narrower than the field, defense areas inside the half.
  Status validate() const;

  /// True iff p_field is inside the playing area (on a line counts as inside).
  bool inside_playing_area(Vec2 p_field) const;
  /// +1 if the whole ball (centre p_field, radius r) is past the goal line at +x between
  /// the posts, −1 for the −x goal, 0 otherwise.
  int goal_scored(Vec2 p_field, double ball_radius_m) const;
  /// True iff p_field lies in the defense area in front of the goal at side (+1 / −1).
  bool inside_defense_area(Vec2 p_field, int side) const;
};

}  // namespace omni::field
