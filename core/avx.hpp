#pragma once
// The pieces the tick's AVX kernels share (kinematics' line search, the firmware's
// traction limit, the world's four-robot traction solve). Only for code that runs after
// cpu_has_avx() (core/cpu.hpp) said yes: each helper is compiled for AVX and inlined into
// an AVX function, whatever the rest of the program is compiled for.

#include <immintrin.h>

/// A helper compiled for AVX and always inlined into its AVX caller.
#define OMNI_AVX_INLINE __attribute__((target("avx"), always_inline)) inline

namespace omni::avx {

/// Four doubles the caller may just have written as two 128-bit halves (Eigen's packets on
/// this target), loaded as two halves: each is forwarded from its store, where one 256-bit
/// load would wait for both stores to reach the cache.
OMNI_AVX_INLINE __m256d load_halves(const double* p) {
  return _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p)), _mm_loadu_pd(p + 2), 1);
}

}  // namespace omni::avx
