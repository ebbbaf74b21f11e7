#include "kinematics/traction_shares.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace omni::kinematics {

void even_out_shares(const WheelBasis& kernel, const WheelVector& limits, WheelVector& forces) {
  // Minimises max |fᵢ + (K t)ᵢ| / Lᵢ over t, one kernel coordinate at a time (two rounds).
  // Along one coordinate c it is g(t) = maxᵢ |aᵢ + t bᵢ| with aᵢ = fᵢ/Lᵢ, bᵢ = Kᵢc/Lᵢ:
  // convex and piecewise linear, so its minimum lies where two of the lines |aᵢ + t bᵢ|
  // cross (or where one is 0) — a handful of candidates, each checked exactly.
  const int n = static_cast<int>(forces.size());
  std::array<double, kMaxWheels> a{};
  std::array<double, kMaxWheels> b{};
  auto worst_at = [&](double t) {
    double w = 0.0;
    for (int i = 0; i < n; ++i) w = std::max(w, std::abs(a[static_cast<std::size_t>(i)] + t * b[static_cast<std::size_t>(i)]));
    return w;
  };
  for (int round = 0; round < 2; ++round) {
    for (int c = 0; c < kernel.cols(); ++c) {
      for (int i = 0; i < n; ++i) {
        a[static_cast<std::size_t>(i)] = forces(i) / limits(i);
        b[static_cast<std::size_t>(i)] = kernel(i, c) / limits(i);
      }
      double best_t = 0.0;
      double best = worst_at(0.0);
      auto consider = [&](double t) {
        if (!std::isfinite(t)) return;
        const double w = worst_at(t);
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
      if (best_t != 0.0) forces += best_t * kernel.col(c);
    }
  }
}

}  // namespace omni::kinematics
