// The referee alone, on a real world: what it decides and which placements it requests.

#include <gtest/gtest.h>

#include "server/match/match.hpp"
#include "server/match/referee.hpp"
#include "server/runtime/agent_link.hpp"

namespace omni::server {
namespace {

class SilentAgents final : public AgentLink {
 public:
  void exchange(std::span<const proto::ControlTick>, std::span<proto::WheelOutput>, std::span<bool>) override {}
};

struct RefereeRig {
  static constexpr int kPerTeam = 2;
  RefereeConfig config = [] {
    RefereeConfig c;
    c.half_s = 3.0;
    c.restart_pause_s = 0.2;
    return c;
  }();
  field::World world = field::World::create(match_world(kPerTeam, false, 1)).value();
  SilentAgents link;
  Requests requests{world, link};
  Referee referee{config, {TeamColor::blue, TeamColor::blue, TeamColor::yellow, TeamColor::yellow}, {0, 1, 0, 1}};

  // One vision tick: the referee looks, then the world runs 1/60 s.
  void vision_tick() {
    requests.clear();
    referee.update(world, requests);
    for (int s = 0; s < 17; ++s) world.step();
  }
  void run_until(double t_s) {
    while (world.time_s() < t_s) vision_tick();
  }
  bool has_event(EventKind kind) {
    for (const MatchEvent& e : referee.take_events()) {
      if (e.kind == kind) return true;
    }
    return false;
  }
};

TEST(Referee, StartsWithAKickOffForBluePlacingEveryRobotInItsOwnHalfAndTheBallOnTheSpot) {
  RefereeRig rig;
  rig.referee.update(rig.world, rig.requests);
  EXPECT_EQ(rig.referee.state(), strategy::GameState::stopped);
  EXPECT_EQ(rig.referee.kicking_team(), TeamColor::blue);
  int robots_placed = 0;
  bool ball_placed = false;
  for (const Placement& p : rig.requests.placements()) {
    if (p.kind == Placement::Kind::ball) {
      ball_placed = true;
      EXPECT_EQ(p.ball.x, 0.0);
      EXPECT_EQ(p.ball.y, 0.0);
    } else {
      ASSERT_EQ(p.kind, Placement::Kind::robot);
      ++robots_placed;
      const bool blue = p.robot < RefereeRig::kPerTeam;
      EXPECT_EQ(p.pose.x_m < 0.0, blue) << "robot " << p.robot << " in its own half";
      // Request and world agree (up to the physics engine's float storage).
      EXPECT_NEAR(rig.world.robot(p.robot).pose_field.x_m, p.pose.x_m, 1e-5);
    }
  }
  EXPECT_TRUE(ball_placed);
  EXPECT_EQ(robots_placed, 2 * RefereeRig::kPerTeam);
  EXPECT_TRUE(rig.has_event(EventKind::kickoff));
  // After the restart pause the kick-off may be taken.
  rig.run_until(rig.config.restart_pause_s + 0.05);
  rig.vision_tick();
  EXPECT_EQ(rig.referee.state(), strategy::GameState::kickoff);
}

TEST(Referee, ABallInTheYellowGoalIsAGoalForBlueAndYellowKicksOff) {
  RefereeRig rig;
  rig.run_until(1.0);
  (void)rig.referee.take_events();
  ASSERT_NE(rig.referee.state(), strategy::GameState::stopped);
  const field::FieldSpec& f = rig.world.field();
  rig.world.place_ball({f.length_m / 2 + 0.05, 0.0});  // inside the +x goal, which yellow defends
  rig.vision_tick();
  EXPECT_EQ(rig.referee.goals(TeamColor::blue), 1);
  EXPECT_EQ(rig.referee.goals(TeamColor::yellow), 0);
  EXPECT_EQ(rig.referee.kicking_team(), TeamColor::yellow);
  EXPECT_EQ(rig.referee.state(), strategy::GameState::stopped);
  ASSERT_EQ(rig.referee.goals_scored().size(), 1u);
  EXPECT_EQ(rig.referee.goals_scored()[0].team, "blue");
}

TEST(Referee, ABallOverTheTouchLineGivesAFreeKickToTheOtherTeamInsideTheField) {
  RefereeRig rig;
  rig.run_until(1.0);
  (void)rig.referee.take_events();
  const field::FieldSpec& f = rig.world.field();
  rig.world.place_ball({1.0, f.width_m / 2 + 0.1});  // nobody touched it: the kicking team (blue) is charged
  rig.requests.clear();
  rig.referee.update(rig.world, rig.requests);
  EXPECT_TRUE(rig.has_event(EventKind::ball_out));
  EXPECT_EQ(rig.referee.kicking_team(), TeamColor::yellow);
  ASSERT_FALSE(rig.requests.placements().empty());
  const Placement& spot = rig.requests.placements().back();
  ASSERT_EQ(spot.kind, Placement::Kind::ball);
  EXPECT_NEAR(spot.ball.y, f.width_m / 2 - 0.2, 1e-9) << "0.2 m inside the touch line";
  EXPECT_NEAR(spot.ball.x, 1.0, 1e-9);
}

TEST(Referee, HalfTimeRestartsWithYellowAndTheFinalWhistleEndsTheMatch) {
  RefereeRig rig;
  rig.run_until(rig.config.half_s + 0.02);
  bool half_time = false;
  for (const MatchEvent& e : rig.referee.take_events()) half_time = half_time || e.kind == EventKind::half_time;
  EXPECT_TRUE(half_time);
  EXPECT_EQ(rig.referee.kicking_team(), TeamColor::yellow);
  EXPECT_FALSE(rig.referee.finished());
  rig.run_until(2 * rig.config.half_s + 0.02);
  EXPECT_TRUE(rig.referee.finished());
  EXPECT_TRUE(rig.has_event(EventKind::final_whistle));
}

}  // namespace
}  // namespace omni::server
