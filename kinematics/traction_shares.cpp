#include "kinematics/traction_shares.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Cholesky>

#include "core/cpu.hpp"
#include "kinematics/detail/line_minimum.hpp"

namespace omni::kinematics {
namespace {

using detail::Shares;
// Small dynamic matrices and vectors stored inline (at most 8 × 8): nothing allocates.
using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxWheels, kMaxWheels>;
using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxWheels, 1>;

// Moves `forces` to the minimum of the worst share along kernel direction `direction`
// (wheel space, one entry per wheel: a kernel column read in place, not copied).
void search_along(const double* direction, const WheelVector& limits, WheelVector& forces) {
  const int n = static_cast<int>(forces.size());
  const Eigen::Map<const WheelVector> d(direction, n);
  if (n == 4 && cpu_has_avx()) {
    // BM_EvenOutShares/4 on this project's 2-core machine: 45 ns, against 68 ns portable.
    const double t = detail::share_line_minimum_4_avx(forces.data(), direction, limits.data());
    if (t != 0.0) forces += t * d;
    return;
  }
  Shares a{};
  Shares b{};
  for (int i = 0; i < n; ++i) {
    a[static_cast<std::size_t>(i)] = forces(i) / limits(i);
    b[static_cast<std::size_t>(i)] = d(i) / limits(i);
  }
  const double t = detail::line_minimum(a, b, n);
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
      const WheelVector direction = kernel * d;
      search_along(direction.data(), limits, forces);
      return forces != before;
    }
  }
  return false;
}

// Two kernel dimensions or more (5 wheels and up): the minimum as a linear programme,
//   min s  over (t, s)  with  σ (fᵢ + (K t)ᵢ) / Lᵢ ≤ s  for every wheel i and σ = ±1,
// solved exactly by the simplex method on its dual: over the 2n signed rows j = (i, σ),
// with gⱼ = σ Kᵢ / Lᵢ and cⱼ = σ fᵢ / Lᵢ,
//   max Σ yⱼ cⱼ  with  Σ yⱼ gⱼ = 0,  Σ yⱼ = 1,  y ≥ 0
// — the worst share is the largest mix of signed shares whose gradients cancel. Always
// feasible (a wheel's two rows, half each) and bounded (by the largest share). The
// optimal basis's multipliers (p, q) are the primal solution: t = −p, s = q. A handful of
// pivots on a tableau of at most 8 rows and 32 columns, where the search one coordinate
// at a time with descents took tens of microseconds on 8 wheels. False if it did not
// finish (then the forces are left alone).
class DualSimplex {
 public:
  static constexpr int kRows = kMaxWheels - 2;              // k + 1 ≤ n − 2
  static constexpr int kColumns = 2 * kMaxWheels + kRows;   // signed rows, then artificials
  static constexpr double kTolerance = 1e-12;

  bool solve(const WheelBasis& kernel, const WheelVector& limits, WheelVector& forces) {
    n_ = static_cast<int>(forces.size());
    k_ = static_cast<int>(kernel.cols());
    m_ = k_ + 1;
    structural_ = 2 * n_;
    columns_ = structural_ + m_;
    if (m_ > kRows) return false;
    // The rows: Σ yⱼ gⱼ = 0 (k of them), then Σ yⱼ = 1; an artificial per row.
    for (int r = 0; r < m_; ++r) {
      for (int c = 0; c < columns_; ++c) tableau_[r][c] = 0.0;
      rhs_[r] = r == k_ ? 1.0 : 0.0;
      tableau_[r][structural_ + r] = 1.0;
      basis_[r] = structural_ + r;
    }
    for (int i = 0; i < n_; ++i) {
      for (int sign = 0; sign < 2; ++sign) {
        const int j = 2 * i + sign;
        const double sigma = sign == 0 ? 1.0 : -1.0;
        for (int r = 0; r < k_; ++r) tableau_[r][j] = sigma * kernel(i, r) / limits(i);
        tableau_[k_][j] = 1.0;
        cost_[j] = sigma * forces(i) / limits(i);
      }
    }
    // Phase 1: no artificial left (max −Σ artificials); phase 2: the worst share.
    for (int j = 0; j < columns_; ++j) phase_cost_[j] = j >= structural_ ? -1.0 : 0.0;
    if (!pivot_to_optimum(columns_)) return false;
    for (int r = 0; r < m_; ++r) {
      if (basis_[r] >= structural_ && rhs_[r] > 1e-9) return false;  // cannot happen: feasible
    }
    for (int j = 0; j < columns_; ++j) phase_cost_[j] = j < structural_ ? cost_[j] : 0.0;
    if (!pivot_to_optimum(structural_)) return false;
    // Multipliers π = c_Bᵀ B⁻¹, B⁻¹ being the artificial columns of the tableau.
    SmallVector t(k_);
    for (int r = 0; r < k_; ++r) {
      double pi = 0.0;
      for (int row = 0; row < m_; ++row) pi += phase_cost_[basis_[row]] * tableau_[row][structural_ + r];
      t(r) = -pi;
    }
    if (!t.allFinite()) return false;
    forces += kernel * t;
    return true;
  }

