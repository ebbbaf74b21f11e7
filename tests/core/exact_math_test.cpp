// The shortcuts give the library's answers exactly, at the edges where the shortcut and
// the library could part: halves and ties, the values either side of them, the 2⁵²
// boundary, the limit's neighbours, signed zeros, overflow and NaN.
#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/exact_math.hpp"

namespace omni {
namespace {

TEST(LlroundExact, EqualsLlroundAtHalvesTheirNeighboursAndTheInlineLimit) {
  std::vector<double> values{0.0, -0.0, 0.49999999999999994, 0.5, -0.5, 1.5, 2.5, -2.5, 1e15 + 0.5,
                             4503599627370495.5, 4503599627370496.0, -4503599627370497.0, 9.2e18};
  for (double whole = -1000.0; whole <= 1000.0; whole += 1.0) {
    for (double half : {whole + 0.5, whole - 0.5}) {
      values.push_back(half);
      values.push_back(std::nextafter(half, 0.0));
      values.push_back(std::nextafter(half, half * 2.0 + 1.0));
    }
  }
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> counts(-3e9, 3e9);
  for (int i = 0; i < 10000; ++i) values.push_back(counts(rng));
  for (double x : values) EXPECT_EQ(llround_exact(x), std::llround(x)) << x;
}

TEST(RemainderExact, EqualsRemainderAcrossTurnsAtTiesAndForZerosAndNonFinite) {
  const double two_pi = 2.0 * 3.141592653589793;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> values{0.0, -0.0, two_pi, -two_pi, 0.5 * two_pi, -0.5 * two_pi, 1.5 * two_pi, -1.5 * two_pi,
                             2.0 * two_pi, -2.0 * two_pi, inf, -inf, std::numeric_limits<double>::quiet_NaN(), 1e300,
                             5e-324};
  for (double edge : {0.5 * two_pi, 1.5 * two_pi, two_pi, 2.0 * two_pi, 2.5 * two_pi}) {
    double up = edge;
    double down = edge;
    for (int k = 0; k < 4; ++k) {
      up = std::nextafter(up, inf);
      down = std::nextafter(down, 0.0);
      for (double v : {up, down, -up, -down}) values.push_back(v);
    }
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-40.0, 40.0);
  for (int i = 0; i < 20000; ++i) values.push_back(angle(rng));
  for (double x : values) {
    const double expected = std::remainder(x, two_pi);
    const double got = remainder_exact(x, two_pi);
    if (std::isnan(expected)) {
      EXPECT_TRUE(std::isnan(got)) << x;
    } else {
      EXPECT_EQ(got, expected) << x;
      EXPECT_EQ(std::signbit(got), std::signbit(expected)) << x;
    }
  }
}

TEST(HypotCompare, AgreesWithHypotAtTheLimitItsNeighboursAndBeyond) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> angle(0.0, 6.283185307179586);
  for (double limit : {0.15, 1e-6, 3.0}) {
    std::vector<std::pair<double, double>> points{{0.0, 0.0}, {limit, 0.0}, {0.0, -limit}, {inf, 0.0}, {1e200, 1e200},
                                                  {nan, 0.0}, {inf, nan}, {1e-170, 1e-170}};
    for (int i = 0; i < 20000; ++i) {
      // On the circle of radius `limit`, and a few ulps either side of it.
      const double a = angle(rng);
      double r = limit;
      for (int step = 0; step < i % 7; ++step) r = std::nextafter(r, i % 2 == 0 ? 0.0 : inf);
      points.emplace_back(r * std::cos(a), r * std::sin(a));
      points.emplace_back(2.0 * r * std::cos(a), 0.5 * r * std::sin(a));
    }
    for (const auto& [x, y] : points) {
      EXPECT_EQ(hypot_above(x, y, limit), std::hypot(x, y) > limit) << x << ' ' << y << ' ' << limit;
      EXPECT_EQ(hypot_below(x, y, limit), std::hypot(x, y) < limit) << x << ' ' << y << ' ' << limit;
    }
  }
}

}  // namespace
}  // namespace omni
