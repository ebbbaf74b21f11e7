#pragma once
// One robot's firmware behind the agent link: turns each ControlTick into a WheelOutput
// with the Controller. Transport-free, so the agent process, in-process agents and
// tests share it.

#include "core/result.hpp"
#include "proto/agent_link.pb.h"
#include "robot_agent/controller.hpp"

namespace omni::agent {

/// The robot model from the description the server sent. Errors name the bad field.
Result<RobotModel> model_from_description(const proto::RobotDescription& description);

class AgentSession {
 public:
  /// From an accepted Welcome. Errors: refused welcome, bad description or period.
  static Result<AgentSession> create(const proto::Welcome& welcome, const ControllerTuning& tuning = {});

  /// Answers one tick. Returns an error (and leaves *output untouched) for a tick with the
  /// wrong number of wheels. After the first few ticks this does not allocate: the output
  /// message's repeated fields keep their capacity.
  Status handle(const proto::ControlTick& tick, proto::WheelOutput* output);

  const Controller& controller() const { return controller_; }

 private:
  explicit AgentSession(Controller controller) : controller_(std::move(controller)) {}
  Controller controller_;
  ControllerInput input_;
};

}  // namespace omni::agent
