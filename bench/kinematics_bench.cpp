// What the agent does with the kinematics every control tick, for the default
// 4-wheel robot: wheel speeds for a commanded velocity (m = D v), the velocity
// estimate from measured speeds (v = D⁺ m), the slip residual (P m) and the
// corrected speeds (m − P m). Issue goal: under 50 ns per tick.
//
//   build/release/bench/kinematics_bench

#include <random>

#include <benchmark/benchmark.h>

#include "kinematics/kinematics.hpp"
#include "kinematics/traction_shares.hpp"

namespace {

using omni::kinematics::BodyVector;
using omni::kinematics::Kinematics;
using omni::kinematics::WheelLayout;
using omni::kinematics::WheelVector;

Kinematics default_kinematics(int wheels) {
  WheelLayout layout = wheels == 4 ? WheelLayout{} : omni::kinematics::regular_layout(wheels, 0.3);
  return Kinematics::create(layout).value();
}

// Inputs vary per iteration so the compiler cannot hoist the work out of the loop.
struct Inputs {
  std::vector<BodyVector> commands;
  std::vector<WheelVector> measured;
};

Inputs make_inputs(const Kinematics& k) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 0.01);
  Inputs inputs;
  for (int i = 0; i < 256; ++i) {
    const BodyVector v = k.body_vector(noise(rng) * 100, noise(rng) * 100, noise(rng) * 300);
    WheelVector m = k.wheel_speeds(v);
    for (Eigen::Index w = 0; w < m.size(); ++w) m(w) += noise(rng);
    inputs.commands.push_back(v);
    inputs.measured.push_back(m);
  }
  return inputs;
}

void BM_AgentKinematicsTick(benchmark::State& state) {
  const Kinematics k = default_kinematics(static_cast<int>(state.range(0)));
  const Inputs inputs = make_inputs(k);
  std::size_t i = 0;
  for (auto _ : state) {
    const BodyVector& command = inputs.commands[i & 255];
    const WheelVector& measured = inputs.measured[i & 255];
    ++i;
    WheelVector target = k.wheel_speeds(command);
    WheelVector residual = k.slip_residual(measured);
    WheelVector corrected = measured - residual;
    BodyVector estimate = k.body_velocity(corrected);
    benchmark::DoNotOptimize(target);
    benchmark::DoNotOptimize(residual);
    benchmark::DoNotOptimize(corrected);
    benchmark::DoNotOptimize(estimate);
  }
}
BENCHMARK(BM_AgentKinematicsTick)->Arg(4)->Arg(3)->Arg(8);

void BM_WheelSpeedsFromVelocity(benchmark::State& state) {
  const Kinematics k = default_kinematics(4);
  const Inputs inputs = make_inputs(k);
  std::size_t i = 0;
  for (auto _ : state) {
    WheelVector m = k.wheel_speeds(inputs.commands[i++ & 255]);
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_WheelSpeedsFromVelocity);

void BM_SlipResidualNorm(benchmark::State& state) {
  const Kinematics k = default_kinematics(4);
  const Inputs inputs = make_inputs(k);
  std::size_t i = 0;
  for (auto _ : state) {
    double norm = k.slip_residual_norm(inputs.measured[i++ & 255]);
    benchmark::DoNotOptimize(norm);
  }
}
BENCHMARK(BM_SlipResidualNorm);

// §7 carried through: the evening-out of each wheel's share of its grip, as the firmware
// runs it up to three times a tick — the minimum-norm forces of a varied acceleration,
// against grip limits that lean the way the load does.
void BM_EvenOutShares(benchmark::State& state) {
  const Kinematics k = default_kinematics(static_cast<int>(state.range(0)));
  std::mt19937_64 rng(2);
  std::normal_distribution<double> accel(0.0, 3.0);
  std::vector<WheelVector> forces;
  std::vector<WheelVector> limits;
  for (int i = 0; i < 256; ++i) {
    const BodyVector a(accel(rng), accel(rng), accel(rng) * 0.1);
    forces.push_back(k.forces(a));
    WheelVector l(k.wheel_count());
    for (int w = 0; w < k.wheel_count(); ++w) l(w) = 4.0 + 0.3 * accel(rng);
    limits.push_back(l.cwiseMax(1.0));
  }
  std::size_t i = 0;
  for (auto _ : state) {
    WheelVector f = forces[i & 255];
    omni::kinematics::even_out_shares(k.force_kernel(), limits[i & 255], f);
    ++i;
    benchmark::DoNotOptimize(f);
  }
}
BENCHMARK(BM_EvenOutShares)->Arg(4)->Arg(5)->Arg(8);

}  // namespace

BENCHMARK_MAIN();
