// The tick loop as a pipeline, with a scripted link (a stand-in for the agents; the real
// links are tested end to end in tests/integration and tests/replay): each answer's fate
// is decided once, requests are applied and listed, observers see the record at the
// vision point and after every step, and an observer can end the run.

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "server/match/match.hpp"
#include "server/run/clock_report.hpp"
#include "server/runtime/clock_driver.hpp"
#include "server/runtime/tick_loop.hpp"

namespace omni::server {
namespace {

constexpr int kRobots = 4;

// Robot 0 answers this tick with 1 V per wheel; robot 1 answers with a voltage that is not
// finite; robot 2 never answers; robot 3 answers, but to the tick before (as a realtime
// agent a tick behind does). refuse_upstream marks robot 0's answers refused by the link.
class ScriptedLink final : public AgentLink {
 public:
  void exchange(std::span<const proto::ControlTick> ticks, std::span<proto::WheelOutput> outputs,
                std::span<bool> received) override {
    const std::uint64_t tick = ticks[0].tick();
    for (int r = 0; r < kRobots; ++r) {
      const auto i = static_cast<std::size_t>(r);
      if (r == 2 || (r == 0 && tick >= robot0_silent_from)) continue;
      proto::WheelOutput& out = outputs[i];
      out.clear_voltage_v();
      for (int w = 0; w < ticks[i].encoder_counts_size(); ++w) {
        out.add_voltage_v(r == 1 && w == 1 ? std::numeric_limits<double>::quiet_NaN() : 1.0);
      }
      out.set_tick(r == 3 && tick > 0 ? tick - 1 : tick);
      received[i] = true;
    }
    ++exchanges;
    if (exchange_takes.count() > 0) std::this_thread::sleep_for(exchange_takes);
  }
  std::span<const bool> refused_upstream() const override {
    return refuse_upstream ? std::span<const bool>(refused_, kRobots) : std::span<const bool>();
  }
  void release(int robot) override { released.push_back(robot); }
  void idle_until(std::chrono::steady_clock::time_point deadline) override {
    ++idles;
    std::this_thread::sleep_until(deadline);
  }
  void keep_alive() override { ++keep_alives; }
  int keep_alives = 0;

  bool refuse_upstream = false;
  std::uint64_t robot0_silent_from = std::numeric_limits<std::uint64_t>::max();
  int exchanges = 0;
  int idles = 0;
  std::chrono::microseconds exchange_takes{0};  // each exchange sleeps this long (a slow machine)
  std::vector<int> released;

 private:
  bool refused_[kRobots] = {true, false, false, false};
};

// Commands every robot forward; at its first call places the ball and robot 1, and takes
// robot 3 out.
class PlacingScenario final : public Scenario {
 public:
  void command(const field::World& world, const ScenarioContext& context, Requests& requests,
               std::span<HighLevelCommand> commands) override {
    (void)world;
    vision_period_s = context.vision_period_s;
    for (HighLevelCommand& c : commands) c = {0.0, 0.5, 0.0, 0.0, false};
    if (calls++ == 0) {
      requests.place_ball(ball);
      requests.place_robot(1, pose);
      requests.place_robot(7, pose);  // no such robot: listed, not applied
      requests.take_out(3);
    }
  }
  bool finished() const override { return false; }

  int calls = 0;
  double vision_period_s = 0.0;
  field::Vec2 ball{1.0, -0.5};
  field::Pose pose{-2.0, 1.0, 0.5};
};

// Remembers what it was shown.
class Watcher final : public TickObserver {
 public:
  void at_vision(const TickRecord& record, const field::World& world) override {
    vision_ticks.push_back(record.tick);
    if (record.tick == 0) {
      placements.assign(record.placements.begin(), record.placements.end());
      ball_at_vision = world.ball().position_field;
      robot1_at_vision = world.robot(1).pose_field;
    }
  }
  void after_tick(const TickRecord& record, const field::World& world) override {
    after_ticks.push_back(record.tick);
    last_fates.assign(record.fates.begin(), record.fates.end());
    sim_time_after = world.time_s();
    for (const field::FieldEvent& e : record.field_events) {
      if (e.kind == field::FieldEvent::Kind::motor_timeout) motor_timeouts.push_back({record.tick, e.robot});
    }
    if (halt_at >= 0 && record.tick == static_cast<std::uint64_t>(halt_at)) halt = true;
  }
  bool halted() const override { return halt; }

