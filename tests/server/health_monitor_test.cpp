// The health monitor in-process: classification from agent reports and adaptation.

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "kinematics/degraded_allocation.hpp"
#include "server/match/health_monitor.hpp"
#include "server/match/match.hpp"
#include "server/runtime/agent_link.hpp"

namespace omni::server {
namespace {

// A status as an agent with the given failed wheels would report it.
proto::WheelOutput status_with_failed(const std::vector<int>& failed, const kinematics::WheelLayout& layout = {}) {
  const kinematics::Kinematics k = kinematics::Kinematics::create(layout).value();
  const kinematics::DegradedAllocation allocation = kinematics::DegradedAllocation::create(k, failed).value();
  proto::WheelOutput out;
  for (int w = 0; w < 4; ++w) {
    bool dead = false;
    for (int f : failed) dead = dead || f == w;
    out.mutable_status()->add_wheel_health(dead ? proto::WHEEL_HEALTH_FAILED : proto::WHEEL_HEALTH_OK);
  }
  proto::Capability* c = out.mutable_status()->mutable_capability();
  c->set_omnidirectional(allocation.omnidirectional());
  c->set_speed_scale(failed.empty() ? 1.0 : 0.45);
  for (Eigen::Index col = 0; col < allocation.achievable_motions().cols(); ++col) {
    for (int r = 0; r < 3; ++r) c->add_achievable_motions(allocation.achievable_motions()(r, col));
  }
  return out;
}

// A link that only remembers which agents the monitor released.
class ReleaseLog final : public AgentLink {
 public:
  void exchange(std::span<const proto::ControlTick>, std::span<proto::WheelOutput>, std::span<bool>) override {}
  void release(int robot) override { released.push_back(robot); }
  std::vector<int> released;
};

// The robots taken out by the requests made so far.
std::vector<int> taken_out(const Requests& requests) {
  std::vector<int> robots;
  for (const Placement& p : requests.placements()) {
    if (p.kind == Placement::Kind::take_out) robots.push_back(p.robot);
  }
  return robots;
}

struct MonitorRig {
  field::World world = field::World::create(match_world(1, false, 1)).value();
  ReleaseLog link;
  Requests requests{world, link};
  HealthMonitor monitor{{}, {TeamColor::blue, TeamColor::yellow}, {0, 0}};
  std::vector<proto::WheelOutput> outputs = {status_with_failed({}), status_with_failed({})};
  std::vector<double> answered = {0.0, 0.0};
  std::vector<std::uint64_t> missed = {0, 0};
  std::vector<HighLevelCommand> commanded = std::vector<HighLevelCommand>(2);
  void observe() { monitor.observe(world, requests, outputs, answered, missed, commanded); }
};

TEST(HealthMonitor, ClassifiesFromTheAgentsReports) {
  MonitorRig rig;
  rig.observe();
  EXPECT_EQ(rig.monitor.records()[0].state, strategy::RobotHealth::healthy);
  rig.outputs[0] = status_with_failed({0});
  rig.observe();
  EXPECT_EQ(rig.monitor.records()[0].state, strategy::RobotHealth::degraded);
  EXPECT_EQ(rig.monitor.records()[0].reason, "motor 1 failed (agent report)");
  rig.outputs[0] = status_with_failed({0, 2});
  rig.observe();
  EXPECT_EQ(rig.monitor.records()[0].state, strategy::RobotHealth::non_omnidirectional);
  const auto events = rig.monitor.take_events();
  ASSERT_GE(events.size(), 3u);
  EXPECT_EQ(events.back().detail, "non_omnidirectional: motor 1, 3 failed (agent report)");
}

TEST(HealthMonitor, DegradedRobotsGetScaledSpeedLimits) {
  MonitorRig rig;
  rig.outputs[0] = status_with_failed({1});
  rig.observe();
  const HighLevelCommand fast = rig.monitor.adapt(0, {0.0, 3.0, 0.0, 0.0, false}, {0.0, 3.0, 0.0, 0.0, false}, 1.0 / 60,
                                                  rig.world.robot(0));
  EXPECT_NEAR(std::hypot(fast.vx_mps, fast.vy_mps), 3.0 * 0.45, 1e-9);
  const HighLevelCommand healthy = rig.monitor.adapt(1, {0.0, 3.0, 0.0, 0.0, false}, {}, 1.0 / 60, rig.world.robot(1));
  EXPECT_NEAR(healthy.vy_mps, 3.0, 1e-9);
}

TEST(HealthMonitor, ANonOmnidirectionalRobotOnlyGetsMotionsItCanMake) {
  MonitorRig rig;
  rig.outputs[0] = status_with_failed({0, 2});
  rig.observe();
  const RobotHealthRecord& record = rig.monitor.records()[0];
  ASSERT_FALSE(record.omnidirectional);
  // Whatever is asked, what reaches the robot lies in its achievable subspace.
  int moving = 0;
  for (const HighLevelCommand& wanted : {HighLevelCommand{1.0, 0.0, 0.0, 0, false}, HighLevelCommand{0.0, 1.0, 0.0, 0, false},
                                         HighLevelCommand{0.5, -0.5, 2.0, 0, false}, HighLevelCommand{0.0, 0.0, 3.0, 0, false}}) {
    const HighLevelCommand c = rig.monitor.adapt(0, wanted, {}, 1.0 / 60, rig.world.robot(0));
    const kinematics::BodyVector v(c.vx_mps, c.vy_mps, rig.world.robot_spec(0).layout.contact_radius_m * c.omega_radps);
    const kinematics::BodyVector inside = record.achievable * (record.achievable.transpose() * v);
    EXPECT_LT((inside - v).norm(), 1e-9) << c.vx_mps << " " << c.vy_mps << " " << c.omega_radps;
    moving += v.norm() > 1e-3;
  }
  EXPECT_GE(moving, 3) << "it still gets something to do";
}

TEST(HealthMonitor, ANonOmnidirectionalRobotStopsThenTurnsThenDrivesWhereItCannotTranslate) {
  MonitorRig rig;
  rig.outputs[0] = status_with_failed({0, 2});
  rig.observe();
  const RobotHealthRecord& record = rig.monitor.records()[0];
  ASSERT_FALSE(record.omnidirectional);
  const double radius = rig.world.robot_spec(0).layout.contact_radius_m;
  // The plane of its achievable motions in (vx, vy, R·ω) has a normal; a translation along
  // the normal's planar part is one the robot cannot make without turning.
  const kinematics::BodyVector normal = record.achievable.col(0).cross(record.achievable.col(1));
  const double planar = std::hypot(normal.x(), normal.y());
  ASSERT_GT(planar, 0.1);
  const HighLevelCommand wanted{normal.x() / planar, normal.y() / planar, 0.0, 0.0, false};
  // Still moving: it is stopped first (the motion it can no longer control dies away).
  field::RobotState moving = rig.world.robot(0);
  moving.velocity_field = {0.4, 0.3};
  const HighLevelCommand stop = rig.monitor.adapt(0, wanted, {}, 1.0 / 60, moving);
  EXPECT_EQ(stop.vx_mps, 0.0);
  EXPECT_EQ(stop.vy_mps, 0.0);
  EXPECT_EQ(stop.omega_radps, 0.0);
  // At rest: it turns (a motion it can make, mostly rotation) …
  field::RobotState resting = rig.world.robot(0);
  resting.velocity_field = {0.0, 0.0};
  resting.omega_radps = 0.0;
  const HighLevelCommand turn = rig.monitor.adapt(0, wanted, {}, 1.0 / 60, resting);
  const kinematics::BodyVector turning(turn.vx_mps, turn.vy_mps, radius * turn.omega_radps);
  EXPECT_LT((record.achievable * (record.achievable.transpose() * turning) - turning).norm(), 1e-9);
  EXPECT_GE(std::abs(turn.omega_radps), 0.4);
  EXPECT_LT(std::hypot(turn.vx_mps, turn.vy_mps), radius * std::abs(turn.omega_radps));
  // … and once the wish points along a direction it can drive in, it drives there.
  const HighLevelCommand aligned{-normal.y() / planar, normal.x() / planar, 0.0, 0.0, false};  // ⟂ the normal: achievable
  for (int frame = 0; frame < 3; ++frame) {
    const HighLevelCommand drive = rig.monitor.adapt(0, aligned, {}, 1.0 / 60, resting);
    EXPECT_GT(drive.vx_mps * aligned.vx_mps + drive.vy_mps * aligned.vy_mps, 0.9) << "frame " << frame;
  }
}

TEST(HealthMonitor, TheAchievableMotionsAreReadWithTheRobotsOwnContactRadius) {
  // A small robot (R = 0.06 m): its agent reports the basis in (vx, vy, R·ω) with its R.
  field::WorldSpec spec = match_world(1, false, 1);
  spec.robots[0].spec.layout.contact_radius_m = 0.06;
  spec.robots[0].spec.chassis_radius_m = 0.085;
  field::World world = field::World::create(spec).value();
  ReleaseLog link;
  Requests requests{world, link};
  HealthMonitor monitor{{}, {TeamColor::blue, TeamColor::yellow}, {0, 0}};
  std::vector<proto::WheelOutput> outputs = {status_with_failed({0, 2}, spec.robots[0].spec.layout), status_with_failed({})};
  const std::vector<double> answered = {0.0, 0.0};
  const std::vector<std::uint64_t> missed = {0, 0};
  const std::vector<HighLevelCommand> commanded(2);
  monitor.observe(world, requests, outputs, answered, missed, commanded);
  const RobotHealthRecord& record = monitor.records()[0];
  ASSERT_FALSE(record.omnidirectional);
  const double radius = spec.robots[0].spec.layout.contact_radius_m;
  for (const HighLevelCommand& wanted : {HighLevelCommand{0.5, -0.5, 2.0, 0, false}, HighLevelCommand{0.0, 0.0, 3.0, 0, false}}) {
    const HighLevelCommand c = monitor.adapt(0, wanted, {}, 1.0 / 60, world.robot(0));
    const kinematics::BodyVector v(c.vx_mps, c.vy_mps, radius * c.omega_radps);
    const kinematics::BodyVector inside = record.achievable * (record.achievable.transpose() * v);
    EXPECT_LT((inside - v).norm(), 1e-9) << "achievable with R = 0.06 m: " << c.vx_mps << " " << c.vy_mps << " " << c.omega_radps;
  }
}

TEST(HealthMonitor, SilentAgentMakesTheRobotUnresponsiveAndTakesItOut) {
  MonitorRig rig;
  for (int i = 0; i < 400; ++i) rig.world.step();  // 0.4 s without an answer from anyone
  rig.answered[1] = rig.world.time_s();
  rig.monitor.observe(rig.world, rig.requests, rig.outputs, rig.answered, rig.missed, rig.commanded);
  EXPECT_EQ(taken_out(rig.requests), std::vector<int>{0});
  EXPECT_EQ(rig.link.released, std::vector<int>{0}) << "the link stops expecting its agent";
  EXPECT_EQ(rig.monitor.records()[0].state, strategy::RobotHealth::unresponsive);
  EXPECT_FALSE(rig.world.robot(0).present);
  EXPECT_TRUE(rig.world.robot(1).present);
  const HighLevelCommand c = rig.monitor.adapt(0, {1.0, 1.0, 1.0, 3.0, true}, {}, 1.0 / 60, rig.world.robot(0));
  EXPECT_EQ(c.vx_mps, 0.0);
  EXPECT_EQ(c.kick_speed_mps, 0.0);
}

TEST(HealthMonitor, ARobotThatDoesNotMoveAsCommandedIsMarkedDegradedByObservation) {
  MonitorRig rig;
  rig.commanded[0] = {0.0, 1.0, 0.0, 0.0, false};  // told to drive; nobody drives the world here
  for (int tick = 0; tick < 150; ++tick) {           // 2.5 s at 60 Hz
    for (int s = 0; s < 17; ++s) rig.world.step();
    rig.answered = {rig.world.time_s(), rig.world.time_s()};
    rig.observe();
  }
  EXPECT_EQ(rig.monitor.records()[0].state, strategy::RobotHealth::degraded);
  EXPECT_NE(rig.monitor.records()[0].reason.find("server observation"), std::string::npos);
  EXPECT_EQ(rig.monitor.records()[1].state, strategy::RobotHealth::healthy);  // not commanded: fine
}

TEST(HealthMonitor, ARobotTheLinkGaveUpOnIsTakenOutWithTheLinksReason) {
  MonitorRig rig;
  const std::vector<std::string> given_up = {"", "its agent answered in 480 ms on average over the last 1.0 s"};
  rig.monitor.observe(rig.world, rig.requests, rig.outputs, rig.answered, rig.missed, rig.commanded, given_up);
  EXPECT_EQ(rig.monitor.records()[0].state, strategy::RobotHealth::healthy);
  EXPECT_EQ(rig.monitor.records()[1].state, strategy::RobotHealth::unresponsive);
  EXPECT_EQ(rig.monitor.records()[1].reason, given_up[1]);
  EXPECT_TRUE(rig.monitor.records()[1].removed);
  EXPECT_EQ(taken_out(rig.requests), std::vector<int>{1});
  EXPECT_FALSE(rig.world.robot(1).present);
}

}  // namespace
}  // namespace omni::server

