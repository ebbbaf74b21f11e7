#include "kinematics/detail/line_minimum.hpp"

#include "core/avx.hpp"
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

namespace {

// Lanes 0, 1 of `low`, 2, 3 of `high`.
OMNI_AVX_INLINE __m256d halves(__m256d low, __m256d high) { return _mm256_blend_pd(low, high, 0b1100); }

// The 16 candidates, built in registers (no store of a scalar read back as a vector,
// which the processor cannot forward): each wheel's zero, the differences and the sums of
// the pairs (0,1) (0,2) (0,3) (1,2), and those of (1,3) (2,3) — the numerators and
// denominators the portable form writes, lane by lane; kOrder gives each lane's place in
// its order.
struct Candidates {
  __m256d t[4];
  __m256d denominator[4];
};
constexpr int kOrder[4][4] = {{0, 7, 12, 15}, {1, 3, 5, 8}, {2, 4, 6, 9}, {10, 13, 11, 14}};

OMNI_AVX_INLINE Candidates candidates_4(const Shares& a, const Shares& b) {
  const __m256d sign = _mm256_set1_pd(-0.0);
  const __m256d av = _mm256_loadu_pd(a.data());
  const __m256d bv = _mm256_loadu_pd(b.data());
  // _mm256_set_pd lists lanes from the last down.
  const __m256d ai = _mm256_set_pd(a[1], a[0], a[0], a[0]);
  const __m256d aj = _mm256_set_pd(a[2], a[3], a[2], a[1]);
  const __m256d bi = _mm256_set_pd(b[1], b[0], b[0], b[0]);
  const __m256d bj = _mm256_set_pd(b[2], b[3], b[2], b[1]);
  const __m256d ai2 = _mm256_set_pd(a[2], a[1], a[2], a[1]);
  const __m256d aj2 = _mm256_set1_pd(a[3]);
  const __m256d bi2 = _mm256_set_pd(b[2], b[1], b[2], b[1]);
  const __m256d bj2 = _mm256_set1_pd(b[3]);
  Candidates c;
  const __m256d numerator[4] = {
      _mm256_xor_pd(av, sign),                        // −aᵢ
      _mm256_sub_pd(aj, ai),                          // aⱼ − aᵢ
      _mm256_xor_pd(_mm256_add_pd(ai, aj), sign),     // −(aᵢ + aⱼ)
      halves(_mm256_sub_pd(aj2, ai2), _mm256_xor_pd(_mm256_add_pd(ai2, aj2), sign)),
  };
  c.denominator[0] = bv;                          // bᵢ
  c.denominator[1] = _mm256_sub_pd(bi, bj);       // bᵢ − bⱼ
  c.denominator[2] = _mm256_add_pd(bi, bj);       // bᵢ + bⱼ
  c.denominator[3] = halves(_mm256_sub_pd(bi2, bj2), _mm256_add_pd(bi2, bj2));
  for (int v = 0; v < 4; ++v) c.t[v] = _mm256_div_pd(numerator[v], c.denominator[v]);
  return c;
}

}  // namespace

__attribute__((target("avx"))) double line_minimum_4_avx(const Shares& a, const Shares& b) {
  // AVX has no fused multiply-add (that is FMA, not asked for here): each product and
  // sum is rounded on its own, as in the portable form.
  const __m256d sign = _mm256_set1_pd(-0.0);
  const Candidates c = candidates_4(a, b);
  __m256d worst[4];
  for (int v = 0; v < 4; ++v) worst[v] = _mm256_setzero_pd();
  for (std::size_t i = 0; i < 4; ++i) {
    const __m256d ai = _mm256_set1_pd(a[i]);
    const __m256d bi = _mm256_set1_pd(b[i]);
    for (int v = 0; v < 4; ++v) {
      // std::max(worst, x) is (worst < x ? x : worst), which is vmaxpd(x, worst) — NaN
      // included (it keeps worst).
      const __m256d x = _mm256_andnot_pd(sign, _mm256_add_pd(ai, _mm256_mul_pd(c.t[v], bi)));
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
  for (int v = 0; v < 4; ++v) {
    // |den| > 1e-12 and t finite (|t| ≤ the largest double; false for NaN).
    const __m256d valid = _mm256_and_pd(_mm256_cmp_pd(_mm256_andnot_pd(sign, c.denominator[v]), tiny, _CMP_GT_OQ),
                                        _mm256_cmp_pd(_mm256_andnot_pd(sign, c.t[v]), largest, _CMP_LE_OQ));
    masked[v] = _mm256_blendv_pd(none, worst[v], valid);
    valid_bits[v] = _mm256_movemask_pd(valid);
  }
  __m256d smallest = _mm256_min_pd(_mm256_min_pd(masked[0], masked[1]), _mm256_min_pd(masked[2], masked[3]));
  smallest = _mm256_min_pd(smallest, _mm256_permute2f128_pd(smallest, smallest, 1));
  smallest = _mm256_min_pd(smallest, _mm256_permute_pd(smallest, 0b0101));
  const double best = _mm256_cvtsd_f64(smallest);
  if (!(best < at_zero(a, b, 4))) return 0.0;
  // Of the candidates at the smallest, the first in the portable order.
  int first = 16;
  double best_t = 0.0;
  for (int v = 0; v < 4; ++v) {
    int hits = _mm256_movemask_pd(_mm256_cmp_pd(masked[v], smallest, _CMP_EQ_OQ)) & valid_bits[v];
    if (hits == 0) continue;
    alignas(32) double lane[4];
    _mm256_store_pd(lane, c.t[v]);
    for (; hits != 0; hits &= hits - 1) {
      const int l = __builtin_ctz(static_cast<unsigned>(hits));
      if (kOrder[v][l] < first) {
        first = kOrder[v][l];
        best_t = lane[l];
      }
    }
  }
  return best_t;
}

__attribute__((target("avx"))) double share_line_minimum_4_avx(const double* forces, const double* direction,
                                                              const double* limits) {
  // aᵢ = fᵢ / Lᵢ and bᵢ = dᵢ / Lᵢ, four divisions each in one instruction.
  Shares a{};
  Shares b{};
  // The limits come one by one from the firmware's grip model: loaded one by one.
  const __m256d l = _mm256_set_pd(limits[3], limits[2], limits[1], limits[0]);
  _mm256_storeu_pd(a.data(), _mm256_div_pd(avx::load_halves(forces), l));
  _mm256_storeu_pd(b.data(), _mm256_div_pd(avx::load_halves(direction), l));
  return line_minimum_4_avx(a, b);
}

double line_minimum(const Shares& a, const Shares& b, int n) {
  if (n == 4 && cpu_has_avx()) return line_minimum_4_avx(a, b);
  return line_minimum_portable(a, b, n);
}

}  // namespace omni::kinematics::detail
