// Pinned state hashes: fixed seeds played to the end must land on the very same world
// state, bit for bit. These values are golden on purpose — they are not derived from a
// spec, they record what the simulation did when they were pinned. A commit that only
// restructures code must leave every one unchanged; a commit that changes physics or
// control on purpose updates them and says why in its message (issue #11).
//
// To re-pin after an intended change: run `server_tests --gtest_filter='StateHashPin.*'`
// and copy the "actual" values printed by the failures.

#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/cpu.hpp"
#include "core/hex.hpp"
#include "server/config/match_config.hpp"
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

// Each pinned run: its options and the hash it must land on.
struct PinnedMatch {
  MatchRunOptions options;
  const char* state_hash;
};

PinnedMatch six_against_six_with_an_open_motor_and_noisy_late_vision() {
  PinnedMatch pin{{}, "3d25e3a148f4b1c2"};
  MatchRunOptions& options = pin.options;
  options.match.robots_per_team = 6;
  options.match.blue = "basic";
  options.match.yellow = "formation";
  options.match.seed = 7;
  options.match.referee.half_s = 15.0;
  options.match.vision_noise_m = 0.002;
  options.match.vision_noise_rad = 0.01;
  options.match.vision_latency_frames = 2;
  options.faults = {"blue:2:motor1:open@3s", "yellow:1:motor3:weak=0.4@5s"};
  return pin;
}

PinnedMatch three_against_three_on_division_a_with_an_encoder_fault() {
  PinnedMatch pin{{}, "164071634c1ff87d"};
  MatchRunOptions& options = pin.options;
  options.match.robots_per_team = 3;
  options.match.blue = "formation";
  options.match.yellow = "basic";
  options.match.seed = 3;
  options.match.referee.half_s = 5.0;
  options.division_a = true;
  options.control_period = ControlPeriod::from_seconds(0.002).value();
  options.faults = {"yellow:0:motor2:encoder_dead@2s"};
  return pin;
}

// Robots of three and of five wheels (the firmware's paths without redundancy and with a
// two-dimensional kernel: the inertial witness, the two-wheel estimates, the dual
// simplex), a slippery patch where they meet, and a three-wheel robot losing a motor.
PinnedMatch three_wheels_against_five_on_a_slippery_patch() {
  PinnedMatch pin{{}, "792627105fb56b49"};
  Result<LoadedConfig> loaded = parse_match_config(R"(
    robots_per_team: 3
    seed: 11
    physics { floor_patches { min_x_m: -1.5 min_y_m: -1.5 max_x_m: 1.5 max_y_m: 1.5 friction_scale: 0.3 } }
    blue { strategy: "basic" robot { wheel_angles_deg: [30, 150, 270] } }
    yellow { strategy: "basic" robot { wheel_angles_deg: [18, 90, 162, 234, 306] } }
    referee { half_s: 6 }
    faults: "blue:1:motor2:open@2s"
  )",
                                                   "pin");
  EXPECT_TRUE(loaded.ok()) << loaded.error().message;
  if (!loaded.ok()) return pin;
  Result<MatchRunOptions> options = match_run_options(loaded.value());
  EXPECT_TRUE(options.ok()) << options.error().message;
  if (options.ok()) pin.options = options.value();
  return pin;
}

constexpr const char* kSquareHash = "c7f873e2a6d42fbf";

std::string square_scenario_hash() {
  Result<AgentRig> rig = make_agent_rig(match_world(1, false, 11));
  EXPECT_TRUE(rig.ok()) << rig.error().message;
  if (!rig.ok()) return "";
  std::unique_ptr<WaypointScenario> square = WaypointScenario::square(rig.value().world);
  Result<TickLoop> loop = TickLoop::create(rig.value().world, rig.value().link, *square, {});
  EXPECT_TRUE(loop.ok()) << loop.error().message;
  if (!loop.ok()) return "";
  loop.value().run(20.0);
  EXPECT_EQ(square->arrivals().size(), 4u) << "the square has four corners";
  return hex16(rig.value().world.state_hash());
}

TEST(StateHashPin, SixAgainstSixWithAnOpenMotorAndNoisyLateVision) {
  const PinnedMatch pin = six_against_six_with_an_open_motor_and_noisy_late_vision();
  for (const int threads : {1, 2}) {
    const nlohmann::json summary = play(pin.options, threads);
    EXPECT_EQ(summary.value("state_hash", ""), pin.state_hash) << threads << " threads";
    EXPECT_EQ(summary["score"].dump(), R"({"blue":1,"yellow":0})") << threads << " threads";
    EXPECT_EQ(summary.value("inproc_threads", 0), threads);
  }
}

TEST(StateHashPin, ThreeAgainstThreeOnDivisionAWithAnEncoderFault) {
  const PinnedMatch pin = three_against_three_on_division_a_with_an_encoder_fault();
  for (const int threads : {1, 2}) {
    const nlohmann::json summary = play(pin.options, threads);
    EXPECT_EQ(summary.value("state_hash", ""), pin.state_hash) << threads << " threads";
  }
}

TEST(StateHashPin, ThreeWheelsAgainstFiveOnASlipperyPatch) {
  const PinnedMatch pin = three_wheels_against_five_on_a_slippery_patch();
  for (const int threads : {1, 2}) {
    const nlohmann::json summary = play(pin.options, threads);
    EXPECT_EQ(summary.value("state_hash", ""), pin.state_hash) << threads << " threads";
  }
}

TEST(StateHashPin, TheSquareScenarioWithInProcessAgents) { EXPECT_EQ(square_scenario_hash(), kSquareHash); }

// Where the processor has AVX the runs above take the tick's vector forms; a processor
// without it takes the portable forms (line minimum, four-robot traction solve, traction
// limit), which must land on the very same hashes.
TEST(StateHashPin, ThePortableFormsLandOnTheSameHashes) {
  if (!cpu_has_avx()) GTEST_SKIP() << "no AVX here: the runs above already took the portable forms";
  struct PortableOnly {
    PortableOnly() { allow_vector_forms(false); }
    ~PortableOnly() { allow_vector_forms(true); }
  } portable;
  ASSERT_FALSE(cpu_has_avx());
  for (const PinnedMatch& pin :
       {six_against_six_with_an_open_motor_and_noisy_late_vision(), three_against_three_on_division_a_with_an_encoder_fault(),
        three_wheels_against_five_on_a_slippery_patch()}) {
    EXPECT_EQ(play(pin.options, 1).value("state_hash", ""), pin.state_hash);
  }
  EXPECT_EQ(square_scenario_hash(), kSquareHash);
}

}  // namespace
}  // namespace omni::server
