#pragma once
// Scripted scenarios: high-level commands without a strategy, so agents can be driven
// and tested for real before (and besides) the match runtime. A scenario sees the
// world as a vision system would (ground-truth poses at vision rate) and commands each
// robot a velocity in its own frame R.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "field/world.hpp"
#include "proto/agent_link.pb.h"
#include "server/runtime/tick_record.hpp"

namespace omni::server {

/// What the tick loop knows besides the world: the agents' last answers and when they came.
struct ScenarioContext {
  std::span<const proto::WheelOutput> outputs;  ///< per robot, the last answer
  std::span<const double> last_answer_time_s;   ///< per robot, sim time of the last answer (−1: none yet)
  std::span<const std::uint64_t> consecutive_missed;  ///< per robot, exchanges in a row without an answer
  std::span<const std::string> link_given_up;  ///< per robot, why the link no longer waits for it ("": it does), or empty
  double vision_period_s = 1.0 / 60;
};

/// The tick loop's command source.
class Scenario {
 public:
  virtual ~Scenario() = default;
  /// Called at vision rate; fills commands[i] for robot i. A scenario acts on the world
  /// only through `requests`, as a referee does (place ball and robots, take a robot out).
  virtual void command(const field::World& world, const ScenarioContext& context, Requests& requests,
                       std::span<HighLevelCommand> commands) = 0;
  /// True once the scenario has nothing more to do.
  virtual bool finished() const = 0;
};

/// The rule a match applies too: a robot whose agent the link gave up on (missed
/// deadlines, persistently slow) is stopped and taken out of play. Scenarios call it first.
void take_out_given_up(const ScenarioContext& context, Requests& requests, std::span<HighLevelCommand> commands);

/// Field-frame velocity to frame R for a robot with orientation ψ (docs/frames.md).
HighLevelCommand to_robot_frame(double vx_field_mps, double vy_field_mps, double omega_radps, double orientation_rad);

/// Drives robots to a sequence of poses at a speed limit, stopping at each for a dwell,
/// like a vision-based team's position controller.
class WaypointScenario final : public Scenario {
 public:
  static constexpr double kArrivedM = 0.02;  ///< "there": within 20 mm of the target
  struct Leg {
    field::Pose target;   ///< field frame
    double speed_mps;     ///< cruise speed
  };
  struct Arrival {
    int robot = 0;
    int leg = 0;
    double time_s = 0.0;     ///< when the leg's error was taken: its schedule's end (drive time + dwell)
    double arrived_s = -1.0;  ///< when the robot really got there: first within kArrivedM of the target (−1: never)
    double position_error_m = 0.0;
    double heading_error_rad = 0.0;
  };
  /// legs[r] is robot r's route; a robot with no legs is held where it is. Each leg gets
  /// time to drive (distance / speed + 1.5 s) and then dwell_s standing, after which its
  /// error is recorded and the next leg starts.
  WaypointScenario(std::vector<std::vector<Leg>> legs, double dwell_s = 0.5);

  /// "robot 1 drives a 1 m square at 1 m/s": robot 0 from its start pose round a square
  /// (+x, then +y, then back), keeping its heading; every other robot holds still.
  static std::unique_ptr<WaypointScenario> square(const field::World& world, double side_m = 1.0,
                                                  double speed_mps = 1.0);

  void command(const field::World& world, const ScenarioContext& context, Requests& requests,
               std::span<HighLevelCommand> commands) override;
  bool finished() const override;
  const std::vector<Arrival>& arrivals() const { return arrivals_; }

 private:
  std::vector<std::vector<Leg>> legs_;
  std::vector<int> current_;
  std::vector<double> leg_started_s_;
  std::vector<double> leg_budget_s_;
  std::vector<double> leg_arrived_s_;
  std::vector<field::Pose> hold_;  // where a robot without a leg stays
  double dwell_s_;
  bool initialised_ = false;
  std::vector<Arrival> arrivals_;
};

/// A scenario by name, for omniteam-server: "square" (robot 0 drives a 1 m square at
/// 1 m/s) or "idle" (everybody stands still). Errors list the known names.
Result<std::unique_ptr<Scenario>> make_scenario(const std::string& name, const field::World& world);

}  // namespace omni::server
