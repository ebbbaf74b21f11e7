/* omniteam strategy plug-in interface, ABI version 2.
 *
 * A plug-in is a shared library with one C entry point, omniteam_strategy_entry(), that
 * returns a table of functions. omniteam loads it with
 *     omniteam match --blue path/to/libmy_strategy.so
 * Everything is in the team frame: your own goal is at -x, you attack the goal at +x,
 * units are SI (m, s, rad), angles counter-clockwise. Include only this header.
 *
 * Versions: 2 names every velocity by its frame — vx_team_mps in a robot's view (the team
 * frame), vx_robot_mps in a command (the robot's own frame R). Version 1 called both
 * vx_mps; the layout is the same, so omniteam still loads plug-ins built for version 1.
 */
#ifndef OMNITEAM_STRATEGY_PLUGIN_H
#define OMNITEAM_STRATEGY_PLUGIN_H

#ifdef __cplusplus
extern "C" {
#endif

#define OMNITEAM_STRATEGY_ABI_VERSION 2
/* The oldest version this omniteam still loads. */
#define OMNITEAM_STRATEGY_ABI_OLDEST 1

enum omniteam_game_state { OMNITEAM_STOPPED = 0, OMNITEAM_KICKOFF = 1, OMNITEAM_RUNNING = 2, OMNITEAM_FREE_KICK = 3 };
enum omniteam_health {
  OMNITEAM_HEALTHY = 0,
  OMNITEAM_SLIPPING = 1,
  OMNITEAM_DEGRADED = 2,
  OMNITEAM_NON_OMNIDIRECTIONAL = 3,
  OMNITEAM_UNRESPONSIVE = 4
};
enum omniteam_command_mode { OMNITEAM_VELOCITY = 0, OMNITEAM_TARGET_POSE = 1 };

typedef struct omniteam_robot {
  int number;
  int present;           /* 0: out of play */
  double x_m, y_m;       /* team frame */
  double orientation_rad; /* angle of the robot's forward axis */
  double vx_team_mps, vy_team_mps; /* team frame */
  double omega_radps;
  int health;            /* enum omniteam_health (own robots only) */
  double speed_scale;    /* 0..1 (own robots only) */
  int omnidirectional;   /* own robots only */
} omniteam_robot;

typedef struct omniteam_snapshot {
  double time_s;
  int state;             /* enum omniteam_game_state */
  int we_kick;           /* kick-off or free kick: it is our restart */
  int our_goals, their_goals;
  double field_length_m, field_width_m, goal_width_m, defense_area_depth_m, defense_area_width_m;
  double ball_x_m, ball_y_m, ball_vx_mps, ball_vy_mps;
  int our_count;
  const omniteam_robot* ours;
  int their_count;
  const omniteam_robot* theirs;
} omniteam_snapshot;

typedef struct omniteam_command {
  int mode;              /* enum omniteam_command_mode */
  double vx_robot_mps, vy_robot_mps, omega_radps;     /* velocity mode: robot frame R (x right, y forward) */
  double target_x_m, target_y_m, target_orientation_rad, max_speed_mps; /* target-pose mode: team frame */
  double kick_speed_mps; /* > 0 arms the kicker */
  int dribbler_on;
} omniteam_command;

typedef struct omniteam_strategy {
  int abi_version;       /* OMNITEAM_STRATEGY_ABI_VERSION */
  const char* name;
  /* Returns the plug-in's state for one team (NULL: failure). */
  void* (*create)(const char* team, int robots, unsigned long long seed);
  void (*destroy)(void* state);
  /* Fills commands[0 .. count-1] (they arrive zeroed: stand still). Returns 0, or non-zero
   * with a message in error[0 .. error_size-1] — the team then stops for this tick. */
  int (*tick)(void* state, const omniteam_snapshot* snapshot, omniteam_command* commands, int count, char* error,
              int error_size);
} omniteam_strategy;

/* Version 1's name for the same table. */
typedef omniteam_strategy omniteam_strategy_v1;

/* The one entry point. */
const omniteam_strategy* omniteam_strategy_entry(void);

#ifdef __cplusplus
}
#endif

#endif
