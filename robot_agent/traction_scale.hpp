#pragma once
// The firmware's traction limit (§7), one evaluation: the largest factor ≤ 1 by which the
// wheel forces can be scaled so that no wheel asks for more than its usable grip, the
// grip following the loads that an acceleration shifts onto the wheels. The firmware's
// consistent scale asks for this up to six times a tick (Controller::control).
// Allocation-free; for 4 wheels on a processor with AVX in 256-bit vectors, bit for bit
// the portable answer.

#include <algorithm>
#include <array>

#include "kinematics/types.hpp"

namespace omni::agent {

/// Wheel loads [N] from (M g, −M h a_x, −M h a_y): the minimum-norm statics, row by row —
/// the weight's part of each row worked out once, the sums in the order a product takes them.
struct LoadRows {
  std::array<double, kinematics::kMaxWheels> weight{};  // Lᵢ₀ M g
  std::array<double, kinematics::kMaxWheels> x{};       // Lᵢ₁
  std::array<double, kinematics::kMaxWheels> y{};       // Lᵢ₂
  double at(int i, double moment_x, double moment_y) const {
    const auto w = static_cast<std::size_t>(i);
    return weight[w] + x[w] * moment_x + y[w] * moment_y;
  }
};

/// A wheel's critical force (§7) on a floor of friction μ at normal load `load_n`: μ·N,
/// none under a negative load.
inline double critical_force_by_load(double friction, double load_n) { return friction * std::max(load_n, 0.0); }

/// What one tick's traction limit is worked out from.
struct GripModel {
  int wheels = 0;
  const LoadRows* loads = nullptr;
  /// While a wheel is isolated as slipping and may carry no load: the loads without it,
  /// the lesser of the two counting (nullptr: none).
  const LoadRows* loads_without = nullptr;
  /// The carpet's μ, the critical force μ·max(N, 0) (> 0), or a fixed critical force [N].
  bool by_load = true;
  double friction = 0.0;
  double critical_force_n = 0.0;
  double grip_factor = 0.0;  ///< the traction margin times the floor's estimated grip
  const std::array<double, kinematics::kMaxWheels>* grip_scale = nullptr;  ///< per wheel (less on a slipping one)
};

/// Wheel i's usable grip [N] at the tilting moments (moment_x, moment_y) [N·m]:
/// grip_factor · critical · grip_scaleᵢ.
double grip_limit(const GripModel& model, int i, double moment_x, double moment_y);

/// min(1, minᵢ limitᵢ / |fᵢ|) over the wheels with fᵢ ≠ 0 and |fᵢ| above their limit,
/// taken in wheel order. For 4 wheels with AVX: traction_scale_4_avx.
double traction_scale(const GripModel& model, const kinematics::WheelVector& forces, double moment_x,
                      double moment_y);

/// The portable form, any wheel count.
double traction_scale_portable(const GripModel& model, const kinematics::WheelVector& forces, double moment_x,
                               double moment_y);

/// 4 wheels, on 256-bit vectors: the same IEEE operations, the minimum taken in the same
/// order. Only where cpu_has_avx().
double traction_scale_4_avx(const GripModel& model, const kinematics::WheelVector& forces, double moment_x,
                            double moment_y);

}  // namespace omni::agent
