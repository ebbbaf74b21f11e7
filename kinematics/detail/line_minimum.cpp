#include "kinematics/detail/line_minimum.hpp"

#include "core/cpu.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include <immintrin.h>

namespace omni::kinematics::detail {
namespace {

// N fixed at compile time for the 4-wheel robot (every candidate's check then runs side
// by side); the same steps, in the same order, for the rest.
template <int N>
struct FixedCount {
  static constexpr int value = N;
  static constexpr int kCandidates = N * N;  // N + N (N − 1)
};
struct RuntimeCount {
  int value;
  static constexpr int kCandidates = kMaxWheels * kMaxWheels;
};

// Each candidate as numerator / denominator, in the documented order. Returns the count.
template <std::size_t Capacity>
int candidates(const Shares& a, const Shares& b, int n, std::array<double, Capacity>& numerator,
               std::array<double, Capacity>& denominator) {
  int count = 0;
  for (int i = 0; i < n; ++i) {
    const double ai = a[static_cast<std::size_t>(i)];
    const double bi = b[static_cast<std::size_t>(i)];
    numerator[static_cast<std::size_t>(count)] = -ai;
    denominator[static_cast<std::size_t>(count++)] = bi;
    for (int j = i + 1; j < n; ++j) {
      const double aj = a[static_cast<std::size_t>(j)];
      const double bj = b[static_cast<std::size_t>(j)];
      numerator[static_cast<std::size_t>(count)] = aj - ai;
      denominator[static_cast<std::size_t>(count++)] = bi - bj;
      numerator[static_cast<std::size_t>(count)] = -(ai + aj);
      denominator[static_cast<std::size_t>(count++)] = bi + bj;
    }
  }
  return count;
}

// g at t = 0: the largest |aᵢ + 0 bᵢ|.
double at_zero(const Shares& a, const Shares& b, int n) {
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    worst = std::max(worst, std::abs(a[static_cast<std::size_t>(i)] + 0.0 * b[static_cast<std::size_t>(i)]));
  }
  return worst;
}

// The first candidate, in order, strictly below g(0) and every earlier one; 0 if none.
template <std::size_t Capacity>
double choose(const std::array<double, Capacity>& denominator, const std::array<double, Capacity>& t,
              const std::array<double, Capacity>& worst, int count, double best) {
  double best_t = 0.0;
  for (int c = 0; c < count; ++c) {
    const auto k = static_cast<std::size_t>(c);
    if (std::abs(denominator[k]) > 1e-12 && std::isfinite(t[k]) && worst[k] < best) {
      best = worst[k];
      best_t = t[k];
    }
  }
  return best_t;
}

template <typename Count>
double portable(const Shares& a, const Shares& b, Count wheels) {
  const int n = wheels.value;
  constexpr int kCandidates = Count::kCandidates;
  std::array<double, kCandidates> numerator;
  std::array<double, kCandidates> denominator;
  const int count = candidates(a, b, n, numerator, denominator);
  std::array<double, kCandidates> t;
  for (int c = 0; c < count; ++c) t[static_cast<std::size_t>(c)] = numerator[static_cast<std::size_t>(c)] / denominator[static_cast<std::size_t>(c)];
  // Each candidate's worst share, wheel by wheel in wheel order.
  std::array<double, kCandidates> worst{};
  for (int i = 0; i < n; ++i) {
    const double ai = a[static_cast<std::size_t>(i)];
    const double bi = b[static_cast<std::size_t>(i)];
    for (int c = 0; c < count; ++c) {
      const auto k = static_cast<std::size_t>(c);
      worst[k] = std::max(worst[k], std::abs(ai + t[k] * bi));
    }
  }
  return choose(denominator, t, worst, count, at_zero(a, b, n));
}

}  // namespace

double line_minimum_portable(const Shares& a, const Shares& b, int n) {
  return n == 4 ? portable(a, b, FixedCount<4>{}) : portable(a, b, RuntimeCount{n});
}

