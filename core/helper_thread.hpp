#pragma once
// A second thread for work that comes in pieces of a few microseconds, tens of thousands of
// times a second: the in-process agents' firmware ticks and the world's wheel models and
// sensors, half of the robots on each thread. A thread woken by the kernel for each piece
// would cost more than the piece saves, so between pieces the helper spins for a while and
// only then sleeps; the owner spins while it waits for the helper's half (a piece handed
// over and its end seen cost about 0.2 µs on this 2-core machine).
// Either way every piece runs exactly once and the owner sees all of its effects, so work
// split this way gives the results it gives on one thread.
//
// Whether the helper pays depends on the machine: on a virtual machine whose two cores
// hand a cache line to each other slowly, the data the two threads pass back and forth
// costs more than the halved work saves. So share() tries: it times a stretch of pieces
// shared against as many done on this thread alone, now and then, and does the rest the
// faster way (results never depend on it).

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <thread>
#include <type_traits>
#include <utility>

namespace omni {

class HelperThread {
 public:
  struct Options {
    /// How long the helper spins for the next piece of work before it sleeps until one comes.
    std::chrono::microseconds spin_before_sleep{500};
    /// share(): a trial does pieces shared for this long, alone for twice as long, then
    /// shared again (every kind of work together: a tick's calls of share() are the
    /// pieces; the order cancels a steady drift), and compares how many pieces a second
    /// each way did. The first stretch of this length is shared, untimed: a warm-up.
    /// 0: no trials, always shared…
    std::chrono::microseconds trial{5000};
    /// …and the faster way is kept this many times as long, until the next trial. Shared
    /// must be 3 % faster to be kept: the helper costs a core.
    std::uint32_t trial_every = 80;
    /// A trial that finds what the one before found doubles how long its way is kept, up to
    /// this many times trial_every; one that finds otherwise starts again from trial_every.
    /// (A trial costs: its stretches done the slower way. A machine that stays as it is
    /// pays for fewer of them; one that changes is followed as before.) 1: never longer.
    std::uint32_t trial_backoff_max = 16;
    /// The clock the trials read (tests give their own); null: std::chrono::steady_clock.
    std::chrono::steady_clock::time_point (*clock)() = nullptr;
  };
  /// Starts the thread.
  HelperThread();
  explicit HelperThread(const Options& options);
  /// Stops and joins the thread.
  ~HelperThread();
  HelperThread(const HelperThread&) = delete;
  HelperThread& operator=(const HelperThread&) = delete;

  /// Runs `helper_part()` on the helper thread while `own_part()` runs on this one, and
  /// returns when both have returned; an exception from either is rethrown here (the
  /// helper's first). The two must not touch the same data unless both only read it. One
  /// owner thread calls this at a time.
  template <typename HelperPart, typename OwnPart>
  void run(HelperPart&& helper_part, OwnPart&& own_part) {
    post(&call<HelperPart>, &helper_part);
    std::exception_ptr own_failure;
    try {
      own_part();
    } catch (...) {
      own_failure = std::current_exception();
    }
    wait_until_done();
    if (helper_failure_) std::rethrow_exception(std::exchange(helper_failure_, nullptr));
    if (own_failure) std::rethrow_exception(own_failure);
  }

  /// Where a range of items is cut between the two threads, learnt as it is used: one per
  /// kind of work (its items' cost and the two threads' speeds are its own).
  class Split {
   public:
    /// The helper takes [0, cut), this thread [cut, n); the middle at first.
    std::size_t cut(std::size_t n) const { return cut_ > 0 && cut_ < n ? cut_ : n / 2; }

   private:
    friend class HelperThread;
    void learn(std::size_t n, std::size_t cut, std::chrono::nanoseconds own, std::chrono::nanoseconds lead);
    std::size_t cut_ = 0;
  };

  /// Calls part(begin, end) for the items [0, n) cut in two by `split`, one half on each
  /// thread at once (run()), and moves the cut by one item towards whichever thread took
  /// longer by more than an item's time — or, while the trials find that sharing does not
  /// pay, part(0, n) here. Which items went where never changes what each item's work
  /// does: that is the caller's to keep true.
  template <typename Part>
  void share(std::size_t n, Split& split, Part&& part) {
    if (n < 2 || !shares_next_piece()) {
      part(std::size_t{0}, n);
      return;
    }
    using Clock = std::chrono::steady_clock;
    const std::size_t cut = split.cut(n);
    Clock::time_point helper_end;
    Clock::time_point own_end;
    const Clock::time_point start = Clock::now();
    run(
        [&] {
          part(std::size_t{0}, cut);
          helper_end = Clock::now();
        },
        [&] {
          part(cut, n);
          own_end = Clock::now();
        });
    split.learn(n, cut, own_end - start, own_end - helper_end);
  }

  /// The owner was held between pieces (a paused match, a synchronous client's wait): the
  /// trial phase under way starts its timing again at the next piece, so the hold is not
  /// taken for the pieces' time (a pause in the stretch done alone would make sharing look
  /// faster than it is, and one in a shared stretch the other way). Called by the owner.
  void note_pause() { restart_phase_ = true; }

  /// How many pieces found the helper asleep (it had waited longer than spin_before_sleep).
  std::uint64_t wake_ups() const { return wake_ups_.load(std::memory_order_relaxed); }
  /// share()'s pieces so far that were shared, and that were done here alone.
  std::uint64_t shared_pieces() const { return shared_pieces_; }
  std::uint64_t alone_pieces() const { return alone_pieces_; }

 private:
  using Job = void (*)(void*);
  template <typename F>
  static void call(void* f) {
    (*static_cast<std::remove_reference_t<F>*>(f))();
  }
  bool shares_next_piece();
  void post(Job job, void* context);
  void wait_until_done();
  void serve();

  const Options options_;
  // share()'s trials (the owner's): the phase (0 the warm-up; 1 … 4 a trial, shared,
  // alone, alone, shared; 5 the faster way), its pieces so far and its start, and the
  // trial's pieces and seconds each way.
  int phase_ = 0;
  std::uint64_t phase_pieces_ = 0;
  std::chrono::steady_clock::time_point phase_start_;
  double trial_pieces_[2] = {0.0, 0.0};   // [alone, shared]
  double trial_seconds_[2] = {0.0, 0.0};
  bool sharing_pays_ = true;
  int last_verdict_ = -1;         // the last trial's: 1 sharing paid, 0 not, -1 no trial yet
  std::uint32_t backoff_ = 1;     // the chosen way lasts trial × trial_every × this
  bool restart_phase_ = false;  // note_pause()
  std::uint64_t shared_pieces_ = 0;
  std::uint64_t alone_pieces_ = 0;
  Job job_ = nullptr;
  void* context_ = nullptr;
  std::exception_ptr helper_failure_;
  bool stopping_ = false;
  std::uint32_t generation_ = 0;  // the owner's: the last piece posted
  // Each on a cache line of its own: the owner writes `posted_`, the helper `finished_`.
  alignas(64) std::atomic<std::uint32_t> posted_{0};
  alignas(64) std::atomic<std::uint32_t> finished_{0};
  std::atomic<bool> asleep_{false};
  std::atomic<std::uint64_t> wake_ups_{0};
  std::thread thread_;
};

}  // namespace omni
