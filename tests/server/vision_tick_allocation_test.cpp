// STYLE.md §12 for the server: after start-up, a match's tick allocates nothing — the
// control ticks (sense, exchange with the in-process agents, actuate, step) and the vision
// tick's command phase (referee, monitor, vision capture, both teams' snapshots, both
// strategies, adaptation), and with a log the recording (the control block, the frame's
// capture and encoding, the hand-over to the writer thread) — except when something
// happens that is kept (an event, a health change: the match's history grows). This
// executable interposes the C library's malloc family, so it counts every heap
// allocation of the tick thread: operator new's and Eigen's alike (the log's writer
// thread compresses and writes on its own, and is not counted).

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>

#include <gtest/gtest.h>

#include "core/helper_thread.hpp"
#include "server/harness/rig.hpp"
#include "server/match/match_setup.hpp"
#include "server/record/match_log.hpp"
#include "server/record/match_recorder.hpp"
#include "server/runtime/robot_description.hpp"
#include "server/runtime/tick_loop.hpp"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define OMNI_COUNTS_ALLOCATIONS 0  // the sanitizers own malloc: nothing to interpose
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define OMNI_COUNTS_ALLOCATIONS 0
#else
#define OMNI_COUNTS_ALLOCATIONS 1
#endif
#else
#define OMNI_COUNTS_ALLOCATIONS 1
#endif

namespace {
thread_local long g_allocations = 0;  // per thread: the tick loop's is the one read
std::atomic<long> g_all_allocations{0};  // every thread's: the helper thread's too
}  // namespace

#if OMNI_COUNTS_ALLOCATIONS
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);

void* malloc(std::size_t size) {
  ++g_allocations;
  g_all_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  ++g_allocations;
  g_all_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) {
  ++g_allocations;
  g_all_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  ++g_allocations;
  g_all_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  ++g_allocations;
  g_all_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  ++g_allocations;
  g_all_allocations.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(alignment, size);
  return *out == nullptr ? 12 /* ENOMEM */ : 0;
}
}
#endif

namespace omni::server {
namespace {

// Sorts the allocations of each tick (from the end of one tick to the end of the next)
// into control ticks, quiet vision ticks and vision ticks at which something was kept.
class TickAllocations final : public TickObserver {
 public:
  void at_vision(const TickRecord& record, const field::World& world) override {
    (void)world;
    vision_ = true;
    eventful_ = !record.events.empty() || !record.placements.empty();
  }
  void after_tick(const TickRecord& record, const field::World& world) override {
    (void)record;
    (void)world;
    const long now = g_allocations;
    if (counting) {
      const long spent = now - at_tick_end_;
      if (!vision_) {
        control += spent;
      } else if (eventful_) {
        eventful += spent;
        ++eventful_ticks;
      } else {
        quiet += spent;
        ++quiet_ticks;
      }
    }
    vision_ = false;
    at_tick_end_ = g_allocations;  // after the bookkeeping above
  }
  bool counting = false;
  long control = 0;
  long quiet = 0;
  long eventful = 0;
  long quiet_ticks = 0;
  long eventful_ticks = 0;

