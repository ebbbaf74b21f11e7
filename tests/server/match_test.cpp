// A Match as the tick loop's command source, without agents: what it refuses to build, and
// what it commands while play is stopped.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/match/match.hpp"
#include "server/runtime/agent_link.hpp"

namespace omni::server {
namespace {

using ::testing::HasSubstr;

class NoAgents final : public AgentLink {
 public:
  void exchange(std::span<const proto::ControlTick>, std::span<proto::WheelOutput>, std::span<bool>) override {}
};

TEST(Match, RefusesAWorldOfTheWrongSizeAndUnknownStrategiesByName) {
  const field::World world = field::World::create(match_world(2, false, 1)).value();
  MatchConfig config;
  config.robots_per_team = 3;
  const Result<std::unique_ptr<Match>> wrong_size = Match::create(config, world);
  ASSERT_FALSE(wrong_size.ok());
  EXPECT_THAT(wrong_size.error().message, HasSubstr("4 robots, not 2 × 3"));
  config.robots_per_team = 2;
  config.yellow = "no_such_strategy";
  const Result<std::unique_ptr<Match>> unknown = Match::create(config, world);
  ASSERT_FALSE(unknown.ok());
  EXPECT_THAT(unknown.error().message, HasSubstr("--yellow"));
  EXPECT_THAT(unknown.error().message, HasSubstr("no_such_strategy"));
}

TEST(Match, CommandsNothingWhilePlayIsStoppedAndReportsItsEventsThroughTheRequests) {
  field::World world = field::World::create(match_world(2, false, 1)).value();
  MatchConfig config;
  config.robots_per_team = 2;
  config.blue = "basic";
  config.yellow = "basic";
  std::unique_ptr<Match> match = Match::create(config, world).value();
  EXPECT_EQ(match->team_of(1), TeamColor::blue);
  EXPECT_EQ(match->team_of(2), TeamColor::yellow);
  EXPECT_EQ(match->number_of(3), 1);
  NoAgents link;
  Requests requests(world, link);
  std::vector<proto::WheelOutput> outputs(4);
  std::vector<double> answered(4, 0.0);
  std::vector<std::uint64_t> missed(4, 0);
  std::vector<HighLevelCommand> commands(4, HighLevelCommand{1.0, 1.0, 1.0, 1.0, true});
  const ScenarioContext context{outputs, answered, missed, {}, 1.0 / 60};
  match->command(world, context, requests, commands);
  EXPECT_EQ(match->referee().state(), strategy::GameState::stopped) << "the kick-off pause";
  for (const HighLevelCommand& c : commands) {
    EXPECT_EQ(c.vx_mps, 0.0);
    EXPECT_EQ(c.vy_mps, 0.0);
    EXPECT_EQ(c.omega_radps, 0.0);
    EXPECT_EQ(c.kick_speed_mps, 0.0);
  }
  ASSERT_FALSE(requests.events().empty());
  EXPECT_EQ(requests.events()[0].kind, EventKind::kickoff);
  EXPECT_EQ(match->events().size(), requests.events().size()) << "the match keeps the same events";
  EXPECT_FALSE(requests.placements().empty()) << "the kick-off placements";
}

}  // namespace
}  // namespace omni::server
