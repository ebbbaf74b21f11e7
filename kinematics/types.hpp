#pragma once
// Fixed-capacity Eigen types for the paper's vectors and matrices (STYLE.md §9):
// sized at run time for n = 3 … 8 wheels, stored inline, so nothing here allocates.

#include <bitset>

#include <Eigen/Core>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace omni::kinematics {

/// Fewest wheels that can drive a robot omnidirectionally (paper §4).
inline constexpr int kMinWheels = 3;
/// Most wheels a layout may have; the capacity of every per-wheel type.
inline constexpr int kMaxWheels = 8;

/// One value per wheel, wheel i at index i − 1: tangential wheel speeds [m/s] at the
/// rim (m in the paper) or traction forces [N] along each wheel's drive direction (f).
using WheelVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxWheels, 1>;

/// A body quantity in robot frame R, in the paper's scaled form:
/// velocity (vx [m/s], vy [m/s], R·ω [m/s]) or acceleration (ax, ay, R·ω̇) [m/s²].
/// R is the layout's contact radius; the third entry is a rim speed, not an angle rate.
using BodyVector = Eigen::Vector3d;

/// n × 3: maps a BodyVector to a WheelVector (D).
using WheelFromBody = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, kMaxWheels, 3>;
/// 3 × n: maps a WheelVector to a BodyVector (D⁺, C_α).
using BodyFromWheel = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxWheels>;
/// n × n: maps a WheelVector to a WheelVector (D C_α, I − D D⁺).
using WheelFromWheel =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxWheels, kMaxWheels>;
/// a · x for an n × k wheel matrix: the sums taken term by term in column order, as
/// Eigen's matrix–vector kernel takes them (the same bits), without the kernel's call and
/// blocking, which for a 4 × 4 product cost more than the product. Two rows at a time in
/// SSE2 (x86-64's baseline; each lane its row's sum, in the same order), so the result is
/// stored as the 128-bit packets Eigen's next operation loads — a packet load of two
/// values just stored one by one waits for both stores to reach the cache. Tick-safe.
inline WheelVector times(const WheelFromWheel& a, const WheelVector& x) {
  const Eigen::Index rows = a.rows();
  WheelVector result(rows);
  Eigen::Index i = 0;
#if defined(__SSE2__)
  for (; i + 2 <= rows; i += 2) {
    __m128d sum = _mm_setzero_pd();
    for (Eigen::Index j = 0; j < a.cols(); ++j) {
      sum = _mm_add_pd(sum, _mm_mul_pd(_mm_loadu_pd(&a.coeffRef(i, j)), _mm_set1_pd(x(j))));
    }
    _mm_storeu_pd(&result.coeffRef(i), sum);
  }
#endif
  for (; i < rows; ++i) {
    double sum = 0.0;
    for (Eigen::Index j = 0; j < a.cols(); ++j) sum += a(i, j) * x(j);
    result(i) = sum;
  }
  return result;
}

/// n × k with orthonormal columns, k ≤ n: a basis of a subspace of wheel space.
using WheelBasis = WheelFromWheel;
/// 3 × k with orthonormal columns, k ≤ 3: a basis of a subspace of body space.
using BodyBasis = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 3>;

/// A set of wheels by index (bit i ⇔ wheel i + 1), e.g. the failed motors.
using WheelMask = std::bitset<kMaxWheels>;

}  // namespace omni::kinematics