 private:
  bool vision_ = false;
  bool eventful_ = false;
  long at_tick_end_ = 0;
};

MatchRunOptions counted_match() {
  MatchRunOptions options;
  options.match.robots_per_team = 6;
  options.match.referee.half_s = 30.0;
  options.match.vision_noise_m = 0.002;
  options.match.vision_latency_frames = 2;
  options.faults = {"blue:2:motor1:open@3s"};
  return options;
}

// Plays 30 s of counted_match() (a recorder observing, if given), counting from 5 s on:
// start-up is the kick-off, the fault and the first adaptations.
TickAllocations count_allocations(MatchSetup& setup, const MatchRunOptions& options, TickObserver* recorder) {
  InprocLink link = inproc_agents_for(setup.spec, options.control_period).value();
  TickLoop loop = TickLoop::create(*setup.world, link, *setup.match, {}).value();
  if (recorder != nullptr) loop.observe(*recorder);
  TickAllocations counter;
  loop.observe(counter);
  loop.run(5.0);
  counter.counting = true;
  loop.run(30.0);
  return counter;
}

TEST(TickAllocations, AMatchsTicksAllocateNothingAfterStartUpUnlessSomethingIsKept) {
  if (!OMNI_COUNTS_ALLOCATIONS) GTEST_SKIP() << "a sanitizer build: malloc belongs to the sanitizer";
  const MatchRunOptions options = counted_match();
  MatchSetup setup = setup_match(options).value();
  const TickAllocations counter = count_allocations(setup, options, nullptr);
  ASSERT_GT(counter.quiet_ticks, 1000) << "most vision ticks keep nothing";
  EXPECT_EQ(counter.control, 0) << "control ticks";
  EXPECT_EQ(counter.quiet, 0) << counter.quiet << " allocations in " << counter.quiet_ticks << " quiet vision ticks";
  std::printf("allocations: control ticks %ld; quiet vision ticks %ld in %ld; vision ticks with events %ld in %ld\n",
              counter.control, counter.quiet, counter.quiet_ticks, counter.eventful, counter.eventful_ticks);
}

TEST(TickAllocations, RecordingTheMatchToALogAllocatesNothingOnTheTickThreadEither) {
  if (!OMNI_COUNTS_ALLOCATIONS) GTEST_SKIP() << "a sanitizer build: malloc belongs to the sanitizer";
  MatchRunOptions options = counted_match();
  options.log_path = (std::filesystem::temp_directory_path() /
                      ("omniteam_allocation_" + std::to_string(::getpid()) + ".omlog")).string();
  MatchSetup setup = setup_match(options).value();
  std::unique_ptr<replay::LogWriter> log =
      replay::LogWriter::open(options.log_path, make_log_header(options, setup, TickLoopConfig{}.vision_period_s)).value();
  std::unique_ptr<MatchRecorder> recorder =
      MatchRecorder::create(*log, *setup.world, *setup.match, setup.faults, options.control_period,
                            options.clock.lost_run_ticks())
          .value();
  const TickAllocations counter = count_allocations(setup, options, recorder.get());
  ASSERT_TRUE(recorder->finish("time limit"));
  EXPECT_GT(recorder->frames(), 1700u) << "30 s of frames at 60 Hz were written";
  std::filesystem::remove(options.log_path);
  ASSERT_GT(counter.quiet_ticks, 1000);
  EXPECT_EQ(counter.control, 0) << "control ticks, each answer added to the control block";
  EXPECT_EQ(counter.quiet, 0) << counter.quiet << " allocations in " << counter.quiet_ticks
                              << " quiet vision ticks, each writing a control block and a frame";
  std::printf("recorded: control ticks %ld; quiet vision ticks %ld in %ld; vision ticks with events %ld in %ld\n",
              counter.control, counter.quiet, counter.quiet_ticks, counter.eventful, counter.eventful_ticks);
}

// With a helper thread (--inproc-threads 2, every tick shared) neither thread allocates in
// the ticks: what every thread allocated while counting is what the tick loop's thread
// allocated at the vision ticks that kept something.
TEST(TickAllocations, OnTwoThreadsNeitherThreadAllocatesInTheTicks) {
  if (!OMNI_COUNTS_ALLOCATIONS) GTEST_SKIP() << "a sanitizer build: malloc belongs to the sanitizer";
  const MatchRunOptions options = counted_match();
  MatchSetup setup = setup_match(options).value();
  HelperThread::Options every_tick_shared;
  every_tick_shared.trial = std::chrono::microseconds(0);
  HelperThread helper(every_tick_shared);
  setup.world->share_steps_with(&helper);
  InprocLink link = inproc_agents_for(setup.spec, options.control_period, {}, &helper).value();
  TickLoop loop = TickLoop::create(*setup.world, link, *setup.match, {}).value();
  TickAllocations counter;
  loop.observe(counter);
  loop.run(5.0);
  counter.counting = true;
  const long from = g_all_allocations.load();
  loop.run(30.0);
  const long every_thread = g_all_allocations.load() - from;
  ASSERT_GT(counter.quiet_ticks, 1000);
  EXPECT_GT(helper.shared_pieces(), 3u * 25000u) << "the helper took half of every tick's robots";
  EXPECT_EQ(counter.control, 0) << "control ticks, the tick loop's thread";
  EXPECT_EQ(counter.quiet, 0) << "quiet vision ticks, the tick loop's thread";
  EXPECT_EQ(every_thread, counter.eventful) << "the helper thread allocated " << every_thread - counter.eventful;
  setup.world->share_steps_with(nullptr);
}

TEST(TickAllocations, TheCounterSeesOperatorNewAndMalloc) {
  if (!OMNI_COUNTS_ALLOCATIONS) GTEST_SKIP() << "a sanitizer build: malloc belongs to the sanitizer";
  const long before = g_allocations;
  std::string text(200, 'x');  // too long for the small-string buffer
  asm volatile("" : : "r"(text.data()) : "memory");
  void* raw = std::malloc(64);
  asm volatile("" : : "r"(raw) : "memory");
  std::free(raw);
  EXPECT_EQ(g_allocations - before, 2);
}

}  // namespace
}  // namespace omni::server
