#include "core/helper_thread.hpp"

namespace omni {
namespace {

void relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

}  // namespace

HelperThread::HelperThread(std::chrono::microseconds spin_before_sleep)
    : spin_before_sleep_(spin_before_sleep), thread_([this] { serve(); }) {}

HelperThread::~HelperThread() {
  stopping_ = true;
  post(nullptr, nullptr);
  thread_.join();
}

void HelperThread::post(Job job, void* context) {
  job_ = job;
  context_ = context;
  // Sequentially consistent with the helper's `asleep_` store and its reload of `posted_`:
  // either the helper sees this piece before it sleeps, or this sees it asleep and wakes it.
  posted_.store(++generation_);
  if (asleep_.load()) posted_.notify_one();
}

void HelperThread::wait_until_done() {
  for (unsigned spins = 1; finished_.load(std::memory_order_acquire) != generation_; ++spins) {
    relax();
    if (spins % 4096 == 0) std::this_thread::yield();  // the helper was not running: let it
  }
}

void HelperThread::Split::learn(std::size_t n, std::size_t cut, std::chrono::nanoseconds own, std::chrono::nanoseconds lead) {
  // `lead`: how much earlier the helper finished than this thread (negative: later).
  const std::chrono::nanoseconds item = own / static_cast<std::int64_t>(n - cut);
  cut_ = cut;
  if (lead > item && cut + 1 < n) ++cut_;
  if (-lead > item && cut > 1) --cut_;
}

void HelperThread::serve() {
  std::uint32_t seen = 0;
  for (;;) {
    std::uint32_t now = posted_.load(std::memory_order_acquire);
    const auto since = std::chrono::steady_clock::now();
    for (unsigned spins = 1; now == seen; ++spins) {
      relax();
      now = posted_.load(std::memory_order_acquire);
      if (now != seen || spins % 64 != 0 || std::chrono::steady_clock::now() - since < spin_before_sleep_) continue;
      asleep_.store(true);
      while ((now = posted_.load()) == seen) posted_.wait(seen);
      asleep_.store(false);
      wake_ups_.fetch_add(1, std::memory_order_relaxed);
    }
    seen = now;
    if (stopping_) return;
    try {
      job_(context_);
    } catch (...) {
      helper_failure_ = std::current_exception();
    }
    finished_.store(seen, std::memory_order_release);
  }
}

}  // namespace omni
