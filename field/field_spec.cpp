#include "field/field_spec.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "core/checks.hpp"

namespace omni::field {
namespace {

Status positive(const char* name, double value) { return require_positive("field spec", name, value); }

Error misfit(const char* what, double value, const char* limit_name, double limit) {
  char message[200];
  std::snprintf(message, sizeof message, "field spec: %s = %g m does not fit: must be below %s = %g m", what, value,
                limit_name, limit);
  return Error{message};
}

}  // namespace

FieldSpec FieldSpec::division_a() {
  FieldSpec spec;
  spec.length_m = 12.0;
  spec.width_m = 9.0;
  spec.goal_width_m = 1.8;
  spec.defense_area_depth_m = 1.8;
  spec.defense_area_width_m = 3.6;
  return spec;
}

Status FieldSpec::validate() const {
  const std::pair<const char*, double> lengths[] = {
      {"length_m", length_m},
      {"width_m", width_m},
      {"boundary_width_m", boundary_width_m},
      {"goal_width_m", goal_width_m},
      {"goal_depth_m", goal_depth_m},
      {"goal_wall_thickness_m", goal_wall_thickness_m},
      {"defense_area_depth_m", defense_area_depth_m},
      {"defense_area_width_m", defense_area_width_m},
      {"centre_circle_radius_m", centre_circle_radius_m},
      {"wall_thickness_m", wall_thickness_m},
  };
  for (const auto& [name, value] : lengths) {
    if (Status s = positive(name, value); !s) return s;
  }
  if (goal_depth_m + goal_wall_thickness_m >= boundary_width_m) {
    return misfit("goal_depth_m + goal_wall_thickness_m", goal_depth_m + goal_wall_thickness_m, "boundary_width_m",
                  boundary_width_m);
  }
  if (goal_width_m + 2 * goal_wall_thickness_m >= width_m) {
    return misfit("goal_width_m + 2 walls", goal_width_m + 2 * goal_wall_thickness_m, "width_m", width_m);
  }
  if (defense_area_depth_m >= length_m / 2) {
    return misfit("defense_area_depth_m", defense_area_depth_m, "half the length", length_m / 2);
  }
  if (defense_area_width_m >= width_m) return misfit("defense_area_width_m", defense_area_width_m, "width_m", width_m);
  if (centre_circle_radius_m >= width_m / 2) {
    return misfit("centre_circle_radius_m", centre_circle_radius_m, "half the width", width_m / 2);
  }
  return Status::success();
}

bool FieldSpec::inside_playing_area(Vec2 p) const {
  return std::abs(p.x) <= length_m / 2 && std::abs(p.y) <= width_m / 2;
}

int FieldSpec::goal_scored(Vec2 p, double ball_radius_m) const {
  if (std::abs(p.y) > goal_width_m / 2) return 0;
  if (p.x - ball_radius_m > length_m / 2) return +1;
  if (p.x + ball_radius_m < -length_m / 2) return -1;
  return 0;
}

bool FieldSpec::inside_defense_area(Vec2 p, int side) const {
  const double goal_line_x = side * length_m / 2;
  return std::abs(p.y) <= defense_area_width_m / 2 && std::abs(p.x - goal_line_x) <= defense_area_depth_m &&
         side * p.x <= length_m / 2;
}

}  // namespace omni::field
