// Pinned state hashes: fixed seeds played to the end must land on the very same world
// state, bit for bit. These values are golden on purpose — they are not derived from a
// spec, they record what the simulation did when they were pinned. A commit that only
// restructures code must leave every one unchanged; a commit that changes physics or
// control on purpose updates them and says why in its message (issue #11).
//
// To re-pin after an intended change: run `server_tests --gtest_filter='StateHashPin.*'`
// and copy the "actual" values printed by the failures.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/hex.hpp"
#include "server/harness/inproc_link.hpp"
#include "server/harness/rig.hpp"
#include "server/run/match_runner.hpp"
#include "server/runtime/robot_description.hpp"
#include "server/runtime/scenario.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::server {
namespace {

// In-process agents on one thread, then on two (InprocLink and World sharing their work
// with a helper thread): each must land on the pinned hash.
nlohmann::json play(MatchRunOptions options, int threads) {
  options.inproc_agents = true;
  options.inproc_threads = threads;
  options.clock.clock = Clock::lockstep;
  options.progress_interval_s = 0;
  Result<nlohmann::json> summary = run_match(options, server::MatchRunHooks::in_process(server::inproc_agents()));
  EXPECT_TRUE(summary.ok()) << (summary.ok() ? "" : summary.error().message);
  return summary.ok() ? summary.value() : nlohmann::json();
}

TEST(StateHashPin, SixAgainstSixWithAnOpenMotorAndNoisyLateVision) {
  MatchRunOptions options;
  options.match.robots_per_team = 6;
  options.match.blue = "basic";
  options.match.yellow = "formation";
  options.match.seed = 7;
  options.match.referee.half_s = 15.0;
  options.match.vision_noise_m = 0.002;
  options.match.vision_noise_rad = 0.01;
  options.match.vision_latency_frames = 2;
  options.faults = {"blue:2:motor1:open@3s", "yellow:1:motor3:weak=0.4@5s"};
  for (const int threads : {1, 2}) {
    const nlohmann::json summary = play(options, threads);
    EXPECT_EQ(summary.value("state_hash", ""), "3d25e3a148f4b1c2") << threads << " threads";
    EXPECT_EQ(summary["score"].dump(), R"({"blue":1,"yellow":0})") << threads << " threads";
    EXPECT_EQ(summary.value("inproc_threads", 0), threads);
  }
}

TEST(StateHashPin, ThreeAgainstThreeOnDivisionAWithAnEncoderFault) {
  MatchRunOptions options;
  options.match.robots_per_team = 3;
  options.match.blue = "formation";
  options.match.yellow = "basic";
  options.match.seed = 3;
  options.match.referee.half_s = 5.0;
  options.division_a = true;
  options.control_period = ControlPeriod::from_seconds(0.002).value();
  options.faults = {"yellow:0:motor2:encoder_dead@2s"};
  for (const int threads : {1, 2}) {
    const nlohmann::json summary = play(options, threads);
    EXPECT_EQ(summary.value("state_hash", ""), "164071634c1ff87d") << threads << " threads";
  }
}

TEST(StateHashPin, TheSquareScenarioWithInProcessAgents) {
  Result<AgentRig> rig = make_agent_rig(match_world(1, false, 11));
  ASSERT_TRUE(rig.ok()) << rig.error().message;
  std::unique_ptr<WaypointScenario> square = WaypointScenario::square(rig.value().world);
  Result<TickLoop> loop = TickLoop::create(rig.value().world, rig.value().link, *square, {});
  ASSERT_TRUE(loop.ok()) << loop.error().message;
  loop.value().run(20.0);
  EXPECT_EQ(square->arrivals().size(), 4u) << "the square has four corners";
  EXPECT_EQ(hex16(rig.value().world.state_hash()), "c7f873e2a6d42fbf");
}

}  // namespace
}  // namespace omni::server
