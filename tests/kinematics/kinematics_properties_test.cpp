// Properties that hold for every valid layout, over seeded random layouts with
// n = 3 … 8 wheels (STYLE.md §17b).

#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "kinematics/degraded_allocation.hpp"
#include "kinematics/kinematics.hpp"
#include "tests/kinematics/test_support.hpp"

namespace omni::kinematics {
namespace {

using testing::make;
using testing::max_difference;

constexpr int kLayoutsPerCount = 25;

// A random layout whose axes are at least 10° apart (so it is well-conditioned), with
// random R, M and α. Seeded: the same n always gives the same layouts.
std::vector<WheelLayout> random_layouts(int n) {
  std::mt19937_64 rng(0x5eed0000u + static_cast<unsigned>(n));
  std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<WheelLayout> layouts;
  while (static_cast<int>(layouts.size()) < kLayoutsPerCount) {
    WheelLayout layout;
    layout.axis_angles_rad.clear();
    while (layout.wheel_count() < n) {
      const double candidate = angle(rng);
      bool apart = true;
      for (double other : layout.axis_angles_rad) {
        const double gap = std::abs(std::remainder(candidate - other, 2.0 * std::numbers::pi));
        if (gap < deg_to_rad(10)) apart = false;
      }
      if (apart) layout.axis_angles_rad.push_back(candidate);
    }
    layout.contact_radius_m = 0.05 + 0.1 * unit(rng);
    layout.mass_kg = 1.0 + 4.0 * unit(rng);
    layout.inertia_factor = 0.2 + 0.8 * unit(rng);
    layouts.push_back(layout);
  }
  return layouts;
}

class RandomLayouts : public ::testing::TestWithParam<int> {
 protected:
  std::vector<WheelLayout> layouts() const { return random_layouts(GetParam()); }
};

std::string wheel_count_name(const ::testing::TestParamInfo<int>& param_info) {
  return std::to_string(param_info.param) + "wheels";
}
INSTANTIATE_TEST_SUITE_P(WheelCounts, RandomLayouts, ::testing::Range(3, 9), wheel_count_name);

TEST_P(RandomLayouts, PseudoinverseIsALeftInverse) {
  for (const WheelLayout& layout : layouts()) {
    const Kinematics k = make(layout);
    EXPECT_LT(max_difference(Eigen::Matrix3d(k.velocity_coupling_pinv() * k.velocity_coupling()),
                             Eigen::Matrix3d::Identity()),
              1e-12);
  }
}

TEST_P(RandomLayouts, PseudoinversesSatisfyTheFourMoorePenroseIdentities) {
  for (const WheelLayout& layout : layouts()) {
    const Kinematics k = make(layout);
    const Eigen::MatrixXd d = k.velocity_coupling();
    const Eigen::MatrixXd dp = k.velocity_coupling_pinv();
    EXPECT_LT(max_difference(Eigen::MatrixXd(d * dp * d), d), 1e-12);
    EXPECT_LT(max_difference(Eigen::MatrixXd(dp * d * dp), dp), 1e-12);
    EXPECT_LT(max_difference(Eigen::MatrixXd(d * dp), Eigen::MatrixXd((d * dp).transpose())), 1e-12);
    EXPECT_LT(max_difference(Eigen::MatrixXd(dp * d), Eigen::MatrixXd((dp * d).transpose())), 1e-12);

    const Eigen::MatrixXd c = k.force_coupling();
    const Eigen::MatrixXd cp = k.force_coupling_pinv();
    EXPECT_LT(max_difference(Eigen::MatrixXd(c * cp * c), c), 1e-12);
    EXPECT_LT(max_difference(Eigen::MatrixXd(cp * c * cp), cp), 1e-10);
    EXPECT_LT(max_difference(Eigen::MatrixXd(c * cp), Eigen::MatrixXd((c * cp).transpose())), 1e-12);
    EXPECT_LT(max_difference(Eigen::MatrixXd(cp * c), Eigen::MatrixXd((cp * c).transpose())), 1e-12);
  }
}

TEST_P(RandomLayouts, ForceAllocationReachesEveryAcceleration) {
  for (const WheelLayout& layout : layouts()) {
    const Kinematics k = make(layout);
    EXPECT_LT(max_difference(Eigen::Matrix3d(k.force_coupling() * k.force_coupling_pinv()),
                             Eigen::Matrix3d::Identity()),
              1e-12);
  }
}

TEST_P(RandomLayouts, ProjectorIsSymmetricIdempotentAndSpansTheKernel) {
  for (const WheelLayout& layout : layouts()) {
    const Kinematics k = make(layout);
    const Eigen::MatrixXd p = k.consistency_projector();
    const Eigen::MatrixXd kernel = k.force_kernel();
    const int n = layout.wheel_count();
    EXPECT_LT(max_difference(Eigen::MatrixXd(p * p), p), 1e-12);
    EXPECT_LT(max_difference(p, Eigen::MatrixXd(p.transpose())), 1e-12);
    EXPECT_LT(max_difference(Eigen::MatrixXd(p * k.velocity_coupling()), Eigen::MatrixXd::Zero(n, 3)), 1e-12);
    // §10's "curious" coincidence holds for every layout: C_α's rows are D's columns
    // rescaled, so ker C_α = range(D)⊥ = range(P), and P = K Kᵀ for an orthonormal K.
    ASSERT_EQ(kernel.cols(), n - 3);
    if (n == 3) {
      EXPECT_LT(p.cwiseAbs().maxCoeff(), 1e-12);  // no redundancy: every speed set is consistent
      continue;
    }
    EXPECT_LT(max_difference(Eigen::MatrixXd(kernel.transpose() * kernel), Eigen::MatrixXd::Identity(n - 3, n - 3)),
              1e-12);
    EXPECT_LT(max_difference(Eigen::MatrixXd(k.force_coupling() * kernel), Eigen::MatrixXd::Zero(3, n - 3)), 1e-12);
    EXPECT_LT(max_difference(Eigen::MatrixXd(kernel * kernel.transpose()), p), 1e-12);
  }
}

TEST_P(RandomLayouts, MinimumNormForcesAreOrthogonalToTheKernelAndShortest) {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> normal;
  for (const WheelLayout& layout : layouts()) {
    const Kinematics k = make(layout);
    const BodyVector a(normal(rng), normal(rng), normal(rng));
    const WheelVector f = k.forces(a);
    EXPECT_LT(max_difference(k.acceleration(f), a), 1e-12);
    if (k.force_kernel().cols() == 0) continue;
    EXPECT_LT((k.force_kernel().transpose() * f).cwiseAbs().maxCoeff(), 1e-12);
    // Adding any kernel component reaches the same acceleration with more force (§10).
    const WheelVector g = k.force_kernel().col(0) * 0.3;
    EXPECT_LT(max_difference(k.acceleration(f + g), a), 1e-12);
    EXPECT_GT((f + g).norm(), f.norm());
  }
}

TEST_P(RandomLayouts, RigidMotionsHaveNoResidualAndRoundTrip) {
  std::mt19937_64 rng(23);
  std::normal_distribution<double> normal;
  for (const WheelLayout& layout : layouts()) {
    const Kinematics k = make(layout);
    const BodyVector v = k.body_vector(normal(rng), normal(rng), 5.0 * normal(rng));
    const WheelVector m = k.wheel_speeds(v);
    EXPECT_LT(k.slip_residual_norm(m), 1e-12);
    EXPECT_LT(max_difference(k.body_velocity(m), v), 1e-12);
    EXPECT_LT(max_difference(k.consistent_speeds(m), m), 1e-12);
  }
}

TEST_P(RandomLayouts, CorrectedSpeedsAreConsistentAndClosest) {
  std::mt19937_64 rng(29);
  std::normal_distribution<double> normal;
  for (const WheelLayout& layout : layouts()) {
    const Kinematics k = make(layout);
    WheelVector m(layout.wheel_count());
    for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = normal(rng);
    const WheelVector corrected = k.consistent_speeds(m);
    EXPECT_LT(k.slip_residual_norm(corrected), 1e-12);
    // The projection is the nearest consistent vector: any other consistent D v is farther.
    const WheelVector other = corrected + k.wheel_speeds(BodyVector(0.01, -0.02, 0.03));
    EXPECT_LE((m - corrected).norm(), (m - other).norm());
    EXPECT_NEAR((m - corrected).norm(), k.slip_residual_norm(m), 1e-12);
  }
}

TEST_P(RandomLayouts, DegradedForcesAreExactlyZeroOnFailedMotors) {
  std::mt19937_64 rng(31);
  std::normal_distribution<double> normal;
  for (const WheelLayout& layout : layouts()) {
    const Kinematics k = make(layout);
    const int n = layout.wheel_count();
    for (int first = 0; first < n; ++first) {
      for (const std::vector<int>& failed : {std::vector<int>{first}, std::vector<int>{first, (first + 1) % n}}) {
        const Result<DegradedAllocation> degraded = DegradedAllocation::create(k, failed);
        ASSERT_TRUE(degraded.ok());
        const BodyVector a(normal(rng), normal(rng), normal(rng));
        const WheelVector f = degraded.value().forces(a);
        for (int index : failed) EXPECT_EQ(f(index), 0.0) << "motor " << index + 1 << " of " << n;
        // Remaining rank: n − |failed| working distinct axes, capped at 3.
        EXPECT_EQ(degraded.value().rank(), std::min(3, n - static_cast<int>(failed.size())));
        // What the allocation reaches is the achievable part of a.
        EXPECT_LT(max_difference(k.acceleration(f), degraded.value().achievable_part(a)), 1e-10);
      }
    }
  }
}

// times() stands in for Eigen's matrix–vector product in the firmware's tick: the pinned
// state hashes need the same bits, zeros' signs included, for every size a robot can have.
TEST(Times, EqualsEigensMatrixVectorProductBitForBit) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  int compared = 0;
  for (int n = 3; n <= kMaxWheels; ++n) {
    for (int cols = 1; cols <= n; ++cols) {
      for (int trial = 0; trial < 2000; ++trial) {
        WheelFromWheel a(n, cols);
        WheelVector x(cols);
        for (int j = 0; j < cols; ++j) {
          x(j) = normal(rng) * std::pow(10.0, 3.0 * normal(rng));
          for (int i = 0; i < n; ++i) a(i, j) = normal(rng);
        }
        if (trial % 5 == 0) x(trial % cols) = trial % 2 == 0 ? 0.0 : -0.0;
        if (trial % 9 == 0) a.col(trial % cols).setZero();
        const WheelVector expected = a * x;
        const WheelVector got = times(a, x);
        ASSERT_EQ(got.size(), expected.size());
        for (int i = 0; i < n; ++i) {
          EXPECT_EQ(std::bit_cast<std::uint64_t>(got(i)), std::bit_cast<std::uint64_t>(expected(i)))
              << n << "×" << cols << " row " << i;
          ++compared;
        }
      }
    }
  }
  EXPECT_GT(compared, 100000);
}

}  // namespace
}  // namespace omni::kinematics
