// In-process agents on two threads (MatchRunOptions::inproc_threads): the match is the one
// played on one thread. Short on purpose: ThreadSanitizer runs it (the tsan preset), so
// the helper thread's sharing of the world and the agents' sessions is checked for races.

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/harness/inproc_link.hpp"
#include "server/harness/rig.hpp"
#include "server/run/match_runner.hpp"

namespace omni::server {
namespace {

Result<nlohmann::json> play(int threads) {
  MatchRunOptions options;
  options.inproc_agents = true;
  options.inproc_threads = threads;
  options.clock.clock = Clock::lockstep;
  options.progress_interval_s = 0;
  options.match.robots_per_team = 3;
  options.match.seed = 11;
  options.match.referee.half_s = 1.5;
  options.faults = {"yellow:2:motor4:open@1s"};
  return run_match(options, MatchRunHooks::in_process(inproc_agents()));
}

TEST(InprocThreads, AMatchOnTwoThreadsEndsInTheStateItReachesOnOne) {
  const Result<nlohmann::json> one = play(1);
  const Result<nlohmann::json> two = play(2);
  ASSERT_TRUE(one.ok()) << one.error().message;
  ASSERT_TRUE(two.ok()) << two.error().message;
  EXPECT_EQ(two.value()["state_hash"], one.value()["state_hash"]);
  EXPECT_EQ(two.value()["robots"], one.value()["robots"]);
  EXPECT_EQ(two.value()["inproc_threads"], 2);
  EXPECT_EQ(one.value()["inproc_threads"], 1);
}

TEST(InprocThreads, AThreadCountOtherThanOneOrTwoIsRefusedBeforeTheMatchStarts) {
  for (const int threads : {0, 3, -1}) {
    const Result<nlohmann::json> summary = play(threads);
    ASSERT_FALSE(summary.ok()) << threads;
    EXPECT_THAT(summary.error().message, ::testing::HasSubstr("inproc_threads " + std::to_string(threads) + " is not 1 or 2"));
  }
}

// The trials' clock of the test below: it moves when the test says how long a piece took.
std::chrono::steady_clock::time_point g_now{};
std::chrono::steady_clock::time_point test_clock() { return g_now; }

// A held match (the live view's pause) keeps its in-process link alive between ticks
// (AgentLink::keep_alive); the link tells its helper thread, whose trials then do not take
// the hold for work (HelperThread::note_pause). Here sharing is slow and a 10 s hold falls
// in the trial's stretch done alone: told, the trial still finds sharing slower and the
// pieces after it are done alone (HelperThread's own test: untold, they would be shared).
TEST(InprocThreads, AHeldLinkTellsItsHelperSoTheHoldIsNotTimedAsWork) {
  using namespace std::chrono_literals;
  HelperThread::Options options;
  options.trial = 1us;  // phases of 16 pieces
  options.trial_every = 1;
  options.clock = &test_clock;
  HelperThread helper(options);
  field::WorldSpec spec;
  spec.robots.push_back({field::RobotSpec{}, {-1.0, -0.5, 0.3}, true});
  Result<InprocLink> link = inproc_agents_for(spec, ControlPeriod::one_millisecond(), {}, &helper);
  ASSERT_TRUE(link.ok()) << link.error().message;
  const std::thread::id here = std::this_thread::get_id();
  HelperThread::Split split;
  std::vector<bool> on_helper;
  for (int piece = 0; piece < 105; ++piece) {
    std::atomic<bool> helped{false};
    helper.share(2, split, [&](std::size_t, std::size_t) {
      if (std::this_thread::get_id() != here) helped = true;
    });
    on_helper.push_back(helped);
    g_now += helped ? 5ms : 2ms;
    if (piece == 40) {  // alone: the trial's pieces 32 … 47
      ASSERT_FALSE(helped);
      g_now += 10s;
      link.value().keep_alive();
    }
  }
  int shared_after_trial = 0;  // the hold restarted the alone stretch at 41: the chosen way from 89
  for (int p = 89; p < 105; ++p) shared_after_trial += on_helper[static_cast<std::size_t>(p)] ? 1 : 0;
  EXPECT_EQ(shared_after_trial, 0);
}

}  // namespace
}  // namespace omni::server
