#pragma once
// One control tick as a typed record (DESIGN.md "One tick, as a pipeline"). TickLoop fills
// it; the recorder, the progress line, verify and the summaries read it as observers —
// none of them wraps the command source or re-derives what the loop did. The referee, the
// health monitor and scripted scenarios change the world only through Requests, which the
// loop applies and lists here.

#include <cstdint>
#include <span>
#include <vector>

#include "field/world.hpp"
#include "proto/agent_link.pb.h"
#include "server/runtime/event.hpp"
#include "strategy/strategy.hpp"

namespace omni::server {

/// One robot's high-level command, in its frame R (the strategy host's RobotOrder).
using HighLevelCommand = strategy::RobotOrder;

/// What a control tick did with a robot's answer.
enum class OutputFate : std::uint8_t {
  missed,    ///< no answer arrived: the last voltages stay, as a real motor driver would keep them
  answered,  ///< the answer to this tick, applied
  late,      ///< an answer to an earlier tick (realtime), applied
  refused,   ///< an answer arrived but was not applied (a value not finite); the last command stays
};

/// "missed", "answered", "late", "refused".
const char* to_string(OutputFate fate);

/// A change to the world someone asked for at a vision tick, as the loop applied it.
struct Placement {
  enum class Kind : std::uint8_t {
    robot,     ///< a robot moved to `pose` (at rest)
    ball,      ///< the ball moved to `ball` (with `ball_velocity`: at rest unless an outside request gave one)
    take_out,  ///< a robot stopped and taken off the field
    put_back,  ///< a robot taken out brought back at `pose`
  };
  Kind kind = Kind::robot;
  int robot = -1;
  field::Pose pose{};
  field::Vec2 ball{};
  field::Vec2 ball_velocity{};
  bool rolling = true;        ///< ball: rolling (else sliding)
  bool release_agent = true;  ///< take_out: the link stopped expecting its agent
  bool applied = true;  ///< false: the world refused it (a pose not finite, no such robot)
};

class AgentLink;
class Requests;

/// An outside source's placement as the event that records it (EventKind::outside_placement;
/// detail the kind; values: robot and put_back: world index, x, y [m], orientation [rad];
/// ball: x, y [m], vx, vy [m/s], rolling (0/1); take_out: world index, release_agent (0/1)).
MatchEvent outside_placement_event(const Placement& placement, double time_s);
/// Makes the placement such an event records, through `requests` (a re-simulation).
/// Errors: not an outside_placement, or values that do not fit its kind.
Status apply_outside_placement(const MatchEvent& event, Requests& requests);

/// An outside source's fault as the event that records it (EventKind::outside_fault; team
/// and robot: who it is; detail "wheel W: kind"; values: world index, wheel (0-based),
/// field::FaultKind, torque scale).
MatchEvent outside_fault_event(const field::Fault& fault, std::string team, int number, double time_s);
/// Injects the fault such an event records, through `requests` (a re-simulation).
/// Errors: not an outside_fault, values that do not fit, or a fault the world refuses.
Status apply_outside_fault(const MatchEvent& event, Requests& requests);

/// The request path: the only way a command source changes the world. Each request is
/// applied at once, in the order made, so an official sees what it asked for (the
/// referee the robots it placed; the monitor, which runs after it, the placed robots),
/// and listed in the tick's record. Outside inputs (simulation control, steering) are to
/// enter here too, so they are recorded and re-simulated like the rest.
class Requests {
 public:
  Requests(field::World& world, AgentLink& link) : world_(world), link_(link) { placements_.reserve(64); }

  void place_robot(int robot, const field::Pose& pose);
  void place_ball(field::Vec2 position, field::Vec2 velocity = {}, bool rolling = true);
  /// Stops the robot and takes it off the field; with release_agent the link stops
  /// expecting its agent too (a fresh agent may register for it).
  void take_out(int robot, bool release_agent = true);
  /// Brings a robot that was taken out back onto the field at `pose`.
  void put_back(int robot, const field::Pose& pose);
  /// Injects a fault now (outside software: the live view), reporting the outside_fault
  /// event that records it (team and number name the robot in it). Errors: the world
  /// refuses the fault (no such robot or wheel, a torque scale outside [0, 1]).
  Status inject_fault(const field::Fault& fault, const std::string& team, int number);
  /// An event of this tick (kept in the record; the match keeps its own history).
  void report(MatchEvent event) { events_.push_back(std::move(event)); }

  std::span<const Placement> placements() const { return placements_; }
  std::span<const MatchEvent> events() const { return events_; }
  /// Reports an outside_placement event for each placement from index `first` on (the ones
  /// an outside source just made), so that the log records them.
  void report_outside_placements(std::size_t first);
  /// Forgets the previous vision tick's requests (storage is kept).
  void clear() {
    placements_.clear();
    events_.clear();
  }

 private:
  field::World& world_;
  AgentLink& link_;
  std::vector<Placement> placements_;
  std::vector<MatchEvent> events_;
};

/// What the loop did at one control tick. Spans point into the loop's own storage and are
/// valid until the next tick.
struct TickRecord {
  std::uint64_t tick = 0;
  double time_s = 0.0;                        ///< sim time at the tick's start
  bool vision = false;                        ///< commands were decided at this tick
  std::uint64_t commands_issued_tick = 0;     ///< when the commands in force were decided
  std::span<const HighLevelCommand> commands;  ///< per robot, the command in force
  std::span<const proto::WheelOutput> outputs;  ///< per robot, its last answer
  std::span<const OutputFate> fates;          ///< per robot, what this tick did with its answer (after the exchange)
  std::span<const std::string> link_given_up;  ///< per robot, why the link gave up on it ("": it did not), as read at the last vision tick; may be empty
  std::span<const Placement> placements;      ///< requested at this tick (vision ticks)
  std::span<const MatchEvent> events;         ///< reported at this tick (vision ticks)
  std::span<const field::FieldEvent> field_events;  ///< of this tick's physics steps (after_tick only): kicks, faults, motor timeouts
};

/// An outside input (the simulation-control protocol, the live view's steering): drained
/// into the requests first in each command phase, before the command source decides, on
/// the tick thread. Registered with TickLoop::take_requests_from.
class RequestSource {
 public:
  virtual ~RequestSource() = default;
  virtual void drain(const field::World& world, Requests& requests) = 0;
};

/// Reads the record; registered with TickLoop::observe. Observers must not change the world.
class TickObserver {
 public:
  virtual ~TickObserver() = default;
  /// At a vision tick, right after the commands were decided, before sensing: the world as
  /// the commands saw it (where a log frame is captured and verify compares).
  virtual void at_vision(const TickRecord& record, const field::World& world) {
    (void)record;
    (void)world;
  }
  /// At the end of every tick, after the step: record.fates says what was applied.
  virtual void after_tick(const TickRecord& record, const field::World& world) {
    (void)record;
    (void)world;
  }
  /// True to end the run (a log that cannot be written, a divergence found).
  virtual bool halted() const { return false; }
};

}  // namespace omni::server
