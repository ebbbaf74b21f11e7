#include "robot_agent/traction_scale.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include <immintrin.h>

#include "core/avx.hpp"
#include "core/cpu.hpp"

namespace omni::agent {
namespace {

// weight + x·moment_x + y·moment_y for wheels 0–3, left to right, as LoadRows::at.
OMNI_AVX_INLINE __m256d loads_of(const LoadRows& rows, __m256d mx, __m256d my) {
  return _mm256_add_pd(_mm256_add_pd(_mm256_loadu_pd(rows.weight.data()), _mm256_mul_pd(_mm256_loadu_pd(rows.x.data()), mx)),
                       _mm256_mul_pd(_mm256_loadu_pd(rows.y.data()), my));
}

}  // namespace

double grip_limit(const GripModel& model, int i, double moment_x, double moment_y) {
  double critical = model.critical_force_n;
  if (model.by_load) {
    double load = model.loads->at(i, moment_x, moment_y);
    if (model.loads_without != nullptr) load = std::min(load, model.loads_without->at(i, moment_x, moment_y));
    critical = critical_force_by_load(model.friction, load);
  }
  return model.grip_factor * critical * (*model.grip_scale)[static_cast<std::size_t>(i)];
}

double traction_scale_portable(const GripModel& model, const kinematics::WheelVector& forces, double moment_x,
                               double moment_y) {
  double result = 1.0;
  for (int i = 0; i < model.wheels; ++i) {
    if (forces(i) == 0.0) continue;
    const double limit = grip_limit(model, i, moment_x, moment_y);
    if (std::abs(forces(i)) > limit) result = std::min(result, limit / std::abs(forces(i)));
  }
  return result;
}

__attribute__((target("avx"))) double traction_scale_4_avx(const GripModel& model, const kinematics::WheelVector& forces,
                                                          double moment_x, double moment_y) {
  const __m256d mx = _mm256_set1_pd(moment_x);
  const __m256d my = _mm256_set1_pd(moment_y);
  __m256d critical = _mm256_set1_pd(model.critical_force_n);
  if (model.by_load) {
    __m256d load = loads_of(*model.loads, mx, my);
    // std::min(load, other) is (other < load ? other : load): vminpd(other, load).
    if (model.loads_without != nullptr) load = _mm256_min_pd(loads_of(*model.loads_without, mx, my), load);
    // std::max(load, 0.0) is (load < 0 ? 0 : load): vmaxpd(0, load), −0 kept as the library keeps it.
    critical = _mm256_mul_pd(_mm256_set1_pd(model.friction), _mm256_max_pd(_mm256_setzero_pd(), load));
  }
  const __m256d limit =
      _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(model.grip_factor), critical), _mm256_loadu_pd(model.grip_scale->data()));
  // The tick has just written the forces as Eigen packets.
  const __m256d force = avx::load_halves(forces.data());
  const __m256d magnitude = _mm256_andnot_pd(_mm256_set1_pd(-0.0), force);
  const __m256d ratio = _mm256_div_pd(limit, magnitude);
  // fᵢ ≠ 0 and |fᵢ| > limitᵢ (both false for NaN, as in the portable form).
  const int over = _mm256_movemask_pd(_mm256_and_pd(_mm256_cmp_pd(force, _mm256_setzero_pd(), _CMP_NEQ_UQ),
                                                    _mm256_cmp_pd(magnitude, limit, _CMP_GT_OQ)));
  if (over == 0) return 1.0;
  alignas(32) double ratios[4];
  _mm256_store_pd(ratios, ratio);
  double result = 1.0;
  for (int i = 0; i < 4; ++i) {
    if ((over >> i) & 1) result = std::min(result, ratios[i]);
  }
  return result;
}

double traction_scale(const GripModel& model, const kinematics::WheelVector& forces, double moment_x,
                      double moment_y) {
  if (model.wheels == 4 && cpu_has_avx()) return traction_scale_4_avx(model, forces, moment_x, moment_y);
  return traction_scale_portable(model, forces, moment_x, moment_y);
}

}  // namespace omni::agent