  std::vector<std::uint64_t> vision_ticks;
  std::vector<std::uint64_t> after_ticks;
  std::vector<Placement> placements;
  std::vector<OutputFate> last_fates;
  std::vector<std::pair<std::uint64_t, int>> motor_timeouts;  // (tick, robot)
  field::Vec2 ball_at_vision{};
  field::Pose robot1_at_vision{};
  double sim_time_after = 0.0;
  int halt_at = -1;
  bool halt = false;
};

struct LoopRig {
  field::World world = field::World::create(match_world(kRobots / 2, false, 1)).value();
  ScriptedLink link;
  PlacingScenario scenario;
  Watcher watcher;
};

TEST(TickLoop, DecidesEachAnswersFateOnceAndAppliesOnlyWhatItAccepts) {
  LoopRig rig;
  TickLoop loop = TickLoop::create(rig.world, rig.link, rig.scenario, {}).value();
  loop.observe(rig.watcher);
  loop.tick();
  loop.tick();
  ASSERT_EQ(rig.watcher.last_fates.size(), static_cast<std::size_t>(kRobots));
  EXPECT_EQ(rig.watcher.last_fates[0], OutputFate::answered);
  EXPECT_EQ(rig.watcher.last_fates[1], OutputFate::refused) << "a voltage that is not finite";
  EXPECT_EQ(rig.watcher.last_fates[2], OutputFate::missed);
  EXPECT_EQ(rig.watcher.last_fates[3], OutputFate::late) << "an answer to the tick before";
  EXPECT_NEAR(rig.world.robot(0).wheels[0].voltage_v, 1.0, 0.1) << "the accepted answer drives its motors";
  EXPECT_EQ(rig.world.robot(1).wheels[0].voltage_v, 0.0) << "a refused answer does not, not even its finite part";
  EXPECT_EQ(rig.world.robot(2).wheels[0].voltage_v, 0.0) << "nothing arrived";
  EXPECT_EQ(loop.stats()[0].answered, 2u);
  EXPECT_EQ(loop.stats()[2].missing, 2u);
  EXPECT_EQ(loop.stats()[1].answered, 2u) << "a refused answer still arrived";
}

TEST(TickLoop, ARobotWhoseAgentFallsSilentHasItsMotorsCutByTheWorldAndTheRecordSaysSo) {
  LoopRig rig;
  rig.link.robot0_silent_from = 100;
  TickLoop loop = TickLoop::create(rig.world, rig.link, rig.scenario, {}).value();
  loop.observe(rig.watcher);
  const field::WorldSpec spec = match_world(kRobots / 2, false, 1);
  const auto timeout_ticks = static_cast<std::uint64_t>(std::lround(spec.motor_timeout_s / loop.config().control_period.seconds()));
  for (std::uint64_t t = 0; t < 100 + timeout_ticks - 3; ++t) loop.tick();
  EXPECT_NEAR(rig.world.robot(0).wheels[0].voltage_v, 1.0, 0.1) << "the drivers hold the last voltages until the timeout";
  for (std::uint64_t t = 0; t < 2 * timeout_ticks; ++t) loop.tick();
  EXPECT_EQ(loop.stats()[0].motor_timeouts, 1u);
  ASSERT_FALSE(rig.watcher.motor_timeouts.empty());
  // Robot 2 never answered and so was never commanded: nothing to cut.
  ASSERT_EQ(rig.watcher.motor_timeouts.size(), 1u);
  EXPECT_EQ(rig.watcher.motor_timeouts[0].second, 0);
  // Its last command was applied at tick 99 and drove the step that followed.
  EXPECT_NEAR(static_cast<double>(rig.watcher.motor_timeouts[0].first), 99.0 + static_cast<double>(timeout_ticks), 1.0);
  EXPECT_EQ(rig.world.robot(0).wheels[0].voltage_v, 0.0);
  EXPECT_TRUE(rig.world.robot(0).motors_timed_out);
}

TEST(TickLoop, AnAnswerTheLinkMarksRefusedNeverDrivesTheMotors) {
  LoopRig rig;
  rig.link.refuse_upstream = true;
  TickLoop loop = TickLoop::create(rig.world, rig.link, rig.scenario, {}).value();
  loop.observe(rig.watcher);
  for (int t = 0; t < 20; ++t) loop.tick();
  EXPECT_EQ(rig.watcher.last_fates[0], OutputFate::refused);
  for (int w = 0; w < rig.world.robot(0).wheel_count; ++w) {
    EXPECT_EQ(rig.world.robot(0).wheels[static_cast<std::size_t>(w)].voltage_v, 0.0) << "wheel " << w + 1;
  }
  // (The same answer, not marked, drives them: DecidesEachAnswersFateOnceAndAppliesOnlyWhatItAccepts.)
}

TEST(TickLoop, RequestsAreAppliedAtTheVisionPointAndListedInTheRecord) {
  LoopRig rig;
  TickLoop loop = TickLoop::create(rig.world, rig.link, rig.scenario, {}).value();
  loop.observe(rig.watcher);
  loop.tick();
  const std::vector<Placement>& placements = rig.watcher.placements;
  ASSERT_EQ(placements.size(), 4u);
  EXPECT_EQ(placements[0].kind, Placement::Kind::ball);
  EXPECT_EQ(placements[1].kind, Placement::Kind::robot);
  EXPECT_TRUE(placements[1].applied);
  EXPECT_FALSE(placements[2].applied) << "robot 7 does not exist";
  EXPECT_EQ(placements[3].kind, Placement::Kind::take_out);
  // The observers see the world as the commands saw it: the placements done.
  EXPECT_NEAR(rig.watcher.ball_at_vision.x, rig.scenario.ball.x, 1e-6);
  EXPECT_NEAR(rig.watcher.robot1_at_vision.x_m, rig.scenario.pose.x_m, 1e-6);
  EXPECT_FALSE(rig.world.robot(3).present);
  EXPECT_EQ(rig.link.released, std::vector<int>{3}) << "a take-out releases the agent";
}

TEST(TickLoop, ObserversSeeEveryTickAfterTheStepAndTheVisionTicksAtTheirRate) {
  LoopRig rig;
  TickLoopConfig config;
  config.control_period = ControlPeriod::from_seconds(2 * rig.world.step_s()).value();
  config.vision_period_s = 10 * config.control_period.seconds();
  TickLoop loop = TickLoop::create(rig.world, rig.link, rig.scenario, config).value();
  loop.observe(rig.watcher);
  for (int t = 0; t < 35; ++t) loop.tick();
  EXPECT_EQ(rig.watcher.vision_ticks, (std::vector<std::uint64_t>{0, 10, 20, 30}));
  EXPECT_EQ(rig.watcher.after_ticks.size(), 35u);
  EXPECT_NEAR(rig.watcher.sim_time_after, 35 * config.control_period.seconds(), 1e-9) << "after the step";
  EXPECT_NEAR(rig.scenario.vision_period_s, config.vision_period_s, 1e-12);
  EXPECT_EQ(rig.scenario.calls, 4);
}

TEST(TickLoop, AnObserverThatHaltsEndsTheRunAndBothClocksStop) {
  for (const Clock clock : {Clock::lockstep, Clock::realtime}) {
    LoopRig rig;
    rig.watcher.halt_at = 7;
    TickLoop loop = TickLoop::create(rig.world, rig.link, rig.scenario, {}).value();
    loop.observe(rig.watcher);
    ClockPolicy policy;
    policy.clock = clock;
    (void)run_clock(loop, policy, 10.0, nullptr);
    EXPECT_TRUE(loop.halted()) << to_string(clock);
    EXPECT_TRUE(loop.finished());
    EXPECT_EQ(loop.control_tick(), 8u) << to_string(clock) << ": ticks 0 … 7, then the halt is seen";
  }
}

TEST(ClockDrivers, RunToTheTimeLimitInWholeTicksOrUntilStopped) {
  LoopRig rig;
  TickLoop loop = TickLoop::create(rig.world, rig.link, rig.scenario, {}).value();
  const double limit_s = 0.0505;  // 50.5 periods: the nearest whole number of ticks
  ClockPolicy lockstep;
  (void)run_clock(loop, lockstep, limit_s, nullptr);
  EXPECT_EQ(loop.control_tick(), loop.config().control_period.ticks_in(limit_s));
  EXPECT_EQ(rig.link.idles, 0) << "lockstep runs ticks back to back";
  LoopRig second;
  TickLoop realtime = TickLoop::create(second.world, second.link, second.scenario, {}).value();
  ClockPolicy paced;
  paced.clock = Clock::realtime;
  const ClockRun run = run_clock(realtime, paced, 0.02, nullptr);
  EXPECT_EQ(realtime.control_tick(), 20u);
  EXPECT_EQ(second.link.idles, 20) << "it waits in the link between ticks";
  EXPECT_GE(run.wall_s - run.behind_s, 0.019)
      << "paced by the wall clock: 20 ticks take at least 19 periods beside any catching up";
  LoopRig third;
  TickLoop stopped = TickLoop::create(third.world, third.link, third.scenario, {}).value();
  volatile bool stop = true;
  (void)run_clock(stopped, lockstep, 1.0, &stop);
  EXPECT_EQ(stopped.control_tick(), 0u);
}

TEST(ClockDrivers, APacedRunThatFallsBehindCatchesUpByMovingItsScheduleAndSaysHowFar) {
  // Every exchange takes 8 ms against a 1 ms period (a machine far too loaded for the
  // pace): from the second tick on, each is more than 5 periods late, so the schedule is
  // moved up to "now" every tick, and the time given up is counted.
  LoopRig rig;
  rig.link.exchange_takes = std::chrono::milliseconds(8);
  TickLoop loop = TickLoop::create(rig.world, rig.link, rig.scenario, {}).value();
  ClockPolicy paced;
  paced.clock = Clock::realtime;
  const double period_s = loop.config().control_period.seconds();
  const ClockRun run = run_clock(loop, paced, 10 * period_s, nullptr);
  ASSERT_EQ(loop.control_tick(), 10u);
  EXPECT_EQ(run.catch_ups, 9u) << "every tick after the first, whose deadline the schedule starts from";
  EXPECT_GE(run.behind_s, 9 * (0.008 - period_s)) << "each at least the exchange's 8 ms less the period";
  EXPECT_LE(run.behind_s, run.wall_s);
  EXPECT_GE(run.wall_s - run.behind_s, 0.008 + 9 * period_s - 1e-9)
      << "the first tick and nine periods: the rest was catching up";

  // Keeping up, nothing is given up: a lockstep run flat out never paces.
  LoopRig flat;
  TickLoop flat_loop = TickLoop::create(flat.world, flat.link, flat.scenario, {}).value();
  const ClockRun flat_run = run_clock(flat_loop, ClockPolicy{}, 10 * period_s, nullptr);
  EXPECT_EQ(flat_run.catch_ups, 0u);
  EXPECT_EQ(flat_run.behind_s, 0.0);
}

TEST(ClockReport, TheSummaryGivesTheWaitAndThePaceKeptAndWarnsWhenCatchingUpTookOverOnePercent) {
  ClockRun run;
  run.wall_s = 4.0;
  run.behind_s = 1.0;
  run.catch_ups = 12;
  nlohmann::json summary;
  add_clock_report(summary, run, 6.0);
  EXPECT_DOUBLE_EQ(summary["wall_time_s"].get<double>(), 4.0);
  EXPECT_DOUBLE_EQ(summary["real_time_factor"].get<double>(), 6.0 / 4.0) << "what the user waited";
  EXPECT_DOUBLE_EQ(summary["pace"]["paced_real_time_factor"].get<double>(), 6.0 / 3.0) << "what the schedule kept";
  EXPECT_EQ(summary["pace"]["catch_ups"].get<std::uint64_t>(), 12u);
  EXPECT_DOUBLE_EQ(summary["pace"]["behind_s"].get<double>(), 1.0);
  const std::optional<std::string> warning = clock_warning(run);
  ASSERT_TRUE(warning.has_value());
  EXPECT_NE(warning->find("12 times"), std::string::npos) << *warning;
  EXPECT_NE(warning->find("1.00 s of 4.00 s"), std::string::npos) << *warning;

  run.behind_s = 0.04;  // exactly 1 %: within what a run may give up unsaid
  EXPECT_FALSE(clock_warning(run).has_value());
  run.behind_s = 0.0401;
  EXPECT_TRUE(clock_warning(run).has_value());
  run.behind_s = 0.0;
  run.catch_ups = 0;
  EXPECT_FALSE(clock_warning(run).has_value());
  nlohmann::json stopped;
  add_clock_report(stopped, ClockRun{}, 0.0);
  EXPECT_EQ(stopped["real_time_factor"].get<double>(), 0.0) << "no wall time: no factor, not a division by zero";
}

// The live view's controls as a script: at tick `pause_at` it holds the clock; after
// `polls_held` polls while held it asks for a step of `step` ticks; once that step is
// done and the clock is held again, it lets go.
class ScriptedPace final : public PaceControl {
 public:
  explicit ScriptedPace(const TickLoop& loop) : loop_(loop) {}
  void update(ClockPace& pace) override {
    ++updates;
    if (phase == 0 && loop_.control_tick() == pause_at) {
      pace.paused = true;
      phase = 1;
    } else if (phase == 1 && ++held_polls == polls_held) {
      ticks_at_step = loop_.control_tick();
      pace.step_ticks = step;
      phase = 2;
    } else if (phase == 2 && pace.step_ticks == 0) {
      ticks_after_step = loop_.control_tick();
      pace.paused = false;
      phase = 3;
    }
  }
  std::uint64_t pause_at = 10, step = 5;
  int polls_held = 4, held_polls = 0, phase = 0, updates = 0;
  std::uint64_t ticks_at_step = 0, ticks_after_step = 0;

