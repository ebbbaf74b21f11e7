#pragma once
// What the processor can run, for the few tick paths with a vector form beside the
// portable one (each gives the portable answer bit for bit). Standard library only.

namespace omni {

/// Whether this processor runs AVX (256-bit vector) instructions. Asked once; inline,
/// because the tick asks at every call of a vector form.
inline bool cpu_has_avx() {
  static const bool available = [] {
    __builtin_cpu_init();  // in case this runs before the runtime's own initialisers
    return __builtin_cpu_supports("avx") != 0;
  }();
  return available;
}

}  // namespace omni
