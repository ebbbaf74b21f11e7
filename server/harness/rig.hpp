#pragma once
// The scenario library: a world with its robots and their in-process agents, ready for a
// TickLoop, and the command sources tests and benchmarks drive it with. The firmware
// tests, the state-hash pins, the allocation counts, the in-process references of the
// process tests and the log tests build their runs from here instead of each writing its
// own rig. (Whole matches are set up by setup_match; their agents come from here.)

#include <span>
#include <vector>

#include "core/result.hpp"
#include "core/sim_time.hpp"
#include "field/world.hpp"
#include "robot_agent/controller.hpp"
#include "server/harness/inproc_link.hpp"
#include "server/runtime/scenario.hpp"

namespace omni::server {

/// One robot of a rig: its spec, where it starts, and (optionally) the Welcome its agent
/// gets — by default the one the server would send for the spec.
struct RigRobot {
  field::RobotSpec spec{};
  field::Pose start{-1.0, -0.5, 0.3};
  proto::Welcome welcome{};  ///< not accepted(): make_welcome(spec, control period)
};

struct RigOptions {
  ControlPeriod control_period = ControlPeriod::one_millisecond();
  field::Vec2 ball{3.0, 2.5};      ///< out of the robots' way
  std::uint64_t seed = 1;          ///< the world's sensor-noise seed
  agent::ControllerTuning tuning{};
};

/// A world and one in-process agent per robot.
struct AgentRig {
  field::World world;
  InprocLink link;
};

/// Errors: a robot spec the world refuses, a Welcome an agent refuses.
Result<AgentRig> make_agent_rig(std::span<const RigRobot> robots, const RigOptions& options = {});

/// The world of `spec` (a match's: match_world; a scenario's: scenario_world) and one
/// in-process agent per robot, each told what the server would tell it.
Result<AgentRig> make_agent_rig(const field::WorldSpec& spec, ControlPeriod control_period = ControlPeriod::one_millisecond());

/// One in-process agent per robot of `spec`, each told what the server would tell it
/// (make_welcome): the agents of a world built elsewhere (setup_match's). `helper`: as
/// InprocLink::create's.
Result<InprocLink> inproc_agents_for(const field::WorldSpec& spec, ControlPeriod control_period,
                                     const agent::ControllerTuning& tuning = {}, HelperThread* helper = nullptr);

/// Robots side by side along y = −0.5 (2 m apart, from x = −1), each with the given spec.
std::vector<RigRobot> robots_in_a_row(std::span<const field::RobotSpec> specs);

/// Every robot forward (y in R) at `speed_mps`, then told to stop at `stop_s`: a braking test.
class DriveThenStop final : public Scenario {
 public:
  DriveThenStop(double speed_mps, double stop_s) : speed_mps_(speed_mps), stop_s_(stop_s) {}
  void command(const field::World& world, const ScenarioContext& context, Requests& requests,
               std::span<HighLevelCommand> commands) override;
  bool finished() const override { return false; }

 private:
  double speed_mps_;
  double stop_s_;
};

/// A robot the benchmarks compare, with the name they print.
struct NamedRobot {
  const char* name;
  field::RobotSpec spec;
};

/// "3 wheels" (regular at 30°, contact radius 75 mm, 2.2 kg), "4 wheels" (the default
/// SSL-style robot) and "5 wheels" (regular at 18°, 2.8 kg): the fault campaign's and the
/// motion benchmark's robots.
std::vector<NamedRobot> benchmark_robots();

/// What WaypointScenario::square gave one robot of `spec` (starting at the origin) with
/// wheel `lifted` off the floor from 0.3 s: the slip-isolation run of the lifted-wheel
/// test and of motion_bench.
struct LiftedWheelSquare {
  bool finished = false;        ///< every corner reached within the time limit
  double worst_corner_m = 0.0;  ///< over the corners reached
  int report_ticks = 0;         ///< ticks whose status names a slipping wheel
  int right_ticks = 0;          ///< … naming the lifted one
  double worst_other_slip_mps = 0.0;  ///< largest contact slip of a wheel on the floor
};

/// `seed` seeds the sensors' noise. Errors: a spec the world refuses, no wheel `lifted`.
Result<LiftedWheelSquare> lifted_wheel_square(const field::RobotSpec& spec, int lifted,
                                              ControlPeriod control_period = ControlPeriod::one_millisecond(),
                                              double time_limit_s = 40.0, std::uint64_t seed = 1);

/// Every robot gets the same command, in its frame R, for ever.
class ConstantScenario final : public Scenario {
 public:
  explicit ConstantScenario(HighLevelCommand command) : command_(command) {}
  void command(const field::World& world, const ScenarioContext& context, Requests& requests,
               std::span<HighLevelCommand> commands) override;
  bool finished() const override { return false; }

 private:
  HighLevelCommand command_;
};

}  // namespace omni::server
