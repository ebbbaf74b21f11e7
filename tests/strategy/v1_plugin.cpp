// A plug-in as it was built against version 1 of strategy_plugin.h, before version 2
// named the velocities by frame: its own copy of version 1's declarations (so it does not
// see the current header), abi_version 1. It echoes its first robot's team-frame velocity
// into that robot's command (vx ← 0.25, vy ← the robot's vx), so a test can see both
// structs are read where version 1 put their fields.
extern "C" {
typedef struct v1_robot {
  int number;
  int present;
  double x_m, y_m;
  double orientation_rad;
  double vx_mps, vy_mps, omega_radps;
  int health;
  double speed_scale;
  int omnidirectional;
} v1_robot;

typedef struct v1_snapshot {
  double time_s;
  int state;
  int we_kick;
  int our_goals, their_goals;
  double field_length_m, field_width_m, goal_width_m, defense_area_depth_m, defense_area_width_m;
  double ball_x_m, ball_y_m, ball_vx_mps, ball_vy_mps;
  int our_count;
  const v1_robot* ours;
  int their_count;
  const v1_robot* theirs;
} v1_snapshot;

typedef struct v1_command {
  int mode;
  double vx_mps, vy_mps, omega_radps;
  double target_x_m, target_y_m, target_orientation_rad, max_speed_mps;
  double kick_speed_mps;
  int dribbler_on;
} v1_command;

typedef struct v1_table {
  int abi_version;
  const char* name;
  void* (*create)(const char* team, int robots, unsigned long long seed);
  void (*destroy)(void* state);
  int (*tick)(void* state, const v1_snapshot* snapshot, v1_command* commands, int count, char* error, int error_size);
} v1_table;
}

namespace {
int g_state = 0;
void* create(const char*, int, unsigned long long) { return &g_state; }
void destroy(void*) {}
int tick(void*, const v1_snapshot* s, v1_command* commands, int count, char*, int) {
  if (count < 1 || s->our_count < 1) return 0;
  commands[0].mode = 0;  // velocity
  commands[0].vx_mps = 0.25;
  commands[0].vy_mps = s->ours[0].vx_mps;
  return 0;
}
const v1_table kTable = {1, "version one", create, destroy, tick};
}  // namespace

extern "C" __attribute__((visibility("default"))) const v1_table* omniteam_strategy_entry(void) { return &kTable; }
