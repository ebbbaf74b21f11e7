#pragma once
// The exact line search of even_out_shares (traction_shares.cpp): where along one kernel
// direction the largest share of a wheel's grip is smallest. Tick code; allocation-free.

#include <array>

#include "kinematics/types.hpp"

namespace omni::kinematics::detail {

/// aᵢ and bᵢ of the first n wheels; the rest unused.
using Shares = std::array<double, kMaxWheels>;

/// The t that minimises g(t) = maxᵢ |aᵢ + t bᵢ| over the first n wheels (n ≥ 1), exactly:
/// g is convex and piecewise linear, so its minimum lies where two of the lines
/// ±(aᵢ + t bᵢ) cross or where one is 0 — n + n (n − 1) candidates, each checked in full.
/// 0 when none beats t = 0; of equal candidates the first in the order: each wheel's
/// zero, then its crossings with the later wheels (difference, then sum).
/// For 4 wheels on a processor with AVX, line_minimum_4_avx; otherwise the portable form.
double line_minimum(const Shares& a, const Shares& b, int n);

/// The portable form (SSE2), any n.
double line_minimum_portable(const Shares& a, const Shares& b, int n);

/// n = 4 on 256-bit vectors: the same IEEE operations on every candidate in the same
/// order, so bit for bit line_minimum_portable's answer. Only where cpu_has_avx().
double line_minimum_4_avx(const Shares& a, const Shares& b);

/// line_minimum_4_avx of aᵢ = forcesᵢ / limitsᵢ and bᵢ = directionᵢ / limitsᵢ (4 each),
/// the divisions on vectors too: the evening-out's step along one kernel direction.
double share_line_minimum_4_avx(const double* forces, const double* direction, const double* limits);

}  // namespace omni::kinematics::detail
