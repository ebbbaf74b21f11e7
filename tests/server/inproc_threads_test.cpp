// In-process agents on two threads (MatchRunOptions::inproc_threads): the match is the one
// played on one thread. Short on purpose: ThreadSanitizer runs it (the tsan preset), so
// the helper thread's sharing of the world and the agents' sessions is checked for races.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/harness/inproc_link.hpp"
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

}  // namespace
}  // namespace omni::server
