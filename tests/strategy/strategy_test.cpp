// The strategy host and the built-in strategies, in-process.

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "strategy/host.hpp"
#include "strategy/registry.hpp"

namespace omni::strategy {
namespace {

using ::testing::HasSubstr;

// A scripted strategy: does whatever the test sets.
class Scripted final : public Strategy {
 public:
  enum class Behaviour { go_to, throw_error, nan, absurd };
  explicit Scripted(Behaviour* behaviour) : behaviour_(behaviour) {}
  void tick(const WorldSnapshot& s, std::span<Command> commands) override {
    seen_x_ = s.ours.empty() ? 0.0 : s.ours[0].x_m;
    switch (*behaviour_) {
      case Behaviour::go_to: commands[0] = Command::go_to(1.0, 0.0, 0.0, 2.0); break;
      case Behaviour::throw_error: throw std::runtime_error("boom");
      case Behaviour::nan: commands[0].vx_robot_mps = std::numeric_limits<double>::quiet_NaN(); break;
      case Behaviour::absurd: commands[0].vy_robot_mps = 50.0; break;
    }
  }
  double seen_x_ = 0.0;

 private:
  Behaviour* behaviour_;
};

WorldSnapshot one_robot(double x, double orientation) {
  WorldSnapshot s;
  s.state = GameState::running;
  OwnRobotView r;
  r.x_m = x;
  r.orientation_rad = orientation;
  s.ours.push_back(r);
  return s;
}

TEST(StrategyHost, TargetPoseBecomesAnAccelerationLimitedVelocityInTheRobotFrame) {
  Scripted::Behaviour behaviour = Scripted::Behaviour::go_to;
  StrategyHost host(std::make_unique<Scripted>(&behaviour), {"blue", 1, 1}, true);
  // Robot at the origin facing +x (orientation 0): its forward axis (R's y) is +x, so the
  // target 1 m ahead is straight forward in R. Speed rises by 3 m/s² × 1/60 s per tick.
  const auto& orders = host.tick(one_robot(0.0, 0.0), 1.0 / 60);
  EXPECT_NEAR(orders[0].vx_mps, 0.0, 1e-12);
  EXPECT_NEAR(orders[0].vy_mps, 3.0 / 60, 1e-12);
  const auto& next = host.tick(one_robot(0.0, 0.0), 1.0 / 60);
  EXPECT_NEAR(next[0].vy_mps, 6.0 / 60, 1e-12);
  EXPECT_TRUE(host.errors().empty());
}

TEST(StrategyHost, TheTeamPlayingTowardsMinusXSeesAMirroredField) {
  Scripted::Behaviour behaviour = Scripted::Behaviour::go_to;
  auto strategy = std::make_unique<Scripted>(&behaviour);
  Scripted* raw = strategy.get();
  StrategyHost host(std::move(strategy), {"yellow", 1, 1}, false);
  // Field x = 2 is x = −2 in yellow's team frame; the target (1, 0) in the team frame is
  // field (−1, 0): from field x = 2 facing −x (π) that is straight forward again.
  const auto& orders = host.tick(one_robot(2.0, std::numbers::pi), 1.0 / 60);
  EXPECT_DOUBLE_EQ(raw->seen_x_, -2.0);
  EXPECT_NEAR(orders[0].vx_mps, 0.0, 1e-9);
  EXPECT_GT(orders[0].vy_mps, 0.0);
}

TEST(StrategyHost, ExceptionsAndBadCommandsBecomeASafeStopAndAnError) {
  Scripted::Behaviour behaviour = Scripted::Behaviour::go_to;
  StrategyHost host(std::make_unique<Scripted>(&behaviour), {"blue", 1, 1}, true);
  host.tick(one_robot(0.0, 0.0), 1.0 / 60);
  for (auto [b, text] : {std::pair{Scripted::Behaviour::throw_error, "tick threw: boom"},
                         std::pair{Scripted::Behaviour::nan, "NaN"}, std::pair{Scripted::Behaviour::absurd, "absurd"}}) {
    behaviour = b;
    const auto& orders = host.tick(one_robot(0.0, 0.0), 1.0 / 60);
    EXPECT_EQ(orders[0].vx_mps, 0.0);
    EXPECT_EQ(orders[0].vy_mps, 0.0);
    EXPECT_EQ(orders[0].omega_radps, 0.0);
    ASSERT_FALSE(host.errors().empty());
    EXPECT_THAT(host.errors().back().message, HasSubstr(text));
    EXPECT_THAT(host.errors().back().message, HasSubstr("blue strategy"));
  }
  // It recovers when the strategy does.
  behaviour = Scripted::Behaviour::go_to;
  EXPECT_GT(host.tick(one_robot(0.0, 0.0), 1.0 / 60)[0].vy_mps, 0.0);
  EXPECT_EQ(host.take_new_errors().size(), 3u);
  EXPECT_TRUE(host.take_new_errors().empty());
}

TEST(Registry, UnknownNamesListTheBuiltIns) {
  EXPECT_TRUE(make_builtin("basic").ok());
  const auto unknown = make_builtin("catenaccio");
  ASSERT_FALSE(unknown.ok());
  EXPECT_THAT(unknown.error().message, HasSubstr("unknown strategy 'catenaccio'"));
  EXPECT_THAT(unknown.error().message, HasSubstr("idle, formation, basic"));
}

// A running game: our robots at given spots, ball at (1, 0) in the team frame.
WorldSnapshot game(std::vector<std::pair<double, double>> spots) {
  WorldSnapshot s;
  s.state = GameState::running;
  s.ball = {1.0, 0.0, 0.0, 0.0};
  int n = 0;
  for (auto [x, y] : spots) {
    OwnRobotView r;
    r.number = n++;
    r.x_m = x;
    r.y_m = y;
    s.ours.push_back(r);
  }
  return s;
}

double distance_to_ball(const Command& c, const WorldSnapshot& s) {
  return std::hypot(c.target_x_m - s.ball.x_m, c.target_y_m - s.ball.y_m);
}

TEST(Basic, TheClosestHealthyRobotAttacksAndADegradedOneDoesNot) {
  auto basic = make_builtin("basic").value();
  basic->configure({"blue", 4, 1});
  WorldSnapshot s = game({{-4.3, 0.0}, {0.7, 0.1}, {-1.0, 1.0}, {-2.0, -1.0}});
  std::vector<Command> commands(4);
  basic->tick(s, commands);
  EXPECT_LT(distance_to_ball(commands[1], s), 0.4) << "robot 1, next to the ball, goes for it";

  s.ours[1].health = RobotHealth::degraded;
  s.ours[1].speed_scale = 0.5;
  std::vector<Command> again(4);
  auto fresh = make_builtin("basic").value();
  fresh->configure({"blue", 4, 1});
  fresh->tick(s, again);
  EXPECT_GT(distance_to_ball(again[1], s), 0.4) << "a degraded robot is not the main attacker";
  EXPECT_LT(std::min(distance_to_ball(again[2], s), distance_to_ball(again[3], s)), 0.4) << "someone else attacks";
}

TEST(Basic, ANonOmnidirectionalRobotLeavesTheGoalMouth) {
  auto basic = make_builtin("basic").value();
  basic->configure({"blue", 3, 1});
  WorldSnapshot s = game({{-4.3, 0.0}, {-1.0, 0.5}, {-2.0, -0.5}});
  s.ours[0].health = RobotHealth::non_omnidirectional;
  s.ours[0].omnidirectional = false;
  std::vector<Command> commands(3);
  basic->tick(s, commands);
  // Robot 0 heads for the touch line, and another robot takes the goal.
  EXPECT_GT(std::abs(commands[0].target_y_m), 2.0);
  const bool keeper = std::abs(commands[1].target_x_m + 4.38) < 0.1 || std::abs(commands[2].target_x_m + 4.38) < 0.1;
  EXPECT_TRUE(keeper);
}

TEST(Formation, HoldsItsSlotsAndFacesTheBall) {
  auto formation = make_builtin("formation").value();
  WorldSnapshot s = game({{0, 0}, {0, 0}});
  std::vector<Command> commands(2);
  formation->tick(s, commands);
  EXPECT_EQ(commands[0].mode, Command::Mode::target_pose);
  EXPECT_NEAR(commands[0].target_x_m, -0.95 * 4.5, 1e-9);
  EXPECT_NEAR(commands[0].target_orientation_rad,
              std::atan2(0.0 - commands[0].target_y_m, 1.0 - commands[0].target_x_m), 1e-9);
}

}  // namespace
}  // namespace omni::strategy