 private:
  // Bland's rule (the lowest index enters, ties leave by the lowest basic index): no
  // cycling, whatever the degeneracy (the right-hand side is mostly 0). Columns from
  // `entering_below` on never enter.
  bool pivot_to_optimum(int entering_below) {
    for (int iteration = 0; iteration < 16 * kColumns; ++iteration) {
      int entering = -1;
      for (int j = 0; j < entering_below && entering < 0; ++j) {
        if (in_basis(j)) continue;
        double reduced = phase_cost_[j];
        for (int r = 0; r < m_; ++r) reduced -= phase_cost_[basis_[r]] * tableau_[r][j];
        if (reduced > kTolerance) entering = j;
      }
      if (entering < 0) return true;
      int leaving = -1;
      double best_ratio = 0.0;
      for (int r = 0; r < m_; ++r) {
        if (tableau_[r][entering] <= kTolerance) continue;
        const double ratio = rhs_[r] / tableau_[r][entering];
        if (leaving < 0 || ratio < best_ratio - kTolerance ||
            (ratio <= best_ratio + kTolerance && basis_[r] < basis_[leaving])) {
          leaving = r;
          best_ratio = ratio;
        }
      }
      if (leaving < 0) return false;  // unbounded: cannot happen (Σ y = 1, y ≥ 0)
      pivot(leaving, entering);
    }
    return false;
  }

  bool in_basis(int column) const {
    for (int r = 0; r < m_; ++r) {
      if (basis_[r] == column) return true;
    }
    return false;
  }

  void pivot(int row, int column) {
    const double p = tableau_[row][column];
    for (int c = 0; c < columns_; ++c) tableau_[row][c] /= p;
    rhs_[row] /= p;
    for (int r = 0; r < m_; ++r) {
      if (r == row) continue;
      const double factor = tableau_[r][column];
      if (factor == 0.0) continue;
      for (int c = 0; c < columns_; ++c) tableau_[r][c] -= factor * tableau_[row][c];
      rhs_[r] -= factor * rhs_[row];
    }
    basis_[row] = column;
  }

  int n_ = 0, k_ = 0, m_ = 0, structural_ = 0, columns_ = 0;
  double tableau_[kRows][kColumns];
  double rhs_[kRows];
  int basis_[kRows];
  double cost_[kColumns];
  double phase_cost_[kColumns];
};

}  // namespace

void even_out_shares(const WheelBasis& kernel, const WheelVector& limits, WheelVector& forces) {
  // Minimises max |fᵢ + (K t)ᵢ| / Lᵢ over t: with one kernel dimension (every 4-wheel
  // robot) by the exact line search, with more by the linear programme.
  if (kernel.cols() == 1) {
    search_along(kernel.col(0).data(), limits, forces);  // one kernel dimension: exact
    return;
  }
  if (kernel.cols() == 0) return;
  DualSimplex simplex;
  if (simplex.solve(kernel, limits, forces)) return;
  // Not expected: the search one coordinate at a time, then the descents.
  for (int round = 0; round < 2; ++round) {
    for (int c = 0; c < kernel.cols(); ++c) search_along(kernel.col(c).data(), limits, forces);
  }
  constexpr int kMaxDescents = 3 * kMaxWheels;
  for (int step = 0; step < kMaxDescents && descend(kernel, limits, forces); ++step) {
  }
}

}  // namespace omni::kinematics