namespace omni::server {
namespace {

TEST(HealthMonitor, ARobotTakenOutComesBackAtTheNextStoppageOnceItsAgentAnswersAgain) {
  MonitorRig rig;
  for (int i = 0; i < 400; ++i) rig.world.step();  // 0.4 s without a word from robot 0's agent
  rig.answered[1] = rig.world.time_s();
  rig.monitor.observe(rig.world, rig.requests, rig.outputs, rig.answered, rig.missed, rig.commanded);
  ASSERT_EQ(taken_out(rig.requests), std::vector<int>{0});
  ASSERT_FALSE(rig.world.robot(0).present);
  (void)rig.monitor.take_events();

  // A fresh agent answers for it. During play it stays out …
  for (int i = 0; i < 20; ++i) rig.world.step();
  rig.answered = {rig.world.time_s(), rig.world.time_s()};
  rig.monitor.observe(rig.world, rig.requests, rig.outputs, rig.answered, rig.missed, rig.commanded, {}, /*stoppage=*/false);
  EXPECT_TRUE(rig.monitor.records()[0].removed);
  EXPECT_FALSE(rig.world.robot(0).present);
  // … and not while the link still gives up on it, or it misses answers.
  const std::vector<std::string> given_up = {"its agent missed 3 lockstep deadlines of 500 ms in a row", ""};
  rig.monitor.observe(rig.world, rig.requests, rig.outputs, rig.answered, rig.missed, rig.commanded, given_up, true);
  EXPECT_TRUE(rig.monitor.records()[0].removed);
  rig.missed[0] = 1;
  rig.monitor.observe(rig.world, rig.requests, rig.outputs, rig.answered, rig.missed, rig.commanded, {}, true);
  EXPECT_TRUE(rig.monitor.records()[0].removed);
  rig.missed[0] = 0;

  // At a stoppage it comes on at the touch line of its own half, healthy.
  rig.monitor.observe(rig.world, rig.requests, rig.outputs, rig.answered, rig.missed, rig.commanded, {}, true);
  const RobotHealthRecord& record = rig.monitor.records()[0];
  ASSERT_FALSE(rig.requests.placements().empty());
  EXPECT_EQ(rig.requests.placements().back().kind, Placement::Kind::put_back) << "it comes back through a request";
  EXPECT_FALSE(record.removed);
  EXPECT_EQ(record.state, strategy::RobotHealth::healthy);
  EXPECT_EQ(record.reason, "its agent rejoined");
  ASSERT_TRUE(rig.world.robot(0).present);
  const field::Pose pose = rig.world.robot(0).pose_field;
  EXPECT_LT(pose.x_m, 0.0) << "blue's own half";
  EXPECT_NEAR(pose.y_m, -rig.world.field().width_m / 2, 0.2) << "on the touch line";
  bool announced = false;
  for (const MatchEvent& e : rig.monitor.take_events()) announced = announced || (e.kind == EventKind::adaptation && e.robot == 0);
  EXPECT_TRUE(announced);
  const HighLevelCommand c = rig.monitor.adapt(0, {1.0, 0.0, 0.0, 0.0, false}, {1.0, 0.0, 0.0, 0.0, false}, 1.0 / 60,
                                               rig.world.robot(0));
  EXPECT_GT(c.vx_mps, 0.0) << "it is commanded again";
}

}  // namespace
}  // namespace omni::server
