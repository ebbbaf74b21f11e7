#include "server/record/match_log.hpp"

#include <chrono>
#include <ctime>

#include "server/config/match_config.hpp"
#include "server/runtime/robot_description.hpp"

#ifndef OMNITEAM_VERSION
#define OMNITEAM_VERSION "unknown"
#endif

namespace omni::server {
namespace {

std::string utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm parts{};
  gmtime_r(&now, &parts);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &parts);
  return text;
}

}  // namespace

proto::log::LogHeader make_log_header(const MatchRunOptions& options, const MatchSetup& setup, double vision_period_s) {
  proto::log::LogHeader header;
  header.set_software(std::string("omniteam ") + OMNITEAM_VERSION);
  header.set_created_utc(utc_now());
  header.set_source("omniteam");
  header.set_outside_inputs_recorded(true);
  proto::log::MatchSettings& s = *header.mutable_settings();
  const MatchConfig& c = setup.config;
  s.set_robots_per_team(static_cast<std::uint32_t>(c.robots_per_team));
  s.set_division_a(options.division_a);
  s.set_clock(to_string(options.clock.clock));
  s.set_agents(options.inproc_agents ? "inproc" : "process");
  s.set_blue_strategy(c.blue);
  s.set_yellow_strategy(c.yellow);
  s.set_seed(c.seed);
  s.set_control_period_s(options.control_period.seconds());
  s.set_half_s(c.referee.half_s);
  s.set_kickoff_timeout_s(c.referee.kickoff_timeout_s);
  s.set_free_kick_timeout_s(c.referee.free_kick_timeout_s);
  s.set_no_progress_s(c.referee.no_progress_s);
  s.set_restart_pause_s(c.referee.restart_pause_s);
  s.set_unresponsive_s(c.monitor.unresponsive_s);
  s.set_max_consecutive_missed(c.monitor.max_consecutive_missed);
  s.set_slip_hold_s(c.monitor.slip_hold_s);
  s.set_stuck_s(c.monitor.stuck_s);
  s.set_max_speed_mps(c.monitor.max_speed_mps);
  s.set_max_acceleration_mps2(c.monitor.max_acceleration_mps2);
  s.set_vision_noise_m(c.vision_noise_m);
  s.set_vision_noise_rad(c.vision_noise_rad);
  s.set_vision_latency_frames(c.vision_latency_frames);
  for (const std::string& fault : options.faults) s.add_faults(fault);
  s.set_lockstep_deadline_s(options.clock.deadline_s);
  const field::World& world = *setup.world;
  for (int i = 0; i < world.robot_count(); ++i) {
    proto::log::RobotInfo& robot = *header.add_robots();
    robot.set_team(to_string(setup.match->team_of(i)));
    robot.set_number(static_cast<std::uint32_t>(setup.match->number_of(i)));
    *robot.mutable_description() = describe(world.robot_spec(i));
    robot.set_chassis_radius_m(world.robot_spec(i).chassis_radius_m);
    robot.set_pwm_steps(static_cast<std::uint32_t>(world.robot_spec(i).motor.pwm_steps));
  }
  const field::FieldSpec& f = world.field();
  proto::log::FieldInfo& field_info = *header.mutable_field();
  field_info.set_length_m(f.length_m);
  field_info.set_width_m(f.width_m);
  field_info.set_goal_width_m(f.goal_width_m);
  field_info.set_goal_depth_m(f.goal_depth_m);
  field_info.set_boundary_m(f.boundary_width_m);
  field_info.set_defense_area_depth_m(f.defense_area_depth_m);
  field_info.set_defense_area_width_m(f.defense_area_width_m);
  field_info.set_ball_radius_m(setup.spec.ball.radius_m);
  header.set_physics_step_s(world.step_s());
  header.set_vision_period_s(vision_period_s);
  header.set_keyframe_interval(kKeyframeInterval);
  *header.mutable_config() = match_config_of(options);
  return header;
}

