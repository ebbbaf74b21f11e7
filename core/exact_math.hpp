#pragma once
// Shortcuts for a few <cmath> calls in the per-step paths, each with exactly the library's
// answer (the pinned state hashes depend on it, bit for bit), and cheaper where the answer
// is plain: the library decides only the cases near its edges. Standard library only.

#include <cmath>
#include <cstdint>

namespace omni {

/// std::llround(x) (halves away from zero): inline below 2⁵², where the truncation and
/// the fraction left are exact; the library call above (and for NaN).
inline std::int64_t llround_exact(double x) {
  if (!(std::abs(x) < 4503599627370496.0)) return std::llround(x);
  const auto whole = static_cast<std::int64_t>(x);  // towards zero
  const double fraction = x - static_cast<double>(whole);
  // Without a branch: which way a count or a duty rounds changes from step to step.
  return whole + static_cast<std::int64_t>(fraction >= 0.5) - static_cast<std::int64_t>(fraction <= -0.5);
}

/// std::remainder(x, y) for y > 0 (finite): x itself within ±y/2, x ∓ y within ±3y/2
/// (both exact: Sterbenz), the library call elsewhere, at the ties and for NaN or ∞.
/// A zero keeps x's sign, as the library's does.
inline double remainder_exact(double x, double y) {
  const double half = 0.5 * y;
  if (std::abs(x) <= half) return x;
  if (x > 0.0 && x < 2.0 * y) {
    const double r = x - y;
    if (r < half) return r;
  } else if (x < 0.0 && x > -2.0 * y) {
    const double r = -((-x) - y);  // −0 where x = −y
    if (r > -half) return r;
  }
  return std::remainder(x, y);
}

namespace detail {
/// Where std::hypot(x, y) lies against `limit`, as far as the squares tell: +1 above, −1
/// below where they decide by 10⁻¹² relative (far above the rounding of either), 0 near
/// the edge and for a NaN (std::hypot decides those). An overflow of the squares decides as
/// std::hypot does (both infinite). `limit` > 0 and normal, its square too.
inline int hypot_side(double x, double y, double limit) {
  const double squares = x * x + y * y;
  const double limit_squared = limit * limit;
  if (squares > limit_squared * (1.0 + 1e-12)) return 1;
  if (squares < limit_squared * (1.0 - 1e-12)) return -1;
  return 0;
}
}  // namespace detail

/// std::hypot(x, y) > limit, as std::hypot decides it (detail::hypot_side).
inline bool hypot_above(double x, double y, double limit) {
  const int side = detail::hypot_side(x, y, limit);
  return side != 0 ? side > 0 : std::hypot(x, y) > limit;
}

/// std::hypot(x, y) < limit, likewise.
inline bool hypot_below(double x, double y, double limit) {
  const int side = detail::hypot_side(x, y, limit);
  return side != 0 ? side < 0 : std::hypot(x, y) < limit;
}

}  // namespace omni
