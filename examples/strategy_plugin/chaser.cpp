// "chaser": every robot but the first runs at the ball from behind and kicks it at the
// opponent's goal; the first keeps goal. Small on purpose: a starting point.
#include <cmath>
#include <cstring>

#include "omniteam/strategy_plugin.h"

namespace {

struct Team {
  int robots = 0;
};

void* create(const char*, int robots, unsigned long long) {
  Team* team = new Team;
  team->robots = robots;
  return team;
}

void destroy(void* state) { delete static_cast<Team*>(state); }

int tick(void*, const omniteam_snapshot* s, omniteam_command* commands, int count, char* error, int error_size) {
  if (count != s->our_count) {
    std::strncpy(error, "robot count mismatch", static_cast<std::size_t>(error_size));
    return 1;
  }
  if (s->state == OMNITEAM_STOPPED) return 0;
  const double goal_x = s->field_length_m / 2;
  const double aim = std::atan2(0.0 - s->ball_y_m, goal_x - s->ball_x_m);
  for (int i = 0; i < count; ++i) {
    omniteam_command& c = commands[i];
    c.mode = OMNITEAM_TARGET_POSE;
    c.max_speed_mps = 2.0;
    if (i == 0) {  // keeper on the goal line, facing the ball
      c.target_x_m = -s->field_length_m / 2 + 0.12;
      c.target_y_m = std::fmax(-0.4, std::fmin(0.4, s->ball_y_m));
      c.target_orientation_rad = std::atan2(s->ball_y_m - c.target_y_m, s->ball_x_m - c.target_x_m);
      continue;
    }
    const omniteam_robot& r = s->ours[i];
    const double behind_x = s->ball_x_m - 0.2 * std::cos(aim);
    const double behind_y = s->ball_y_m - 0.2 * std::sin(aim);
    const bool lined_up = std::hypot(r.x_m - behind_x, r.y_m - behind_y) < 0.08;
    c.target_x_m = lined_up ? s->ball_x_m + 0.1 * std::cos(aim) : behind_x + 0.3 * (i - 1) * std::sin(aim);
    c.target_y_m = lined_up ? s->ball_y_m + 0.1 * std::sin(aim) : behind_y - 0.3 * (i - 1) * std::cos(aim);
    c.target_orientation_rad = aim;
    c.kick_speed_mps = lined_up ? 5.0 : 0.0;
    c.dribbler_on = lined_up;
  }
  return 0;
}

const omniteam_strategy kTable = {OMNITEAM_STRATEGY_ABI_VERSION, "chaser", create, destroy, tick};

}  // namespace

extern "C" __attribute__((visibility("default"))) const omniteam_strategy* omniteam_strategy_entry(void) {
  return &kTable;
}
