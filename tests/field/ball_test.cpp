// The ball: two-phase deceleration, bounces, no tunnelling; the kicker and dribbler.

#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "field/world.hpp"
#include "tests/field/field_test_support.hpp"

namespace omni::field {
namespace {

using testing::make_world;
using testing::norm;

// Runs until the ball stops (or 30 s) and returns the distance it travelled.
double roll_out(World& world, Vec2 start) {
  for (int step = 0; step < 30000 && norm(world.ball().velocity_field) > 0.0; ++step) world.step();
  return norm({world.ball().position_field.x - start.x, world.ball().position_field.y - start.y});
}

TEST(Ball, RollingBallStopsWhereItsDecelerationPredicts) {
  // Rolling at v₀ under constant deceleration a_r: distance v₀² / (2 a_r). Division A gives
  // the 11 m this needs at the default 0.4 m/s².
  WorldSpec spec;
  spec.field = FieldSpec::division_a();
  const Vec2 start{-5.9, 2.5};
  spec.ball_position_field = start;
  World world = make_world(spec);
  world.place_ball(start, {3.0, 0.0}, /*rolling=*/true);
  const double predicted = 9.0 / (2 * spec.ball.rolling_deceleration_mps2);
  EXPECT_NEAR(roll_out(world, start), predicted, 0.05 * predicted);
}

TEST(Ball, KickedBallSlidesThenRollsFromFiveSeventhsOfItsSpeed) {
  // Sliding: friction μ m g slows the ball (a_s) and spins it up 5/2 times faster, so the
  // slip vanishes at v₁ = 5/7 v₀. Distance (v₀² − v₁²)/(2 a_s) + v₁²/(2 a_r).
  WorldSpec spec;
  const Vec2 start{-4.3, 1.5};
  spec.ball_position_field = start;
  World world = make_world(spec);
  const double v0 = 3.0;
  world.place_ball(start, {v0, 0.0}, /*rolling=*/false);
  EXPECT_FALSE(world.ball().rolling);
  // Step until rolling starts; its speed then is 5/7 v₀.
  int steps = 0;
  while (!world.ball().rolling && steps < 5000) {
    world.step();
    ++steps;
  }
  const double v1 = 5.0 / 7.0 * v0;
  EXPECT_NEAR(norm(world.ball().velocity_field), v1, 0.01);
  const double predicted =
      (v0 * v0 - v1 * v1) / (2 * spec.ball.sliding_deceleration_mps2) + v1 * v1 / (2 * spec.ball.rolling_deceleration_mps2);
  EXPECT_NEAR(roll_out(world, start), predicted, 0.05 * predicted);
}

TEST(Ball, BouncesOffTheWallWithTheConfiguredRestitution) {
  for (const double restitution : {0.6, 0.3}) {
    WorldSpec spec;
    spec.ball.wall_restitution = restitution;
    spec.ball.rolling_deceleration_mps2 = 0.0;  // isolate the bounce
    spec.ball_position_field = {0.0, 2.5};
    World world = make_world(spec);
    world.place_ball({0.0, 2.5}, {0.0, 2.0}, true);
    double before = 0.0;
    double after = 0.0;
    for (int step = 0; step < 2000; ++step) {
      const double vy = world.ball().velocity_field.y;
      world.step();
      if (vy > 0 && world.ball().velocity_field.y < 0) {
        before = vy;
        // Bounce happened this step; the ball slides briefly (its spin kept going), so read
        // the rebound right away.
        after = -world.ball().velocity_field.y;
        break;
      }
    }
    ASSERT_GT(before, 1.9) << "no bounce";
    EXPECT_NEAR(after / before, restitution, 0.03) << "restitution " << restitution;
  }
}

TEST(Ball, SlowBouncesStillBounce) {
  WorldSpec spec;
  spec.ball.rolling_deceleration_mps2 = 0.0;
  World world = make_world(spec);
  world.place_ball({0.0, 3.2}, {0.0, 0.2}, true);
  bool bounced = false;
  for (int step = 0; step < 2000 && !bounced; ++step) {
    world.step();
    bounced = world.ball().velocity_field.y < -0.05;
  }
  EXPECT_TRUE(bounced) << "Box2D's default 1 m/s restitution threshold would have stuck the ball to the wall";
}

class FastBall : public ::testing::TestWithParam<double> {};

TEST_P(FastBall, NeverPassesThroughARobotOrAWall) {
  // 6.5 m/s is 6.5 mm per 1 ms step against a 43 mm ball, a 180 mm robot and 50 mm walls
  // (discrete contacts suffice); at 10 ms steps it is 65 mm and continuous collision must
  // take over. Many angles and offsets.
  for (int trial = 0; trial < 24; ++trial) {
    const double angle = 2 * std::numbers::pi * trial / 24.0;
    const double offset = 0.08 * std::sin(3.0 * trial);
    WorldSpec spec = testing::single_robot(RobotSpec{}, {0.0, 0.0, angle});
    spec.step_s = GetParam();
    World world = make_world(spec);
    const Vec2 direction{std::cos(angle + 0.3), std::sin(angle + 0.3)};
    const Vec2 normal{-direction.y, direction.x};
    const Vec2 start{-0.6 * direction.x + offset * normal.x, -0.6 * direction.y + offset * normal.y};
    world.place_ball(start, {6.5 * direction.x, 6.5 * direction.y}, false);
    for (int step = 0; step < static_cast<int>(1.5 / GetParam()); ++step) {
      world.step();
      const BallState ball = world.ball();
      const Pose robot = world.robot(0).pose_field;
      const double distance = norm({ball.position_field.x - robot.x_m, ball.position_field.y - robot.y_m});
      ASSERT_GT(distance, 0.09 - 0.02) << "ball inside the robot, trial " << trial << " step " << step;
      const FieldSpec& f = world.field();
      ASSERT_LT(std::abs(ball.position_field.x), f.length_m / 2 + f.boundary_width_m) << "trial " << trial;
      ASSERT_LT(std::abs(ball.position_field.y), f.width_m / 2 + f.boundary_width_m) << "trial " << trial;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(StepSizes, FastBall, ::testing::Values(0.001, 0.01),
                         [](const ::testing::TestParamInfo<double>& param_info) {
                           return std::to_string(static_cast<int>(param_info.param * 1000)) + "ms";
                         });

TEST(Ball, GoalIsDetectedBetweenThePostsAndTheBackWallHoldsTheBall) {
  WorldSpec spec;
  World world = make_world(spec);
  world.place_ball({3.5, 0.1}, {4.0, 0.0}, false);
  int scored = 0;
  for (int step = 0; step < 3000; ++step) {
    world.step();
    scored = scored != 0 ? scored : world.field().goal_scored(world.ball().position_field, spec.ball.radius_m);
    ASSERT_LT(world.ball().position_field.x, spec.field.length_m / 2 + spec.field.goal_depth_m);
  }
  EXPECT_EQ(scored, +1);
  // Wide of the post: no goal.
  EXPECT_EQ(world.field().goal_scored({4.6, 0.7}, spec.ball.radius_m), 0);
}

// Robot at the origin facing +x; the ball resting against its front.
World robot_with_ball_at_front(RobotSpec robot = {}) {
  WorldSpec spec = testing::single_robot(robot, {0.0, 0.0, 0.0});
  spec.ball_position_field = {robot.front_distance_m + spec.ball.radius_m, 0.0};
  return make_world(spec);
}

TEST(Kicker, KickGivesTheCommandedSpeedCappedAtTheLimit) {
  for (const auto& [commanded, expected] : {std::pair{4.0, 4.0}, std::pair{2.0, 2.0}, std::pair{10.0, 6.5}}) {
    World world = robot_with_ball_at_front();
    world.step();
    ASSERT_TRUE(world.robot(0).ball_in_dribbler);
    RobotCommand command;
    command.kick_speed_mps = commanded;
    ASSERT_TRUE(world.set_command(0, command).ok());
    world.step();
    ASSERT_EQ(world.events().size(), 1u);
    EXPECT_EQ(world.events()[0].kind, FieldEvent::Kind::kick);
    EXPECT_NEAR(world.ball().velocity_field.x, expected, 0.01 * expected);
    EXPECT_NEAR(world.ball().velocity_field.y, 0.0, 0.01);
  }
}

TEST(Kicker, AKickPushesTheRobotBackWithTheBallsMomentum) {
  const RobotSpec robot;
  World world = robot_with_ball_at_front(robot);
  world.step();
  ASSERT_TRUE(world.robot(0).ball_in_dribbler);
  RobotCommand command;
  command.kick_speed_mps = 5.0;
  ASSERT_TRUE(world.set_command(0, command).ok());
  world.step();
  ASSERT_EQ(world.events().size(), 1u);
  // Right after the kick: the robot carries the opposite of the ball's momentum.
  const double ball_momentum = world.ball_spec().mass_kg * world.ball().velocity_field.x;
  const double robot_momentum = robot.layout.mass_kg * world.robot(0).velocity_field.x;
  EXPECT_GT(ball_momentum, 0.2);
  EXPECT_NEAR(robot_momentum, -ball_momentum, 0.1 * ball_momentum);
  EXPECT_NEAR(world.robot(0).omega_radps, 0.0, 0.05) << "a kick along the robot's axis does not turn it";
}

TEST(Kicker, KickWithoutBallContactDoesNothing) {
  WorldSpec spec = testing::single_robot(RobotSpec{}, {0.0, 0.0, 0.0});
  spec.ball_position_field = {0.3, 0.0};  // 20 cm in front: not touching
  World world = make_world(spec);
  RobotCommand command;
  command.kick_speed_mps = 5.0;
  ASSERT_TRUE(world.set_command(0, command).ok());
  for (int step = 0; step < 100; ++step) {
    world.step();
    for (const FieldEvent& e : world.events()) EXPECT_NE(e.kind, FieldEvent::Kind::kick) << "at step " << step;
  }
  EXPECT_LT(norm(world.ball().velocity_field), 1e-6);
  // Ball behind the robot, touching its back: no kick either.
  world.place_ball({-0.09 - 0.0215, 0.0});
  for (int step = 0; step < 10; ++step) world.step();
  EXPECT_LT(norm(world.ball().velocity_field), 0.05);
}

TEST(Dribbler, HoldsTheBallDrivingForwardAndLosesItInAFastSpin) {
  const RobotSpec robot;
  World world = robot_with_ball_at_front(robot);
  const testing::WheelSpeedDriver driver(robot);
  // Drive forward at 1 m/s (R's +y) for 2 s with the dribbler on.
  for (int step = 0; step < 2000; ++step) {
    RobotCommand command = driver.command(world.robot(0), 0.0, std::min(1.0, step * 0.002), 0.0, 2.0, 3.0);
    command.dribbler_on = true;
    ASSERT_TRUE(world.set_command(0, command).ok());
    world.step();
    ASSERT_TRUE(world.robot(0).ball_in_dribbler) << "lost the ball at step " << step;
  }
  EXPECT_NEAR(norm(world.robot(0).velocity_field), 1.0, 0.1);

  // Stop, then spin hard in place: the dribbler's limited force cannot hold the ball.
  World spinning = robot_with_ball_at_front(robot);
  bool lost = false;
  for (int step = 0; step < 2000 && !lost; ++step) {
    RobotCommand command = driver.command(spinning.robot(0), 0.0, 0.0, std::min(15.0, step * 0.05), 2.0, 6.0);
    command.dribbler_on = true;
    ASSERT_TRUE(spinning.set_command(0, command).ok());
    spinning.step();
    lost = !spinning.robot(0).ball_in_dribbler;
  }
  EXPECT_TRUE(lost);
  EXPECT_GT(std::abs(spinning.robot(0).omega_radps), 3.0);
}

// Issue #13: the dribbler's limits measured in the world. A rolling ball acts as 7/5 of
// its mass (its spin must change with its speed), so the dribbler's largest force F holds
// it in a spin up to √(F / (7/5 m d)), d the ball centre's distance from the robot's centre.
TEST(Dribbler, LosesTheBallInTheSpinItsForceAndTheRollingBallsEffectiveMassPredict) {
  const RobotSpec robot;
  const BallSpec ball;
  const double d = robot.front_distance_m + ball.radius_m;
  const double spin_limit = std::sqrt(robot.dribbler_max_force_n / (7.0 / 5.0 * ball.mass_kg * d));
  const testing::WheelSpeedDriver driver(robot);
  // Spin up slowly (0.5 rad/s per second: the ball's tangential acceleration is nothing).
  World spinning = robot_with_ball_at_front(robot);
  double lost_at_radps = 0.0;
  for (int step = 0; step < 30000 && lost_at_radps == 0.0; ++step) {
    RobotCommand command = driver.command(spinning.robot(0), 0.0, 0.0, step * 0.0005, 2.0, 6.0);
    command.dribbler_on = true;
    ASSERT_TRUE(spinning.set_command(0, command).ok());
    spinning.step();
    if (!spinning.robot(0).ball_in_dribbler) lost_at_radps = std::abs(spinning.robot(0).omega_radps);
  }
  std::printf("spin: lost at %.2f rad/s (F, 7/5 m and d say %.2f)\n", lost_at_radps, spin_limit);
  EXPECT_NEAR(lost_at_radps, spin_limit, 0.1 * spin_limit);
}

// Braking, the ball ahead of the robot: F / (7/5 m) = 5.4 m/s² would be the limit if the
// dribbler alone held the ball back, but the world keeps it through the hardest braking the
// robot can do (measured here, not analysed: the floor's friction on the ball the dribbler
// spins back takes part).
TEST(Dribbler, HoldsTheBallThroughTheHardestBrakingTheRobotCanDo) {
  const RobotSpec robot;
  const testing::WheelSpeedDriver driver(robot);
  World world = robot_with_ball_at_front(robot);
  for (int step = 0; step < 2500; ++step) {
    RobotCommand command = driver.command(world.robot(0), 0.0, std::min(1.5, step * 0.001), 0.0, 2.0, 6.0);
    command.dribbler_on = true;
    ASSERT_TRUE(world.set_command(0, command).ok());
    world.step();
    ASSERT_TRUE(world.robot(0).ball_in_dribbler) << "lost while driving, step " << step;
  }
  double t90 = -1.0, t30 = -1.0;
  for (int braking = 0; braking < 2000; ++braking) {
    const double target = std::max(0.0, 1.5 - 9.0 * braking * 0.001);  // a 9 m/s² ramp: more than the grip gives
    RobotCommand command = driver.command(world.robot(0), 0.0, target, 0.0, 20.0, 12.0);
    command.dribbler_on = true;
    ASSERT_TRUE(world.set_command(0, command).ok());
    world.step();
    const double speed = norm(world.robot(0).velocity_field);
    if (t90 < 0 && speed < 0.9 * 1.5) t90 = world.time_s();
    if (t30 < 0 && speed < 0.3 * 1.5) t30 = world.time_s();
    ASSERT_TRUE(world.robot(0).ball_in_dribbler) << "lost while braking, step " << braking;
  }
  ASSERT_GT(t30, t90);
  const double deceleration = 0.6 * 1.5 / (t30 - t90);
  std::printf("braking at %.2f m/s² with the ball held\n", deceleration);
  EXPECT_GT(deceleration, robot.dribbler_max_force_n / (7.0 / 5.0 * BallSpec{}.mass_kg)) << "harder than F / (7/5 m)";
}

TEST(Dribbler, WithoutTheDribblerTheBallRollsAwayOnATurn) {
  const RobotSpec robot;
  World world = robot_with_ball_at_front(robot);
  const testing::WheelSpeedDriver driver(robot);
  bool lost = false;
  for (int step = 0; step < 1500 && !lost; ++step) {
    ASSERT_TRUE(world.set_command(0, driver.command(world.robot(0), 0.0, 0.0, std::min(4.0, step * 0.02), 2.0, 6.0)).ok());
    world.step();
    lost = !world.robot(0).ball_in_dribbler;
  }
  EXPECT_TRUE(lost);
}

}  // namespace
}  // namespace omni::field
