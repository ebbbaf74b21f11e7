#include "core/helper_thread.hpp"

#include <algorithm>

namespace omni {
namespace {

void relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

}  // namespace

HelperThread::HelperThread() : HelperThread(Options{}) {}

HelperThread::HelperThread(const Options& options) : options_(options), thread_([this] { serve(); }) {}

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

bool HelperThread::shares_next_piece() {
  if (options_.trial.count() == 0) {
    ++shared_pieces_;
    return true;
  }
  constexpr int kChosen = 5;
  const auto phase_shares = [this](int phase) { return phase == kChosen ? sharing_pays_ : phase != 2 && phase != 3; };
  // After a hold the phase's pieces so far are dropped: its clock starts again here.
  if (restart_phase_) {
    restart_phase_ = false;
    phase_pieces_ = 0;
  }
  // The clock is read every 16 pieces: a phase ends at the first reading past its length.
  if (phase_pieces_ % 16 == 0) {
    const auto now = options_.clock != nullptr ? options_.clock() : std::chrono::steady_clock::now();
    if (phase_pieces_ == 0) phase_start_ = now;
    const auto length =
        phase_ == kChosen ? options_.trial * std::max<std::uint32_t>(options_.trial_every, 1) * backoff_ : options_.trial;
    const auto took = now - phase_start_;
    if (phase_pieces_ > 0 && took >= length) {
      if (phase_ >= 1 && phase_ <= 4) {
        const int way = phase_shares(phase_) ? 1 : 0;
        trial_pieces_[way] += static_cast<double>(phase_pieces_);
        trial_seconds_[way] += std::chrono::duration<double>(took).count();
      }
      if (phase_ == 4) {
        const double shared_rate = trial_pieces_[1] / trial_seconds_[1];
        const double alone_rate = trial_pieces_[0] / trial_seconds_[0];
        sharing_pays_ = shared_rate > 1.03 * alone_rate;
        const int verdict = sharing_pays_ ? 1 : 0;
        backoff_ = verdict == last_verdict_ ? std::min(2 * backoff_, std::max<std::uint32_t>(options_.trial_backoff_max, 1)) : 1;
        last_verdict_ = verdict;
        trial_pieces_[0] = trial_pieces_[1] = trial_seconds_[0] = trial_seconds_[1] = 0.0;
      }
      phase_ = phase_ == kChosen ? 1 : phase_ + 1;
      phase_pieces_ = 0;
      phase_start_ = now;
    }
  }
  ++phase_pieces_;
  const bool shared = phase_shares(phase_);
  ++(shared ? shared_pieces_ : alone_pieces_);
  return shared;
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
      if (now != seen || spins % 64 != 0 || std::chrono::steady_clock::now() - since < options_.spin_before_sleep) continue;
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
