// solve_traction for four robots at once on 256-bit vectors: one robot per lane, each
// lane's arithmetic the very operations solve_lanes (wheel_model.cpp) does for that robot
// alone, in the same order — AVX has no fused multiply-add, so each product and sum is
// rounded on its own — and every robot ends bit for bit where it would alone. Where the
// lanes part (one robot's drive constraints within friction, another's not) both paths
// run and each lane keeps its own by a blend, never by adding zero (which would turn −0
// into +0). Only the vector arithmetic is compiled for AVX; it runs only where
// cpu_has_avx() (wheel_model.cpp decides).

#include <cstddef>

#include <immintrin.h>

#include "core/avx.hpp"
#include "field/detail/wheel_model.hpp"

namespace omni::field::detail {
namespace {

constexpr std::size_t kLanes = 4;
constexpr std::size_t kWheels = kinematics::kMaxWheels;

// One value per robot, lane l for problems[l].
struct alignas(32) Lanes {
  double lane[kLanes];
};

// The four robots' data, gathered lane by lane (plain loads and the scalar solve's own
// set-up arithmetic), then solved in vectors, then scattered back.
struct Four {
  int wheels = 0;
  Lanes contact_x[kWheels], contact_y[kWheels];
  Lanes drive_x[kWheels], drive_y[kWheels];
  Lanes axle_x[kWheels], axle_y[kWheels];
  Lanes r_cross_d[kWheels], r_cross_a[kWheels];
  Lanes roller_mass[kWheels], wheel_gain[kWheels], drive_mass[kWheels];
  Lanes drive_limit[kWheels], roller_limit[kWheels];
  Lanes speed[kWheels], drive_impulse[kWheels], roller_impulse[kWheels];
  Lanes inverse[kWheels * kWheels];
  Lanes vx, vy, omega, rw, inverse_mass, inverse_inertia;
};

void gather(const std::array<TractionProblem*, 4>& problems, double h, Four& f) {
  const int n = problems[0]->model->wheel_count;
  f.wheels = n;
  for (std::size_t l = 0; l < kLanes; ++l) {
    const TractionProblem& p = *problems[l];
    const DriveModel& model = *p.model;
    const TractionCache& cache = *p.cache;
    f.vx.lane[l] = p.velocity.vx_mps;
    f.vy.lane[l] = p.velocity.vy_mps;
    f.omega.lane[l] = p.velocity.omega_radps;
    f.rw.lane[l] = model.wheel_radius_m;
    f.inverse_mass.lane[l] = 1.0 / model.mass_kg;
    f.inverse_inertia.lane[l] = 1.0 / model.inertia_kg_m2;
    for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
      const WheelGeometry& g = model.wheels[i];
      const WheelRuntime& w = p.wheels[i];
      f.contact_x[i].lane[l] = g.contact_robot.x;
      f.contact_y[i].lane[l] = g.contact_robot.y;
      f.drive_x[i].lane[l] = g.drive_robot.x;
      f.drive_y[i].lane[l] = g.drive_robot.y;
      f.axle_x[i].lane[l] = g.axle_robot.x;
      f.axle_y[i].lane[l] = g.axle_robot.y;
      f.r_cross_d[i].lane[l] = g.r_cross_d;
      f.r_cross_a[i].lane[l] = g.r_cross_a;
      f.roller_mass[i].lane[l] = g.roller_mass_kg;
      f.wheel_gain[i].lane[l] = cache.wheel_gain[i];
      f.drive_mass[i].lane[l] = cache.drive_mass[i];
      const double grip = w.friction_scale * w.normal_n * h;
      f.drive_limit[i].lane[l] = model.drive_friction * grip;
      f.roller_limit[i].lane[l] = model.roller_friction * grip;
      f.speed[i].lane[l] = w.speed_radps;
      f.drive_impulse[i].lane[l] = w.drive_impulse_ns;
      f.roller_impulse[i].lane[l] = w.roller_impulse_ns;
      for (std::size_t j = 0; j < static_cast<std::size_t>(n); ++j) {
        f.inverse[i * kWheels + j].lane[l] = cache.inverse[i * static_cast<std::size_t>(n) + j];
      }
    }
  }
}

void scatter(const Four& f, const std::array<TractionProblem*, 4>& problems) {
  for (std::size_t l = 0; l < kLanes; ++l) {
    TractionProblem& p = *problems[l];
    p.velocity = {f.vx.lane[l], f.vy.lane[l], f.omega.lane[l]};
    for (std::size_t i = 0; i < static_cast<std::size_t>(f.wheels); ++i) {
      WheelRuntime& w = p.wheels[i];
      w.speed_radps = f.speed[i].lane[l];
      w.drive_impulse_ns = f.drive_impulse[i].lane[l];
      w.roller_impulse_ns = f.roller_impulse[i].lane[l];
    }
  }
}

OMNI_AVX_INLINE __m256d load(const Lanes& x) { return _mm256_load_pd(x.lane); }
OMNI_AVX_INLINE void store(Lanes& x, __m256d v) { _mm256_store_pd(x.lane, v); }
// std::clamp(v, lo, hi) is std::min(std::max(v, lo), hi): std::max(v, lo) is
// (v < lo ? lo : v) = vmaxpd(lo, v), std::min(x, hi) is (hi < x ? hi : x) = vminpd(hi, x)
// — NaN and signed zeros included.
OMNI_AVX_INLINE __m256d clamp(__m256d v, __m256d lo, __m256d hi) { return _mm256_min_pd(hi, _mm256_max_pd(lo, v)); }
OMNI_AVX_INLINE __m256d negate(__m256d v) { return _mm256_xor_pd(v, _mm256_set1_pd(-0.0)); }
OMNI_AVX_INLINE __m256d abs(__m256d v) { return _mm256_andnot_pd(_mm256_set1_pd(-0.0), v); }
OMNI_AVX_INLINE __m256d add(__m256d a, __m256d b) { return _mm256_add_pd(a, b); }
OMNI_AVX_INLINE __m256d sub(__m256d a, __m256d b) { return _mm256_sub_pd(a, b); }
OMNI_AVX_INLINE __m256d mul(__m256d a, __m256d b) { return _mm256_mul_pd(a, b); }
OMNI_AVX_INLINE __m256d blend(__m256d keep, __m256d take, __m256d where) { return _mm256_blendv_pd(keep, take, where); }

// The chassis velocity in registers while the solve runs.
struct Chassis {
  __m256d vx, vy, omega;
};

// dot(point_velocity(v, r), direction): (vx − ω r_y) d_x + (vy + ω r_x) d_y.
OMNI_AVX_INLINE __m256d contact_speed(const Chassis& v, __m256d rx, __m256d ry, __m256d dx, __m256d dy) {
  const __m256d px = sub(v.vx, mul(v.omega, ry));
  const __m256d py = add(v.vy, mul(v.omega, rx));
  return add(mul(px, dx), mul(py, dy));
}

// apply_drive / apply_roller: v += δ d / M, ω += δ (r × d) / I, in the scalar form's order.
OMNI_AVX_INLINE void push(Chassis& v, __m256d delta, __m256d dx, __m256d dy, __m256d cross, __m256d inverse_mass,
                   __m256d inverse_inertia) {
  v.vx = add(v.vx, mul(mul(delta, dx), inverse_mass));
  v.vy = add(v.vy, mul(mul(delta, dy), inverse_mass));
  v.omega = add(v.omega, mul(mul(delta, cross), inverse_inertia));
}

__attribute__((target("avx"))) void solve(Four& f, int iterations) {
  const std::size_t n = static_cast<std::size_t>(f.wheels);
  Chassis v{load(f.vx), load(f.vy), load(f.omega)};
  const __m256d rw = load(f.rw);
  const __m256d inverse_mass = load(f.inverse_mass);
  const __m256d inverse_inertia = load(f.inverse_inertia);
  // The wheels' speeds and impulses stay in f, loaded and stored where they change (held in
  // local arrays they would be copied back with memmove at the end).
  Lanes* const speed = f.speed;
  Lanes* const drive_impulse = f.drive_impulse;
  Lanes* const roller_impulse = f.roller_impulse;

  // Warm start: last step's impulses, clamped to this step's limits.
  for (std::size_t i = 0; i < n; ++i) {
    const __m256d drive_limit = load(f.drive_limit[i]);
    const __m256d roller_limit = load(f.roller_limit[i]);
    const __m256d drive = clamp(load(drive_impulse[i]), negate(drive_limit), drive_limit);
    const __m256d roller = clamp(load(roller_impulse[i]), negate(roller_limit), roller_limit);
    store(drive_impulse[i], drive);
    store(roller_impulse[i], roller);
    push(v, drive, load(f.drive_x[i]), load(f.drive_y[i]), load(f.r_cross_d[i]), inverse_mass, inverse_inertia);
    store(speed[i], sub(load(speed[i]), mul(load(f.wheel_gain[i]), drive)));
    push(v, roller, load(f.axle_x[i]), load(f.axle_y[i]), load(f.r_cross_a[i]), inverse_mass, inverse_inertia);
  }

  for (int round = 0; round < iterations; ++round) {
    // Rollers: one relaxation pass.
    for (std::size_t i = 0; i < n; ++i) {
      const __m256d roller_limit = load(f.roller_limit[i]);
      const __m256d axle_x = load(f.axle_x[i]);
      const __m256d axle_y = load(f.axle_y[i]);
      const __m256d axle_speed = contact_speed(v, load(f.contact_x[i]), load(f.contact_y[i]), axle_x, axle_y);
      const __m256d old = load(roller_impulse[i]);
      const __m256d next = clamp(sub(old, mul(axle_speed, load(f.roller_mass[i]))), negate(roller_limit), roller_limit);
      store(roller_impulse[i], next);
      push(v, sub(next, old), axle_x, axle_y, load(f.r_cross_a[i]), inverse_mass, inverse_inertia);
    }

    // Drive: λ = −K⁻¹ s for all wheels at once, in the lanes where friction allows it.
    __m256d slip[kWheels];
    for (std::size_t i = 0; i < n; ++i) {
      slip[i] = sub(contact_speed(v, load(f.contact_x[i]), load(f.contact_y[i]), load(f.drive_x[i]), load(f.drive_y[i])),
                    mul(rw, load(speed[i])));
    }
    __m256d delta[kWheels];
    __m256d within = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
    for (std::size_t i = 0; i < n; ++i) {
      __m256d sum = _mm256_setzero_pd();
      for (std::size_t j = 0; j < n; ++j) sum = sub(sum, mul(load(f.inverse[i * kWheels + j]), slip[j]));
      delta[i] = sum;
      within = _mm256_and_pd(within, _mm256_cmp_pd(abs(add(load(drive_impulse[i]), sum)), load(f.drive_limit[i]), _CMP_LE_OQ));
    }
    const int all_within = _mm256_movemask_pd(within);
    if (all_within != 0) {
      for (std::size_t i = 0; i < n; ++i) {
        Chassis moved = v;
        push(moved, delta[i], load(f.drive_x[i]), load(f.drive_y[i]), load(f.r_cross_d[i]), inverse_mass,
             inverse_inertia);
        v = {blend(v.vx, moved.vx, within), blend(v.vy, moved.vy, within), blend(v.omega, moved.omega, within)};
        const __m256d drive = load(drive_impulse[i]);
        const __m256d wheel = load(speed[i]);
        store(drive_impulse[i], blend(drive, add(drive, delta[i]), within));
        store(speed[i], blend(wheel, sub(wheel, mul(load(f.wheel_gain[i]), delta[i])), within));
      }
    }
    if (all_within != 0b1111) {
      // Some wheel would slip: a clamped Gauss–Seidel sweep, kept in the other lanes.
      const __m256d sweeping = _mm256_xor_pd(within, _mm256_castsi256_pd(_mm256_set1_epi64x(-1)));
      for (std::size_t i = 0; i < n; ++i) {
        const __m256d drive_limit = load(f.drive_limit[i]);
        const __m256d drive_x = load(f.drive_x[i]);
        const __m256d drive_y = load(f.drive_y[i]);
        const __m256d slip_now =
            sub(contact_speed(v, load(f.contact_x[i]), load(f.contact_y[i]), drive_x, drive_y), mul(rw, load(speed[i])));
        const __m256d old = load(drive_impulse[i]);
        const __m256d next = clamp(sub(old, mul(slip_now, load(f.drive_mass[i]))), negate(drive_limit), drive_limit);
        const __m256d change = sub(next, old);
        Chassis moved = v;
        push(moved, change, drive_x, drive_y, load(f.r_cross_d[i]), inverse_mass, inverse_inertia);
        v = {blend(v.vx, moved.vx, sweeping), blend(v.vy, moved.vy, sweeping), blend(v.omega, moved.omega, sweeping)};
        store(drive_impulse[i], blend(old, next, sweeping));
        const __m256d wheel = load(speed[i]);
        store(speed[i], blend(wheel, sub(wheel, mul(load(f.wheel_gain[i]), change)), sweeping));
      }
    }
  }
  store(f.vx, v.vx);
  store(f.vy, v.vy);
  store(f.omega, v.omega);
}

}  // namespace

void solve_traction_four_avx(std::array<TractionProblem*, 4> problems, double h, int iterations) {
  for (TractionProblem* p : problems) refresh_traction_cache(*p->model, p->wheels, *p->cache);
  Four four;
  gather(problems, h, four);
  solve(four, iterations);
  scatter(four, problems);
}

}  // namespace omni::field::detail