#include "strategy/plugin_loader.hpp"

namespace omni::strategy {
namespace {

TEST(Plugins, TheExamplePluginLoadsAndCommandsRobots) {
  auto plugin = load_plugin(EXAMPLE_STRATEGY);
  ASSERT_TRUE(plugin.ok()) << plugin.error().message;
  StrategyHost host(std::move(plugin).value(), {"blue", 2, 1}, true);
  WorldSnapshot s;
  s.state = GameState::running;
  s.ball = {1.0, 0.5, 0.0, 0.0};
  s.ours.resize(2);
  s.ours[1].x_m = -1.0;
  const auto& orders = host.tick(s, 1.0 / 60);
  EXPECT_TRUE(host.errors().empty());
  EXPECT_GT(std::hypot(orders[1].vx_mps, orders[1].vy_mps), 0.0) << "robot 1 runs for the ball";
}

TEST(Plugins, APluginBuiltForVersionOneStillLoadsAndItsFieldsAreReadWhereVersionOnePutThem) {
  auto plugin = load_plugin(V1_PLUGIN);
  ASSERT_TRUE(plugin.ok()) << plugin.error().message;
  StrategyHost host(std::move(plugin).value(), {"blue", 1, 1}, true);
  WorldSnapshot s;
  s.state = GameState::running;
  s.ours.resize(1);
  s.ours[0].vx_team_mps = 0.7;  // team frame: what plug-in ABI version 1 called vx_mps
  const auto& orders = host.tick(s, 1.0 / 60);
  EXPECT_TRUE(host.errors().empty());
  EXPECT_DOUBLE_EQ(orders[0].vx_mps, 0.25);
  EXPECT_DOUBLE_EQ(orders[0].vy_mps, 0.7) << "the robot's team-frame vx, echoed into the command's robot-frame vy";
}

TEST(Plugins, WrongAbiMissingEntryPointAndMissingFileAreClearErrors) {
  auto wrong = make_strategy(WRONG_ABI_PLUGIN);
  ASSERT_FALSE(wrong.ok());
  EXPECT_THAT(wrong.error().message, HasSubstr("built for ABI version 999"));
  EXPECT_THAT(wrong.error().message, HasSubstr("loads versions 1 to 2"));
  auto none = make_strategy(NO_ENTRY_PLUGIN);
  ASSERT_FALSE(none.ok());
  EXPECT_THAT(none.error().message, HasSubstr("has no entry point omniteam_strategy_entry()"));
  auto missing = make_strategy("/nonexistent/libnothing.so");
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.error().message, HasSubstr("cannot be loaded"));
}

}  // namespace
}  // namespace omni::strategy
