#pragma once
// What a match is built from: the options of `omniteam match` / `omniteam-server --match`,
// and the world, scheduled faults and Match they make. run_match builds it to play;
// `omniteam replay --verify` builds the very same from a log header to re-simulate.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "core/sim_time.hpp"
#include "server/link/agent_hub.hpp"
#include "server/match/match.hpp"
#include "server/ssl/external_team.hpp"
#include "server/ssl/grsim_port.hpp"
#include "server/ssl/referee_input.hpp"
#include "server/ssl/referee_publisher.hpp"
#include "server/ssl/simulation_control_port.hpp"
#include "server/ssl/synchronous_simulation.hpp"
#include "server/ssl/vision_options.hpp"

namespace omni::server {

/// The live view (server/view), opt-in: a page served on `listen` that shows the match as
/// it runs, and lets whoever holds the match's steering token steer it.
struct ViewOptions {
  bool enabled = false;
  ssl::UdpAddress listen{0x7f000001u, 8090};  ///< an IPv4 address and TCP port (port 0: any free one)
  double frame_rate_hz = 30;                  ///< frames streamed per second of wall time, at most (1 … 60)
  bool start_paused = false;                  ///< the clock held from the start, until the page resumes it
  /// Errors: a frame rate outside 1 … 60.
  Status check() const;
};

struct MatchRunOptions {
  MatchConfig match{};
  bool division_a = false;
  /// The field instead of a division (every length given); empty: division_a decides.
  std::optional<field::FieldSpec> custom_field;
  field::BallSpec ball{};
  /// Each team's robots by number (robots_per_team specs, or empty: every robot is the
  /// default robot). A team may mix robot types.
  std::vector<field::RobotSpec> blue_robots;
  std::vector<field::RobotSpec> yellow_robots;
  std::vector<field::FloorPatch> floor_patches;  ///< field frame; grip friction_scale × the carpet's
  double motor_timeout_s = 0.05;  ///< the world's motor drivers cut a silent robot's motors after this (sim time)
  /// The clock and how a lockstep tick waits for its answers (a missed answer waits
  /// deadline_s; max_consecutive_missed in a row: unresponsive).
  ClockPolicy clock;
  bool inproc_agents = false;          ///< agents inside the server (no sockets), lockstep only
  /// In-process agents: 2 runs half of the robots' firmware, wheel models and sensors on a
  /// second thread (the same results, a second core busy); 1: all on the tick loop's thread.
  int inproc_threads = 1;
  std::uint16_t port = 0;
  std::string token;
  ControlPeriod control_period = ControlPeriod::one_millisecond();
  double register_timeout_s = 60.0;  ///< long enough to start the agents by hand in another terminal
  LinkChaos link_chaos;                ///< faults injected on the tick link (off)
  std::vector<std::string> faults;     ///< "blue:2:motor1:open@30s", …
  double progress_interval_s = 1.0;    ///< wall time between progress lines (0: none)
  std::string log_path;                ///< write the match log here (empty: no log)
  ssl::VisionOutputOptions vision;     ///< live SSL-Vision output (off); noise and latency are the match's
  ssl::RefereeOutputOptions referee_output;  ///< the referee's Referee messages (off)
  /// A team whose strategy is "external" takes its commands on this port (the SSL
  /// simulation protocol's robot control).
  ssl::ExternalTeamOptions blue_external{ssl::kDefaultBlueControl, std::nullopt};
  ssl::ExternalTeamOptions yellow_external{ssl::kDefaultYellowControl, std::nullopt};
  ssl::SimulationControlOptions simulation_control;  ///< teleports from outside (off)
  ssl::GrSimOptions grsim;                           ///< grSim's command port (off)
  ssl::RefereeInputOptions referee_input;            ///< an outside game controller (match.referee.external)
  ssl::SynchronousOptions synchronous;               ///< the client steps the match (off)
  ViewOptions view;                                  ///< the live view in a browser (off)
};

/// A parsed --fault.
struct ScheduledFault {
  double time_s = 0.0;
  field::Fault fault;
  std::string text;
};

/// "team:number:motorK:kind[=value]@Ts" with kind one of open, weak (=scale, default
/// 0.5), locked, encoder_dead, encoder_stuck, lifted. Errors name the part that is wrong.
Result<ScheduledFault> parse_fault(const std::string& text, int robots_per_team);

/// Errors: the fault's motor is not one the robot has ("yellow 3 has 4 motors, motor1 …
/// motor4"), naming the robot by team and number.
Status check_fault_fits(const ScheduledFault& fault, const MatchRunOptions& options);

struct MatchSetup {
  field::WorldSpec spec;
  std::unique_ptr<field::World> world;
  std::vector<ScheduledFault> faults;
  MatchConfig config;  ///< as the match runs it (the monitor's lockstep rule applied)
  std::unique_ptr<Match> match;
};

/// The field the options describe (custom, or their division).
field::FieldSpec match_field(const MatchRunOptions& options);
/// The spec of robot `number` of `team` (the team's list, or the default robot).
field::RobotSpec match_robot(const MatchRunOptions& options, TeamColor team, int number);
/// The world for a match: both teams' robots (blue first) on the options' field.
field::WorldSpec match_world(const MatchRunOptions& options);

/// Builds world, faults and match (its strategies from `factory`, default: built-ins and
/// plug-ins). Errors: team size, clock/agents combination, faults, strategies.
Result<MatchSetup> setup_match(const MatchRunOptions& options, const StrategyFactory& factory = {});

}  // namespace omni::server
