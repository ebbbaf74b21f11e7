#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/helper_thread.hpp"

namespace omni {
namespace {

using namespace std::chrono_literals;

// Every piece shared: no trials of doing them alone.
HelperThread::Options always_shared(std::chrono::microseconds spin_before_sleep = 500us) {
  HelperThread::Options options;
  options.spin_before_sleep = spin_before_sleep;
  options.trial = 0us;
  return options;
}

TEST(HelperThread, RunsOnePartOnTheHelperAndOneHereAndReturnsWhenBothHaveRun) {
  HelperThread helper;
  const std::thread::id here = std::this_thread::get_id();
  std::vector<int> left(64, 0), right(64, 0);
  for (int round = 1; round <= 2000; ++round) {
    std::thread::id helper_id;
    helper.run(
        [&] {
          helper_id = std::this_thread::get_id();
          for (int& x : left) x += 1;
        },
        [&] {
          for (int& x : right) x += 2;
        });
    ASSERT_NE(helper_id, here) << "round " << round;
    // Both halves are complete (and visible here) when run() returns.
    ASSERT_EQ(left.front(), round);
    ASSERT_EQ(left.back(), round);
    ASSERT_EQ(right.back(), 2 * round);
  }
}

TEST(HelperThread, ShareGivesEveryItemToExactlyOneThreadWhateverTheCount) {
  HelperThread helper(always_shared());
  const std::thread::id here = std::this_thread::get_id();
  for (std::size_t n = 0; n <= 9; ++n) {
    HelperThread::Split split;
    for (int round = 0; round < 50; ++round) {
      std::vector<int> times(n, 0);
      std::size_t helper_begin = 99, helper_end = 99;
      helper.share(n, split, [&](std::size_t begin, std::size_t end) {
        if (std::this_thread::get_id() != here) {
          helper_begin = begin;
          helper_end = end;
        }
        for (std::size_t i = begin; i < end; ++i) ++times[i];
      });
      for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(times[i], 1) << "item " << i << " of " << n << ", round " << round;
      if (n >= 2) {
        // The helper had the first items, and each thread at least one.
        ASSERT_EQ(helper_begin, 0u);
        ASSERT_GE(helper_end, 1u);
        ASSERT_LT(helper_end, n);
      }
    }
  }
}

// Items cost more on one thread than on the other: the cut moves until that thread has
// fewer of them, and stays within the range.
TEST(HelperThread, TheCutMovesItemsAwayFromTheSlowerThread) {
  HelperThread helper(always_shared());
  const std::thread::id here = std::this_thread::get_id();
  constexpr std::size_t n = 10;
  for (const bool helper_is_slow : {true, false}) {
    HelperThread::Split split;
    EXPECT_EQ(split.cut(n), n / 2);
    for (int round = 0; round < 40; ++round) {
      helper.share(n, split, [&](std::size_t begin, std::size_t end) {
        const bool on_helper = std::this_thread::get_id() != here;
        const auto cost = on_helper == helper_is_slow ? 2000us : 200us;
        for (std::size_t i = begin; i < end; ++i) std::this_thread::sleep_for(cost);
      });
    }
    // Ten times the cost: the balance is at 1 item of 10 on the slow thread (a scheduling
    // delay on a busy machine moves the cut by one at a time, within the bounds below).
    if (helper_is_slow) {
      EXPECT_LE(split.cut(n), 3u);
      EXPECT_GE(split.cut(n), 1u);
    } else {
      EXPECT_GE(split.cut(n), 7u);
      EXPECT_LE(split.cut(n), n - 1);
    }
  }
}

// The trials' clock in the test below: it moves only when the test says how long a piece took.
std::chrono::steady_clock::time_point g_trial_now{};
std::chrono::steady_clock::time_point trial_clock() { return g_trial_now; }

// The trials: where a shared piece takes longer than one done alone (the slow hand-over
// of a virtual machine, exaggerated) the pieces are done alone between trials; where it
// takes half as long they stay shared. Either way every item is done once. The pieces'
// durations are told to the trials' clock, so the test does not depend on how this
// machine schedules the two threads meanwhile.
TEST(HelperThread, ShareKeepsToOneThreadWhereSharingDoesNotPayAndSharesWhereItDoes) {
  HelperThread::Options options;
  options.trial = 1us;      // each phase ends at the first look at the clock, after 16 pieces:
  options.trial_every = 1;  // 16 warm-up, 16 shared, 32 alone, 16 shared, 16 the faster way, again
  options.trial_backoff_max = 1;  // every chosen stretch as long (the test below lengthens them)
  options.clock = &trial_clock;
  const std::thread::id here = std::this_thread::get_id();
  constexpr std::size_t n = 2;
  for (const bool sharing_is_slow : {true, false}) {
    HelperThread helper(options);
    HelperThread::Split split;
    std::vector<bool> on_helper;  // per piece: did the helper take part
    for (int piece = 0; piece < 176; ++piece) {
      std::vector<int> times(n, 0);
      std::atomic<bool> helped{false};
      helper.share(n, split, [&](std::size_t begin, std::size_t end) {
        if (std::this_thread::get_id() != here) helped = true;
        for (std::size_t i = begin; i < end; ++i) ++times[i];
      });
      for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(times[i], 1) << "item " << i << ", piece " << piece;
      on_helper.push_back(helped);
      // Alone a piece takes 2 ms; shared 1 ms, or 5 ms where sharing is slow.
      g_trial_now += helped ? (sharing_is_slow ? 5ms : 1ms) : 2ms;
    }
    const auto count = [&](int first, int last) {
      int shared = 0;
      for (int p = first; p <= last; ++p) shared += on_helper[static_cast<std::size_t>(p)] ? 1 : 0;
      return shared;
    };
    EXPECT_EQ(count(0, 31), 32) << "the warm-up and the trial's first stretch: shared";
    EXPECT_EQ(count(32, 63), 0) << "then alone";
    EXPECT_EQ(count(64, 79), 16) << "then shared again";
    EXPECT_EQ(count(80, 95) + count(160, 175), sharing_is_slow ? 0 : 32)
        << (sharing_is_slow ? "sharing slower than alone" : "sharing that halves the work");
    EXPECT_EQ(count(96, 111) + count(144, 159), 32) << "the next trial";
    EXPECT_EQ(helper.shared_pieces() + helper.alone_pieces(), 176u);
    EXPECT_EQ(helper.shared_pieces(), sharing_is_slow ? 80u : 112u);
  }
}

// Trials that keep finding the same keep that way longer each time: the chosen stretch
// doubles, up to trial_backoff_max times its length. Each piece's time is told to the clock
// so that every phase is 16 pieces and a chosen stretch 16 × its backoff: where sharing
// does not pay that shows in the runs of pieces done alone (each trial's 32, and the chosen
// stretch after it), where it pays in the runs shared (a trial's last 16, the chosen
// stretch, the next trial's first 16).
TEST(HelperThread, ATrialThatFindsWhatTheLastFoundKeepsItsWayTwiceAsLong) {
  const std::thread::id here = std::this_thread::get_id();
  for (const bool sharing_is_slow : {true, false}) {
    HelperThread::Options options;
    // Slow: a shared piece 2 ms, one alone 1 ms, phases of 16 ms. Paying: 0.5 ms and 1 ms,
    // phases of 8 ms. The clock is looked at every 16 pieces.
    options.trial = sharing_is_slow ? 16ms : 8ms;
    options.trial_every = 1;
    options.trial_backoff_max = 4;
    options.clock = &trial_clock;
    HelperThread helper(options);
    HelperThread::Split split;
    std::vector<int> runs;  // lengths of the runs of pieces done the same way, from the first
    bool last = true;
    for (int piece = 0; piece < 1000; ++piece) {
      std::atomic<bool> helped{false};
      helper.share(2, split, [&](std::size_t, std::size_t) {
        if (std::this_thread::get_id() != here) helped = true;
      });
      if (runs.empty() || helped != last) runs.push_back(0);
      ++runs.back();
      last = helped;
      g_trial_now += helped ? (sharing_is_slow ? 2000us : 500us) : 1000us;
    }
    // Runs alternate, shared first (the warm-up and the first trial's first stretch: 32).
    ASSERT_GE(runs.size(), 10u);
    EXPECT_EQ(runs[0], 32);
    if (sharing_is_slow) {
      // Then alone 32 (the trial), shared 16, alone: the chosen stretch, shared 16 (the
      // next trial's first), alone 32, shared 16, the chosen stretch…
      EXPECT_EQ(runs[1], 32) << "the first trial's stretch alone";
      EXPECT_EQ(runs[3], 16) << "the first verdict: kept for one stretch";
      EXPECT_EQ(runs[5], 32) << "the second trial's stretch alone";
      EXPECT_EQ(runs[7], 32) << "the same verdict again: kept twice as long";
      EXPECT_EQ(runs[11], 64) << "and again: four times";
      EXPECT_EQ(runs[15], 64) << "no longer than trial_backoff_max";
      for (std::size_t r = 2; r < runs.size() - 1; r += 2) EXPECT_EQ(runs[r], 16) << "run " << r;
    } else {
      // Then alone 32 (each trial's stretch alone), and between them shared: a trial's
      // last 16, the chosen stretch, the next trial's first 16.
      EXPECT_EQ(runs[2], 16 + 16 + 16) << "the first verdict: kept for one stretch";
      EXPECT_EQ(runs[4], 16 + 32 + 16) << "the same verdict: twice as long";
      EXPECT_EQ(runs[6], 16 + 64 + 16) << "four times";
      EXPECT_EQ(runs[8], 16 + 64 + 16) << "no longer than trial_backoff_max";
      for (std::size_t r = 1; r < runs.size() - 1; r += 2) EXPECT_EQ(runs[r], 32) << "run " << r;
    }
  }
}

// A hold in the middle of a trial (the live view's pause: ten seconds between two pieces of
// the stretch done alone) is not timed as work once the owner says so (note_pause): where
// sharing is slow the pieces are still done alone after the trial. Untold, the trial takes
// the hold for the alone pieces' time and shares.
TEST(HelperThread, AHoldDuringATrialIsNotTakenForTheTimeOfItsPieces) {
  HelperThread::Options options;
  options.trial = 1us;  // phases of 16 pieces, as in the test above
  options.trial_every = 1;
  options.clock = &trial_clock;
  const std::thread::id here = std::this_thread::get_id();
  for (const bool told : {true, false}) {
    HelperThread helper(options);
    HelperThread::Split split;
    std::vector<bool> on_helper;
    for (int piece = 0; piece < 120; ++piece) {
      std::atomic<bool> helped{false};
      helper.share(2, split, [&](std::size_t, std::size_t) {
        if (std::this_thread::get_id() != here) helped = true;
      });
      on_helper.push_back(helped);
      g_trial_now += helped ? 5ms : 2ms;  // sharing is slow
      if (piece == 40) {                  // the trial's first alone stretch is pieces 32 … 47
        ASSERT_FALSE(helped);
        g_trial_now += 10s;
        if (told) helper.note_pause();
      }
    }
    // Told: the alone stretch starts again at piece 41 (16 pieces, then 16 more alone, 16
    // shared), so the chosen way runs from piece 89; untold, from piece 80.
    const int chosen = told ? 89 : 80;
    int shared = 0;
    for (int p = chosen; p < chosen + 16; ++p) shared += on_helper[static_cast<std::size_t>(p)] ? 1 : 0;
    EXPECT_EQ(shared, told ? 0 : 16) << (told ? "the hold told: sharing is found slower, as it is"
                                              : "untold, the hold made the alone pieces look slow");
    int alone_in_trial = 0;
    for (int p = 32; p < chosen; ++p) alone_in_trial += on_helper[static_cast<std::size_t>(p)] ? 0 : 1;
    EXPECT_EQ(alone_in_trial, told ? 9 + 32 : 32) << "the alone pieces before the hold are dropped, not the stretch";
  }
}

TEST(HelperThread, AnExceptionFromEitherPartIsRethrownAfterBothHaveRun) {
  HelperThread helper;
  bool other_ran = false;
  try {
    helper.run([] { throw std::runtime_error("from the helper"); }, [&] { other_ran = true; });
    ADD_FAILURE() << "nothing was thrown";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "from the helper");
  }
  EXPECT_TRUE(other_ran);
  other_ran = false;
  try {
    helper.run([&] { other_ran = true; }, [] { throw std::runtime_error("from here"); });
    ADD_FAILURE() << "nothing was thrown";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "from here");
  }
  EXPECT_TRUE(other_ran);
  // The helper serves on.
  int ran = 0;
  helper.run([&] { ++ran; }, [] {});
  EXPECT_EQ(ran, 1);
}

TEST(HelperThread, AHelperThatFellAsleepIsWokenForTheNextPiece) {
  HelperThread helper(always_shared(50us));
  int done = 0;
  for (int round = 0; round < 20; ++round) {
    std::this_thread::sleep_for(2ms);  // far longer than it spins: it sleeps
    helper.run([&] { ++done; }, [] {});
  }
  EXPECT_EQ(done, 20);
  EXPECT_GE(helper.wake_ups(), 10u) << "it slept between most of the pieces";
}

TEST(HelperThread, StopsWhileAsleepAndWhileSpinning) {
  {
    HelperThread asleep(always_shared(1us));
    std::this_thread::sleep_for(5ms);
  }
  {
    HelperThread spinning(always_shared(10s));
    int ran = 0;
    spinning.run([&] { ++ran; }, [] {});
    EXPECT_EQ(ran, 1);
  }
}

}  // namespace
}  // namespace omni
