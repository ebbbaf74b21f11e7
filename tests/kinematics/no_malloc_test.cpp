// STYLE.md §9/§12: the per-tick functions must not allocate. This executable is built
// with EIGEN_RUNTIME_NO_MALLOC, so any heap allocation by Eigen while allocation is
// switched off aborts the test.

#ifndef EIGEN_RUNTIME_NO_MALLOC
#error "build this test with EIGEN_RUNTIME_NO_MALLOC"
#endif

#include <gtest/gtest.h>

#include "kinematics/degraded_allocation.hpp"
#include "kinematics/kinematics.hpp"
#include "kinematics/traction_shares.hpp"
#include "tests/kinematics/test_support.hpp"

namespace omni::kinematics {
namespace {

class NoMallocScope {
 public:
  NoMallocScope() { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoMallocScope() { Eigen::internal::set_is_malloc_allowed(true); }
};

TEST(KinematicsTick, AllocatesNothingForAnyWheelCount) {
  for (int n = kMinWheels; n <= kMaxWheels; ++n) {
    const Kinematics k = testing::make(regular_layout(n, 0.3));
    const int failed[] = {0};
    const Result<DegradedAllocation> degraded = DegradedAllocation::create(k, failed);
    ASSERT_TRUE(degraded.ok());
    double sink = 0.0;
    {
      const NoMallocScope no_malloc;
      const BodyVector v = k.body_vector(0.5, 1.0, 2.0);
      WheelVector m = k.wheel_speeds(v);
      m(0) += 0.1;  // a slipping wheel
      const BodyVector estimate = k.body_velocity(m);
      const WheelVector residual = k.slip_residual(m);
      const WheelVector corrected = k.consistent_speeds(m);
      const WheelVector forces = k.forces(estimate);
      const WheelVector degraded_forces = degraded.value().forces(estimate);
      const BodyVector achievable = degraded.value().achievable_part(v);
      WheelVector evened = forces;
      WheelVector limits = WheelVector::Constant(n, 1.0);
      limits(0) = 0.2;  // one wheel with little grip: the kernel forces have work to do
      even_out_shares(k.force_kernel(), limits, evened);
      sink = evened.sum() + k.slip_residual_norm(m) + residual.sum() + corrected.sum() + forces.sum() + degraded_forces.sum() +
             achievable.sum() + k.acceleration(forces).sum();
    }
    EXPECT_TRUE(std::isfinite(sink));
  }
}

TEST(KinematicsTick, TheGuardReallyCatchesAllocation) {
  // The scope above is only evidence if a heap allocation inside it would be caught.
  const NoMallocScope no_malloc;
  EXPECT_DEATH({ Eigen::VectorXd heap(100); heap.setZero(); }, "");
}

}  // namespace
}  // namespace omni::kinematics