Result<MatchRunOptions> options_from_header(const proto::log::LogHeader& header) {
  if (header.source() != "omniteam") {
    return Error{"the log comes from '" + header.source() + "', not from an omniteam match: it cannot be re-simulated"};
  }
  if (header.has_config()) {
    Result<MatchRunOptions> from_config = match_run_options(header.config());
    if (!from_config) return Error{"header: " + from_config.error().message};
    from_config.value().log_path.clear();  // the log being read, not one to write
    return from_config;
  }
  const proto::log::MatchSettings& s = header.settings();
  MatchRunOptions o;
  o.match.robots_per_team = static_cast<int>(s.robots_per_team());
  o.division_a = s.division_a();
  if (s.clock() == "lockstep") {
    o.clock.clock = Clock::lockstep;
  } else if (s.clock() == "realtime") {
    o.clock.clock = Clock::realtime;
  } else {
    return Error{"header: clock '" + s.clock() + "' is not lockstep or realtime"};
  }
  o.inproc_agents = s.agents() == "inproc";
  o.match.blue = s.blue_strategy();
  o.match.yellow = s.yellow_strategy();
  o.match.seed = s.seed();
  Result<ControlPeriod> period = ControlPeriod::from_seconds(s.control_period_s());
  if (!period) return Error{"header: " + period.error().message};
  o.control_period = period.value();
  o.match.referee.half_s = s.half_s();
  o.match.referee.kickoff_timeout_s = s.kickoff_timeout_s();
  o.match.referee.free_kick_timeout_s = s.free_kick_timeout_s();
  o.match.referee.no_progress_s = s.no_progress_s();
  o.match.referee.restart_pause_s = s.restart_pause_s();
  o.match.monitor.unresponsive_s = s.unresponsive_s();
  o.match.monitor.max_consecutive_missed = s.max_consecutive_missed();
  o.match.monitor.slip_hold_s = s.slip_hold_s();
  o.match.monitor.stuck_s = s.stuck_s();
  o.match.monitor.max_speed_mps = s.max_speed_mps();
  o.match.monitor.max_acceleration_mps2 = s.max_acceleration_mps2();
  o.match.vision_noise_m = s.vision_noise_m();
  o.match.vision_noise_rad = s.vision_noise_rad();
  o.match.vision_latency_frames = s.vision_latency_frames();
  for (const std::string& fault : s.faults()) o.faults.push_back(fault);
  o.clock.deadline_s = s.lockstep_deadline_s();
  return o;
}

replay::WorldFrame capture_frame(const field::World& world, const Match& match,
                                 std::span<const proto::WheelOutput> outputs, std::span<const HighLevelCommand> commands,
                                 std::uint64_t tick, ControlPeriod control_period) {
  replay::WorldFrame frame;
  capture_frame(world, match, outputs, commands, tick, control_period, &frame);
  return frame;
}

void capture_frame(const field::World& world, const Match& match, std::span<const proto::WheelOutput> outputs,
                   std::span<const HighLevelCommand> commands, std::uint64_t tick, ControlPeriod control_period,
                   replay::WorldFrame* out) {
  replay::WorldFrame& frame = *out;
  frame.tick = tick;
  frame.time_s = control_period.time_at(tick);
  frame.state_hash = world.state_hash();
  frame.blue_goals = match.referee().goals(TeamColor::blue);
  frame.yellow_goals = match.referee().goals(TeamColor::yellow);
  frame.game_state = static_cast<int>(match.referee().state());
  frame.robots.resize(static_cast<std::size_t>(world.robot_count()));
  for (int i = 0; i < world.robot_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    const field::RobotState& state = world.robot(i);
    replay::RobotFrame& r = frame.robots[k];
    r = replay::RobotFrame{};  // nothing left over from the frame this storage held before
    r.present = state.present;
    r.x_m = state.pose_field.x_m;
    r.y_m = state.pose_field.y_m;
    r.orientation_rad = state.pose_field.orientation_rad;
    r.vx_mps = state.velocity_field.x;
    r.vy_mps = state.velocity_field.y;
    r.omega_radps = state.omega_radps;
    if (k < commands.size()) {
      r.cmd_vx_mps = commands[k].vx_mps;
      r.cmd_vy_mps = commands[k].vy_mps;
      r.cmd_omega_radps = commands[k].omega_radps;
    }
    r.health = static_cast<int>(match.monitor().records()[k].state);
    r.wheel_count = std::min(state.wheel_count, replay::kMaxFrameWheels);
    const proto::AgentStatus* status = k < outputs.size() ? &outputs[k].status() : nullptr;
    if (status != nullptr) {
      r.slip_residual_mps = status->slip_residual_mps();
      r.watchdog_braking = status->watchdog_braking();
    }
    for (int w = 0; w < r.wheel_count; ++w) {
      const auto j = static_cast<std::size_t>(w);
      r.wheel_speed_radps[j] = state.wheels[j].speed_radps;
      r.voltage_v[j] = state.wheels[j].voltage_v;
      r.current_a[j] = state.wheels[j].current_a;
      r.wheel_health[j] = status != nullptr && w < status->wheel_health_size() ? status->wheel_health(w) : 0;
    }
  }
  const field::BallState ball = world.ball();
  frame.ball = {ball.position_field.x, ball.position_field.y, ball.velocity_field.x, ball.velocity_field.y};
}

}  // namespace omni::server
