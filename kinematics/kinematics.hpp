#pragma once
// The paper's coupling matrices for one wheel layout, computed once (STYLE.md §9):
// D, D⁺, C_α, C_α⁺, D C_α, the consistency projector I − D D⁺ and the kernel of C_α.
// The per-tick functions below are the robot firmware's inner loop: they must not
// allocate or throw, and they don't.

#include "core/result.hpp"
#include "kinematics/types.hpp"
#include "kinematics/wheel_layout.hpp"

namespace omni::kinematics {

/// Coupling matrices of a validated WheelLayout. Immutable, cheap to copy (inline storage).
class Kinematics {
 public:
  /// Validates the layout and computes every matrix once (SVD; may allocate).
  /// Errors: any WheelLayout::validate() error, or a layout too ill-conditioned to
  /// invert reliably (the message names the singular values).
  static Result<Kinematics> create(const WheelLayout& layout);

  const WheelLayout& layout() const { return layout_; }
  int wheel_count() const { return wheel_count_; }

  /// D, n × 3, row i = (−sin θᵢ, cos θᵢ, 1): wheel rim speeds [m/s] from (vx, vy, Rω) (§3, §4).
  const WheelFromBody& velocity_coupling() const { return d_; }
  /// D⁺, 3 × n, the Moore–Penrose pseudoinverse of D (via SVD, §4).
  const BodyFromWheel& velocity_coupling_pinv() const { return d_pinv_; }
  /// C_α, 3 × n, (1/M)·rows (−sin θᵢ), (cos θᵢ), (1/α): (ax, ay, Rω̇) [m/s²] from forces [N] (§2, §4).
  const BodyFromWheel& force_coupling() const { return c_; }
  /// C_α⁺, n × 3: minimum-norm wheel forces [N] for an acceleration (§4, §10).
  const WheelFromBody& force_coupling_pinv() const { return c_pinv_; }
  /// D C_α, n × n: wheel rim-speed increments per unit time [m/s²] from forces [N] (§3, §6).
  const WheelFromWheel& speed_increment_coupling() const { return dc_; }
  /// P = I − D D⁺, n × n, symmetric and idempotent: P m = 0 iff wheel speeds m are
  /// consistent with some rigid-body motion (§9). Zero for n = 3.
  const WheelFromWheel& consistency_projector() const { return projector_; }
  /// Orthonormal basis of ker C_α, n × (n − 3): force combinations that do not accelerate
  /// the robot (§10). It spans the same subspace as P. Each column's first entry of
  /// magnitude above 1e-9 is positive, so the basis is reproducible. For n − 3 ≥ 2 the
  /// basis is one of many; the subspace is what is meaningful.
  const WheelBasis& force_kernel() const { return kernel_; }

  /// (vx, vy, R·ω) from a twist in frame R: vx, vy [m/s], ω [rad/s]. Tick-safe.
  BodyVector body_vector(double vx_mps, double vy_mps, double omega_radps) const {
    return {vx_mps, vy_mps, layout_.contact_radius_m * omega_radps};
  }
  /// ω [rad/s] from the third entry of a BodyVector. Tick-safe.
  double omega_radps(const BodyVector& body) const { return body.z() / layout_.contact_radius_m; }

  /// m = D v: wheel rim speeds [m/s] for a body velocity. Tick-safe.
  WheelVector wheel_speeds(const BodyVector& v_robot) const { return d_ * v_robot; }
  /// v = D⁺ m: least-squares body velocity for measured rim speeds [m/s]. Tick-safe.
  BodyVector body_velocity(const WheelVector& wheel_speeds_mps) const { return d_pinv_ * wheel_speeds_mps; }
  /// a = C_α f: body acceleration for wheel forces [N]. Tick-safe.
  BodyVector acceleration(const WheelVector& forces_n) const { return c_ * forces_n; }
  /// f = C_α⁺ a: minimum-norm wheel forces [N] for a body acceleration. Tick-safe.
  WheelVector forces(const BodyVector& a_robot) const { return c_pinv_ * a_robot; }
  /// P m: the slip residual [m/s], the part of m no rigid motion explains (§9). Tick-safe.
  WheelVector slip_residual(const WheelVector& wheel_speeds_mps) const { return times(projector_, wheel_speeds_mps); }
  /// ‖P m‖ [m/s]. Tick-safe.
  double slip_residual_norm(const WheelVector& wheel_speeds_mps) const {
    return slip_residual(wheel_speeds_mps).norm();
  }
  /// m − P m = D D⁺ m: m projected onto the consistent subspace (§10). Tick-safe.
  WheelVector consistent_speeds(const WheelVector& wheel_speeds_mps) const {
    return wheel_speeds_mps - slip_residual(wheel_speeds_mps);
  }

 private:
  Kinematics() = default;

  WheelLayout layout_;
  int wheel_count_ = 0;
  WheelFromBody d_;
  BodyFromWheel d_pinv_;
  BodyFromWheel c_;
  WheelFromBody c_pinv_;
  WheelFromWheel dc_;
  WheelFromWheel projector_;
  WheelBasis kernel_;
};

}  // namespace omni::kinematics
