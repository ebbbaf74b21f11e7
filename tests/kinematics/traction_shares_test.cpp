// even_out_shares (§7 carried through): kernel forces that make the largest share of a
// wheel's grip as small as it can be. The oracle is an independent search of the same
// convex function (nested ternary search over the kernel coordinates), not the
// candidate-crossing method the code uses.

#include <cmath>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "kinematics/traction_shares.hpp"
#include "kinematics/wheel_layout.hpp"
#include "test_support.hpp"

namespace omni::kinematics {
namespace {

double worst_share(const WheelVector& forces, const WheelVector& limits) {
  return (forces.cwiseAbs().array() / limits.array()).maxCoeff();
}

// Where over t ∈ [−span, span] a convex function of one variable is smallest: 100 thirds
// taken off leave (2/3)¹⁰⁰ ≈ 2.5·10⁻¹⁸ of the interval, below the last bit of any t here
// (more only cost time: the nested oracle under ASan took 26 s at 200).
double ternary_argmin(const std::function<double(double)>& f, double span) {
  double lo = -span;
  double hi = span;
  for (int k = 0; k < 100; ++k) {
    const double m1 = lo + (hi - lo) / 3.0;
    const double m2 = hi - (hi - lo) / 3.0;
    if (f(m1) < f(m2)) {
      hi = m2;
    } else {
      lo = m1;
    }
  }
  return 0.5 * (lo + hi);
}

// The minimum itself.
double ternary_min(const std::function<double(double)>& f, double span) { return f(ternary_argmin(f, span)); }

// The smallest worst share over forces + K t, by nested ternary search (k ≤ 2).
double oracle(const WheelBasis& kernel, const WheelVector& forces, const WheelVector& limits) {
  const double span = 4.0 * forces.cwiseAbs().sum() + 1.0;
  if (kernel.cols() == 1) {
    return ternary_min([&](double t) { return worst_share(forces + t * kernel.col(0), limits); }, span);
  }
  return ternary_min(
      [&](double t0) {
        return ternary_min(
            [&](double t1) { return worst_share(forces + t0 * kernel.col(0) + t1 * kernel.col(1), limits); }, span);
      },
      span);
}

using SmallDirection = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxWheels, 1>;

struct Case {
  WheelVector forces;
  WheelVector limits;
};

std::vector<Case> random_cases(int n, int count, std::uint64_t seed) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> force(-10.0, 10.0);
  std::uniform_real_distribution<double> limit(0.5, 8.0);
  std::vector<Case> cases;
  for (int c = 0; c < count; ++c) {
    Case k{WheelVector(n), WheelVector(n)};
    for (int i = 0; i < n; ++i) {
      k.forces(i) = force(random);
      k.limits(i) = limit(random);
    }
    cases.push_back(k);
  }
  return cases;
}

TEST(TractionShares, WithOneKernelDimensionTheLargestShareIsTheSmallestPossible) {
  const Kinematics k = testing::make(WheelLayout{});  // the default 4-wheel robot
  ASSERT_EQ(k.force_kernel().cols(), 1);
  for (const Case& c : random_cases(4, 50, 7)) {
    WheelVector evened = c.forces;
    even_out_shares(k.force_kernel(), c.limits, evened);
    EXPECT_LE(worst_share(evened, c.limits), oracle(k.force_kernel(), c.forces, c.limits) + 1e-9);
    EXPECT_LT((k.acceleration(evened) - k.acceleration(c.forces)).norm(), 1e-9) << "kernel forces move nothing";
  }
}

// Issue #13: with a kernel of two dimensions, evening out one coordinate at a time
// stopped where two wheels share the largest share — braking the 5-wheel robot, wheels 1
// and 3 carried it all and the robot braked at 2.8 m/s² of about 7. The minimum is found
// whatever the forces and limits.
TEST(TractionShares, WithTwoKernelDimensionsTheLargestShareIsTheSmallestPossible) {
  const Kinematics k = testing::make(regular_layout(5, 18.0 * std::acos(-1.0) / 180.0));
  ASSERT_EQ(k.force_kernel().cols(), 2);
  std::vector<Case> cases = random_cases(5, 40, 11);
  // Braking straight ahead (−y in R) with the load shifted onto the front wheels: the
  // minimum-norm forces and the grip each wheel then has.
  Case braking{k.forces(k.body_vector(0.0, -6.0, 0.0)) * 2.8, testing::wheels({6.0, 7.5, 6.0, 2.2, 2.2})};
  cases.push_back(braking);
  for (const Case& c : cases) {
    WheelVector evened = c.forces;
    even_out_shares(k.force_kernel(), c.limits, evened);
    const double best = oracle(k.force_kernel(), c.forces, c.limits);
    EXPECT_LE(worst_share(evened, c.limits), best * (1.0 + 1e-6) + 1e-9)
        << "forces " << c.forces.transpose() << " limits " << c.limits.transpose();
    EXPECT_LT((k.acceleration(evened) - k.acceleration(c.forces)).norm(), 1e-9) << "kernel forces move nothing";
  }
}

// Three to five kernel dimensions (6 to 8 wheels), beyond the nested search: the worst
// share is convex in the kernel coordinates, so it is the minimum if no kernel direction
// lowers it — checked along 2000 random directions, a small step each way — and no
// higher than what the search one coordinate at a time reaches.
TEST(TractionShares, WithUpToFiveKernelDimensionsNoKernelDirectionLowersTheLargestShare) {
  std::mt19937_64 random(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int n : {6, 7, 8}) {
    const Kinematics k = testing::make(regular_layout(n, 0.2));
    const WheelBasis& kernel = k.force_kernel();
    ASSERT_EQ(kernel.cols(), n - 3);
    for (const Case& c : random_cases(n, 20, 17 + static_cast<std::uint64_t>(n))) {
      WheelVector evened = c.forces;
      even_out_shares(kernel, c.limits, evened);
      const double worst = worst_share(evened, c.limits);
      EXPECT_LT((k.acceleration(evened) - k.acceleration(c.forces)).norm(), 1e-9) << "kernel forces move nothing";
      for (int d = 0; d < 2000; ++d) {
        SmallDirection direction(kernel.cols());
        for (int r = 0; r < kernel.cols(); ++r) direction(r) = normal(random);
        const WheelVector step = kernel * direction.normalized() * 1e-4;
        ASSERT_GE(worst_share(evened + step, c.limits), worst - 1e-12) << n << " wheels, direction " << d;
      }
      // Coordinate by coordinate, many rounds: an upper bound on the minimum.
      WheelVector coordinate = c.forces;
      for (int round = 0; round < 50; ++round) {
        for (int col = 0; col < kernel.cols(); ++col) {
          const auto along = [&](double t) { return worst_share(coordinate + t * kernel.col(col), c.limits); };
          coordinate += ternary_argmin(along, 50.0) * kernel.col(col);
        }
      }
      EXPECT_LE(worst, worst_share(coordinate, c.limits) + 1e-9) << n << " wheels";
    }
  }
}

TEST(TractionShares, WithoutAKernelTheForcesStayAsTheyAre) {
  const Kinematics k = testing::make(regular_layout(3, 0.5));
  ASSERT_EQ(k.force_kernel().cols(), 0);
  const Case c = random_cases(3, 1, 3)[0];
  WheelVector evened = c.forces;
  even_out_shares(k.force_kernel(), c.limits, evened);
  EXPECT_EQ(evened, c.forces);
}

}  // namespace
}  // namespace omni::kinematics