__attribute__((target("avx"))) double line_minimum_4_avx(const Shares& a, const Shares& b) {
  constexpr int kCandidates = 16;
  alignas(32) std::array<double, kCandidates> numerator;
  alignas(32) std::array<double, kCandidates> denominator;
  candidates(a, b, 4, numerator, denominator);
  // AVX has no fused multiply-add (that is FMA, not asked for here): each product and
  // sum is rounded on its own, as in the portable form.
  const __m256d sign = _mm256_set1_pd(-0.0);
  __m256d t[4];  // (a plain array: std::array would drop the vector type's alignment attribute)
  __m256d worst[4];
  for (std::size_t v = 0; v < 4; ++v) {
    t[v] = _mm256_div_pd(_mm256_load_pd(&numerator[4 * v]), _mm256_load_pd(&denominator[4 * v]));
    worst[v] = _mm256_setzero_pd();
  }
  for (std::size_t i = 0; i < 4; ++i) {
    const __m256d ai = _mm256_set1_pd(a[i]);
    const __m256d bi = _mm256_set1_pd(b[i]);
    for (std::size_t v = 0; v < 4; ++v) {
      // std::max(worst, x) is (worst < x ? x : worst), which is vmaxpd(x, worst) — NaN
      // included (it keeps worst).
      const __m256d x = _mm256_andnot_pd(sign, _mm256_add_pd(ai, _mm256_mul_pd(t[v], bi)));
      worst[v] = _mm256_max_pd(x, worst[v]);
    }
  }
  // The portable choice — the first candidate, in order, strictly below g(0) and every
  // earlier one — is the first valid candidate at the smallest valid worst share, if that
  // is below g(0). Worst shares are ≥ +0 and never NaN (vmaxpd keeps the running value),
  // so their minimum is the same in any order.
  const __m256d tiny = _mm256_set1_pd(1e-12);
  const __m256d largest = _mm256_set1_pd(std::numeric_limits<double>::max());
  const __m256d none = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  __m256d masked[4];
  int valid_bits[4];
  for (std::size_t v = 0; v < 4; ++v) {
    const __m256d den = _mm256_andnot_pd(sign, _mm256_load_pd(&denominator[4 * v]));
    // |den| > 1e-12 and t finite (|t| ≤ the largest double; false for NaN).
    const __m256d valid = _mm256_and_pd(_mm256_cmp_pd(den, tiny, _CMP_GT_OQ),
                                        _mm256_cmp_pd(_mm256_andnot_pd(sign, t[v]), largest, _CMP_LE_OQ));
    masked[v] = _mm256_blendv_pd(none, worst[v], valid);
    valid_bits[v] = _mm256_movemask_pd(valid);
  }
  __m256d smallest = _mm256_min_pd(_mm256_min_pd(masked[0], masked[1]), _mm256_min_pd(masked[2], masked[3]));
  smallest = _mm256_min_pd(smallest, _mm256_permute2f128_pd(smallest, smallest, 1));
  smallest = _mm256_min_pd(smallest, _mm256_permute_pd(smallest, 0b0101));
  const double best = _mm256_cvtsd_f64(smallest);
  if (!(best < at_zero(a, b, 4))) return 0.0;
  for (std::size_t v = 0; v < 4; ++v) {
    const int hits = _mm256_movemask_pd(_mm256_cmp_pd(masked[v], smallest, _CMP_EQ_OQ)) & valid_bits[v];
    if (hits != 0) {
      alignas(32) double lane[4];
      _mm256_store_pd(lane, t[v]);
      return lane[__builtin_ctz(static_cast<unsigned>(hits))];
    }
  }
  return 0.0;  // not reached: the smallest is some valid candidate's
}

double line_minimum(const Shares& a, const Shares& b, int n) {
  // Measured (BM_EvenOutShares/4, 2 cores): 68 ns portable, 51 ns on AVX.
  if (n == 4 && cpu_has_avx()) return line_minimum_4_avx(a, b);
  return line_minimum_portable(a, b, n);
}

}  // namespace omni::kinematics::detail
