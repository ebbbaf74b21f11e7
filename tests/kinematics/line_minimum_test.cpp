// The evening-out's exact line search: its AVX form must give the portable form's answer
// bit for bit (the pinned state hashes rest on it, on machines with AVX and without), and
// both must find the minimum of maxᵢ |aᵢ + t bᵢ| — checked against a dense scan of t.

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "core/cpu.hpp"
#include "kinematics/detail/line_minimum.hpp"

namespace omni::kinematics::detail {
namespace {

double g(const Shares& a, const Shares& b, int n, double t) {
  double worst = 0.0;
  for (int i = 0; i < n; ++i) worst = std::max(worst, std::abs(a[static_cast<std::size_t>(i)] + t * b[static_cast<std::size_t>(i)]));
  return worst;
}

// Random shares with the degenerate cases the tick meets: a wheel with no force (aᵢ = 0),
// a kernel direction with a zero entry (bᵢ = 0), equal entries (zero denominators, ties),
// entries equal but for sign (the symmetric robot), tiny and large magnitudes.
Shares draw(std::mt19937_64& rng, const Shares& other) {
  std::uniform_int_distribution<int> kind(0, 9);
  std::normal_distribution<double> normal(0.0, 1.0);
  Shares s{};
  for (std::size_t i = 0; i < 4; ++i) {
    switch (kind(rng)) {
      case 0: s[i] = 0.0; break;
      case 1: s[i] = i > 0 ? s[i - 1] : 0.5; break;
      case 2: s[i] = i > 0 ? -s[i - 1] : -0.5; break;
      case 3: s[i] = other[i]; break;
      case 4: s[i] = 1e-14 * normal(rng); break;
      case 5: s[i] = 1e6 * normal(rng); break;
      case 6: s[i] = -0.0; break;
      default: s[i] = normal(rng); break;
    }
  }
  return s;
}

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

TEST(LineMinimum, AvxFormGivesThePortableAnswerBitForBit) {
  if (!cpu_has_avx()) GTEST_SKIP() << "this processor has no AVX: only the portable form runs here";
  std::mt19937_64 rng(11);
  int moved = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    const Shares a = draw(rng, Shares{});
    const Shares b = draw(rng, a);
    const double portable = line_minimum_portable(a, b, 4);
    const double avx = line_minimum_4_avx(a, b);
    ASSERT_EQ(bits(portable), bits(avx)) << "trial " << trial << ": portable " << portable << ", AVX " << avx;
    if (portable != 0.0) ++moved;
  }
  // The draws must exercise the search, not only its "stay at 0" answer.
  EXPECT_GT(moved, 50000);
}

TEST(LineMinimum, AvxFormFromForcesAndLimitsGivesThePortableAnswerBitForBit) {
  if (!cpu_has_avx()) GTEST_SKIP() << "this processor has no AVX";
  std::mt19937_64 rng(12);
  std::normal_distribution<double> normal(0.0, 3.0);
  std::uniform_real_distribution<double> limit(1e-3, 6.0);
  for (int trial = 0; trial < 100000; ++trial) {
    double forces[4];
    double direction[4];
    double limits[4];
    Shares a{};
    Shares b{};
    for (std::size_t i = 0; i < 4; ++i) {
      forces[i] = trial % 7 == 0 && i == 2 ? 0.0 : normal(rng);
      direction[i] = trial % 5 == 0 && i == 1 ? 0.0 : (i % 2 == 0 ? 0.5 : -0.5);
      limits[i] = limit(rng);
      a[i] = forces[i] / limits[i];
      b[i] = direction[i] / limits[i];
    }
    ASSERT_EQ(bits(line_minimum_portable(a, b, 4)), bits(share_line_minimum_4_avx(forces, direction, limits)))
        << "trial " << trial;
  }
}

TEST(LineMinimum, AvxFormKeepsNaNAndInfinityOutAsThePortableFormDoes) {
  if (!cpu_has_avx()) GTEST_SKIP() << "this processor has no AVX";
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Shares cases[][2] = {
      {{1.0, -1.0, 0.5, 0.25}, {inf, 1.0, -1.0, 0.0}},
      {{nan, -1.0, 0.5, 0.25}, {1.0, 1.0, -1.0, 0.5}},
      {{1.0, -1.0, 0.5, 0.25}, {nan, 1.0, -1.0, 0.5}},
      {{1e300, -1e300, 0.5, 0.25}, {1e-300, 1e-300, -1.0, 0.5}},
  };
  for (const auto& c : cases) {
    EXPECT_EQ(bits(line_minimum_portable(c[0], c[1], 4)), bits(line_minimum_4_avx(c[0], c[1])));
  }
}

TEST(LineMinimum, FindsTheMinimumOfTheLargestShare) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int n = 1; n <= 8; ++n) {
    for (int trial = 0; trial < 100; ++trial) {
      Shares a{};
      Shares b{};
      for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
        a[i] = normal(rng);
        b[i] = normal(rng);
      }
      const double t = line_minimum(a, b, n);
      // A scan of t over [−10, 10]: the t found must do at least as well as every point of it.
      double scanned = g(a, b, n, 0.0);
      for (int k = -5000; k <= 5000; ++k) scanned = std::min(scanned, g(a, b, n, k * 2e-3));
      EXPECT_LE(g(a, b, n, t), scanned + 1e-12) << n << " wheels, trial " << trial;
      EXPECT_LE(g(a, b, n, t), g(a, b, n, 0.0)) << n << " wheels, trial " << trial;
    }
  }
}

TEST(LineMinimum, StaysAtZeroWhenNothingBeatsIt) {
  // Every line already through its smallest |aᵢ| at t = 0: b parallel to nothing useful.
  const Shares a{1.0, 1.0, 1.0, 1.0};
  const Shares b{0.0, 0.0, 0.0, 0.0};
  EXPECT_EQ(line_minimum(a, b, 4), 0.0);
  EXPECT_EQ(line_minimum_portable(a, b, 4), 0.0);
  // One wheel's share cannot move (bᵢ = 0) and is the largest: the minimum is flat at 0.
  const Shares a2{2.0, 0.5, -0.5, 0.1};
  const Shares b2{0.0, 1.0, 1.0, -1.0};
  EXPECT_EQ(g(a2, b2, 4, line_minimum(a2, b2, 4)), 2.0);
}

}  // namespace
}  // namespace omni::kinematics::detail
