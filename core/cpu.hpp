#pragma once
// What the processor can run, for the few tick paths with a vector form beside the
// portable one (each gives the portable answer bit for bit). Standard library only.

#include <atomic>

namespace omni {

namespace detail {
inline std::atomic<bool> vector_forms_allowed{true};
}  // namespace detail

/// Whether this processor runs AVX (256-bit vector) instructions — and the vector forms
/// are allowed (allow_vector_forms). Asked once of the processor; inline, because the
/// tick asks at every call of a vector form.
inline bool cpu_has_avx() {
  static const bool available = [] {
    __builtin_cpu_init();  // in case this runs before the runtime's own initialisers
    return __builtin_cpu_supports("avx") != 0;
  }();
  return available && detail::vector_forms_allowed.load(std::memory_order_relaxed);
}

/// false: every tick path takes its portable form, as on a processor without AVX — for
/// tests that check both forms land on the same pinned results; true: the vector forms
/// again where the processor has them. Process-wide; set it between runs, not during one.
inline void allow_vector_forms(bool allowed) { detail::vector_forms_allowed.store(allowed, std::memory_order_relaxed); }

}  // namespace omni