 private:
  const TickLoop& loop_;
};

TEST(ClockDrivers, APaceControlHoldsTheClockKeepingTheAgentsAliveStepsExactlyAndLetsGo) {
  for (const Clock clock : {Clock::lockstep, Clock::realtime}) {
    LoopRig rig;
    TickLoop loop = TickLoop::create(rig.world, rig.link, rig.scenario, {}).value();
    ScriptedPace control(loop);
    ClockPolicy policy;
    policy.clock = clock;
    ClockPace pace;
    (void)run_clock(loop, policy, 0.03, nullptr, &pace, &control);
    EXPECT_EQ(control.phase, 3) << to_string(clock);
    EXPECT_EQ(control.ticks_at_step, control.pause_at) << to_string(clock) << ": no tick while held";
    EXPECT_EQ(control.ticks_after_step, control.pause_at + control.step) << to_string(clock) << ": a step runs its ticks exactly";
    EXPECT_GE(rig.link.keep_alives, control.polls_held) << to_string(clock) << ": the agents are kept alive while held";
    EXPECT_EQ(loop.control_tick(), 30u) << to_string(clock) << ": let go, the run goes on to its end";
    EXPECT_EQ(rig.link.exchanges, 30);
  }
}

TEST(ClockDrivers, ALockstepRunPacedByTheWallClockWaitsBetweenTicksAndWithoutAControlIsNeverHeld) {
  LoopRig rig;
  TickLoop loop = TickLoop::create(rig.world, rig.link, rig.scenario, {}).value();
  ClockPolicy lockstep;
  ClockPace pace;
  pace.flat_out = false;
  pace.speed = 2.0;
  const ClockRun run = run_clock(loop, lockstep, 0.02, nullptr, &pace);
  EXPECT_EQ(loop.control_tick(), 20u);
  EXPECT_EQ(rig.link.idles, 20) << "paced: it waits in the link between ticks";
  EXPECT_GE(run.wall_s - run.behind_s, 0.0095) << "20 ticks of 1 ms at 2×: at least 10 ms beside any catching up";
  LoopRig second;
  TickLoop unheld = TickLoop::create(second.world, second.link, second.scenario, {}).value();
  ClockPace paused;
  paused.paused = true;  // only a PaceControl can hold a run: without one this is ignored
  (void)run_clock(unheld, lockstep, 0.01, nullptr, &paused);
  EXPECT_EQ(unheld.control_tick(), 10u);
  EXPECT_EQ(second.link.keep_alives, 0);
}

TEST(ClockPolicy, EachWaitingRuleIsCheckedAndTheErrorSaysWhichAndItsLimit) {
  EXPECT_TRUE(ClockPolicy{}.check());
  struct Case {
    void (*spoil)(ClockPolicy&);
    const char* says;
  };
  const Case cases[] = {
      {[](ClockPolicy& p) { p.deadline_s = kAgentSilenceLimitS / 2 + 1e-3; }, "at most"},
      {[](ClockPolicy& p) { p.deadline_s = 0.0; }, "lockstep deadline"},
      {[](ClockPolicy& p) { p.deadline_s = std::numeric_limits<double>::quiet_NaN(); }, "lockstep deadline"},
      {[](ClockPolicy& p) { p.max_consecutive_missed = 0; }, "max_consecutive_missed"},
      {[](ClockPolicy& p) { p.slow_answer_budget_s = -1.0; }, "slow-answer budget"},
      {[](ClockPolicy& p) { p.slow_window_s = std::numeric_limits<double>::infinity(); }, "slow-answer budget"},
      {[](ClockPolicy& p) { p.retransmit_after_s = 0.0; }, "retransmission"},
      {[](ClockPolicy& p) { p.spin_us = -1; }, "spin"},
  };
  for (const Case& c : cases) {
    ClockPolicy policy;
    c.spoil(policy);
    const Status status = policy.check();
    ASSERT_FALSE(status) << c.says;
    EXPECT_NE(status.error().message.find(c.says), std::string::npos) << status.error().message;
  }
  ClockPolicy at_limit;
  at_limit.deadline_s = kAgentSilenceLimitS / 2;
  EXPECT_TRUE(at_limit.check()) << "half the silence limit is allowed";
}

TEST(ClockPolicy, LostAnswerRunsAreOneTickInLockstepAndLongerInRealtime) {
  ClockPolicy policy;
  EXPECT_TRUE(policy.waits_for_answers());
  EXPECT_EQ(policy.lost_run_ticks(), 1);
  policy.clock = Clock::realtime;
  EXPECT_FALSE(policy.waits_for_answers());
  EXPECT_GT(policy.lost_run_ticks(), 1) << "realtime answers may come a tick or two late";
}

TEST(TickLoop, RefusesAPeriodThatIsNotAWholeNumberOfPhysicsSteps) {
  LoopRig rig;
  TickLoopConfig config;
  config.control_period = ControlPeriod::from_seconds(1.5 * rig.world.step_s()).value();
  const Result<TickLoop> loop = TickLoop::create(rig.world, rig.link, rig.scenario, config);
  ASSERT_FALSE(loop.ok());
  EXPECT_NE(loop.error().message.find("whole number of physics steps"), std::string::npos);
  config.control_period = ControlPeriod::one_millisecond();
  config.vision_period_s = 0.0;
  EXPECT_FALSE(TickLoop::create(rig.world, rig.link, rig.scenario, config).ok());
}

}  // namespace
}  // namespace omni::server
