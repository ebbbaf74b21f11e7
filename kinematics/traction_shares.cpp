#include "kinematics/traction_shares.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Cholesky>

namespace omni::kinematics {
namespace {

using Shares = std::array<double, kMaxWheels>;
// Small dynamic matrices and vectors stored inline (at most 8 × 8): nothing allocates.
using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxWheels, kMaxWheels>;
using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxWheels, 1>;

// The largest |aᵢ + t bᵢ| over the n wheels; once it reaches `enough` the rest is not
// looked at (the value returned is then ≥ enough, not the largest).
double worst_at(const Shares& a, const Shares& b, int n, double t, double enough = INFINITY) {
  double w = 0.0;
  for (int i = 0; i < n && w < enough; ++i) {
    w = std::max(w, std::abs(a[static_cast<std::size_t>(i)] + t * b[static_cast<std::size_t>(i)]));
  }
  return w;
}

// The exact minimiser of g(t) = maxᵢ |aᵢ + t bᵢ|: convex and piecewise linear, so its
// minimum lies where two of the lines ±(aᵢ + t bᵢ) cross (or where one is 0) — a handful
// of candidates, each checked exactly. 0 when nothing beats t = 0.
double line_minimum(const Shares& a, const Shares& b, int n) {
  double best_t = 0.0;
  double best = worst_at(a, b, n, 0.0);
  auto consider = [&](double t) {
    if (!std::isfinite(t)) return;
    const double w = worst_at(a, b, n, t, best);  // only a better one matters
    if (w < best) {
      best = w;
      best_t = t;
    }
  };
  for (int i = 0; i < n; ++i) {
    const double ai = a[static_cast<std::size_t>(i)];
    const double bi = b[static_cast<std::size_t>(i)];
    if (std::abs(bi) > 1e-12) consider(-ai / bi);
    for (int j = i + 1; j < n; ++j) {
      const double aj = a[static_cast<std::size_t>(j)];
      const double bj = b[static_cast<std::size_t>(j)];
      if (std::abs(bi - bj) > 1e-12) consider((aj - ai) / (bi - bj));
      if (std::abs(bi + bj) > 1e-12) consider(-(ai + aj) / (bi + bj));
    }
  }
  return best_t;
}

// Moves `forces` to the minimum of the worst share along kernel direction `d` (wheel space).
void search_along(const WheelVector& d, const WheelVector& limits, WheelVector& forces) {
  const int n = static_cast<int>(forces.size());
  Shares a{};
  Shares b{};
  for (int i = 0; i < n; ++i) {
    a[static_cast<std::size_t>(i)] = forces(i) / limits(i);
    b[static_cast<std::size_t>(i)] = d(i) / limits(i);
  }
  const double t = line_minimum(a, b, n);
  if (t != 0.0) forces += t * d;
}

// With two kernel dimensions or more, searching one coordinate at a time can stop where
// two wheels share the largest share and each coordinate alone would raise one of them
// (the 5-wheel robot braking: wheels 1 and 3 carried it all). From such a point the
// direction that lowers every largest share at once is found among the kernel directions
// d with σᵢ (K d)ᵢ / Lᵢ = −1 for a subset of the wheels at the largest share (σᵢ its sign)
// — least-norm, and checked against the others; none means the point is the minimum.
// Returns false at the minimum.
bool descend(const WheelBasis& kernel, const WheelVector& limits, WheelVector& forces) {
  const int n = static_cast<int>(forces.size());
  const int k = static_cast<int>(kernel.cols());
  double worst = 0.0;
  for (int i = 0; i < n; ++i) worst = std::max(worst, std::abs(forces(i)) / limits(i));
  if (worst <= 0.0) return false;
  std::array<int, kMaxWheels> active{};
  int count = 0;
  for (int i = 0; i < n; ++i) {
    if (std::abs(forces(i)) / limits(i) >= worst * (1.0 - 1e-9)) active[static_cast<std::size_t>(count++)] = i;
  }
  // Each active wheel's gradient in kernel coordinates: σᵢ Kᵢ / Lᵢ.
  Small gradients(count, k);
  for (int r = 0; r < count; ++r) {
    const int i = active[static_cast<std::size_t>(r)];
    gradients.row(r) = (forces(i) >= 0.0 ? 1.0 : -1.0) * kernel.row(i) / limits(i);
  }
  // Larger subsets first: a direction that lowers all of them is the best news.
  for (int size = std::min(count, k); size >= 1; --size) {
    for (unsigned subset = 1; subset < (1u << count); ++subset) {
      if (__builtin_popcount(subset) != size) continue;
      Small g(size, k);
      int row = 0;
      for (int r = 0; r < count; ++r) {
        if ((subset >> r) & 1u) g.row(row++) = gradients.row(r);
      }
      // Least-norm d with g d = −1: d = gᵀ λ, (g gᵀ) λ = −1.
      const Small gram = g * g.transpose();
      const Eigen::LDLT<Small> solver(gram);
      if (solver.info() != Eigen::Success || !solver.isPositive()) continue;
      const SmallVector lambda = solver.solve(-SmallVector::Ones(size));
      const SmallVector d = g.transpose() * lambda;
      if (!d.allFinite() || d.norm() < 1e-12) continue;
      // It must lower every wheel at the largest share, not only those of the subset.
      bool lowers_all = true;
      for (int r = 0; r < count && lowers_all; ++r) lowers_all = gradients.row(r).dot(d) < -1e-9 * d.norm() * gradients.row(r).norm();
      if (!lowers_all) continue;
      const WheelVector before = forces;
      search_along(kernel * d, limits, forces);
      return forces != before;
    }
  }
  return false;
}

}  // namespace

void even_out_shares(const WheelBasis& kernel, const WheelVector& limits, WheelVector& forces) {
  // Minimises max |fᵢ + (K t)ᵢ| / Lᵢ over t: one kernel coordinate at a time (two rounds;
  // exact with one kernel dimension), then, with more, down the directions that lower
  // every largest share at once until none does.
  const int rounds = kernel.cols() < 2 ? 1 : 2;  // one kernel dimension: the first search is exact
  for (int round = 0; round < rounds; ++round) {
    for (int c = 0; c < kernel.cols(); ++c) search_along(kernel.col(c), limits, forces);
  }
  if (kernel.cols() < 2) return;
  constexpr int kMaxDescents = 3 * kMaxWheels;
  for (int step = 0; step < kMaxDescents && descend(kernel, limits, forces); ++step) {
  }
}

}  // namespace omni::kinematics
