// The firmware's traction limit, one evaluation: its AVX form must give the portable
// answer bit for bit (the pinned state hashes rest on it, on machines with AVX and
// without), and the portable form must be the limit §7 describes — checked against the
// definition written out here from the loads, not from the code under test.

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "core/cpu.hpp"
#include "robot_agent/traction_scale.hpp"

namespace omni::agent {
namespace {

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

struct Draw {
  LoadRows loads;
  LoadRows without;
  std::array<double, kinematics::kMaxWheels> grip_scale{};
  kinematics::WheelVector forces = kinematics::WheelVector::Zero(4);
  GripModel model;
  double moment_x = 0.0;
  double moment_y = 0.0;
};

// Loads near a 2.5 kg robot's (about 6 N a wheel, shifting by up to its weight under the
// tilting moment), forces around their grip, and the degenerate cases: no force, a
// negative load (the wheel lifts), a zero grip scale, no μ (a fixed critical force).
void draw(std::mt19937_64& rng, Draw& d) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> kind(0, 7);
  for (std::size_t i = 0; i < 4; ++i) {
    d.loads.weight[i] = 6.0 + 0.5 * unit(rng);
    d.loads.x[i] = 2.0 * unit(rng);
    d.loads.y[i] = 2.0 * unit(rng);
    d.without.weight[i] = 8.0 + unit(rng);
    d.without.x[i] = 2.0 * unit(rng);
    d.without.y[i] = 2.0 * unit(rng);
    d.grip_scale[i] = kind(rng) == 0 ? 0.0 : 0.6 + 0.4 * std::abs(unit(rng));
    const int k = kind(rng);
    d.forces(static_cast<int>(i)) = k == 0 ? 0.0 : k == 1 ? -0.0 : 4.0 * unit(rng);
  }
  d.model.wheels = 4;
  d.model.loads = &d.loads;
  d.model.loads_without = kind(rng) < 2 ? &d.without : nullptr;
  d.model.by_load = kind(rng) != 0;
  d.model.friction = 0.8;
  d.model.critical_force_n = 3.0 + unit(rng);
  d.model.grip_factor = 0.85 * (0.5 + 0.5 * std::abs(unit(rng)));
  d.model.grip_scale = &d.grip_scale;
  d.moment_x = 4.0 * unit(rng);
  d.moment_y = kind(rng) == 0 ? 0.0 : 4.0 * unit(rng);
}

TEST(TractionScale, AvxFormGivesThePortableAnswerBitForBit) {
  if (!cpu_has_avx()) GTEST_SKIP() << "this processor has no AVX: only the portable form runs here";
  std::mt19937_64 rng(3);
  Draw d;
  int limited = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    draw(rng, d);
    const double portable = traction_scale_portable(d.model, d.forces, d.moment_x, d.moment_y);
    const double avx = traction_scale_4_avx(d.model, d.forces, d.moment_x, d.moment_y);
    ASSERT_EQ(bits(portable), bits(avx)) << "trial " << trial << ": portable " << portable << ", AVX " << avx;
    if (portable < 1.0) ++limited;
  }
  // Both outcomes must be common in the draws: limited and not.
  EXPECT_GT(limited, 20000);
  EXPECT_LT(limited, 180000);
}

TEST(TractionScale, AvxFormKeepsNaNForcesOutAsThePortableFormDoes) {
  if (!cpu_has_avx()) GTEST_SKIP() << "this processor has no AVX";
  std::mt19937_64 rng(4);
  Draw d;
  draw(rng, d);
  d.model.by_load = true;
  d.forces << std::numeric_limits<double>::quiet_NaN(), 50.0, -50.0, std::numeric_limits<double>::infinity();
  EXPECT_EQ(bits(traction_scale_portable(d.model, d.forces, d.moment_x, d.moment_y)),
            bits(traction_scale_4_avx(d.model, d.forces, d.moment_x, d.moment_y)));
}

TEST(TractionScale, IsTheLargestScaleThatKeepsEveryWheelWithinItsGrip) {
  std::mt19937_64 rng(8);
  Draw d;
  for (int trial = 0; trial < 2000; ++trial) {
    draw(rng, d);
    const double scale = traction_scale(d.model, d.forces, d.moment_x, d.moment_y);
    double expected = 1.0;
    for (int i = 0; i < 4; ++i) {
      const auto w = static_cast<std::size_t>(i);
      double load = d.loads.weight[w] + d.loads.x[w] * d.moment_x + d.loads.y[w] * d.moment_y;
      if (d.model.loads_without != nullptr) {
        load = std::min(load, d.without.weight[w] + d.without.x[w] * d.moment_x + d.without.y[w] * d.moment_y);
      }
      const double critical = d.model.by_load ? 0.8 * std::max(load, 0.0) : d.model.critical_force_n;
      const double usable = d.model.grip_factor * critical * d.grip_scale[w];
      const double f = std::abs(d.forces(i));
      if (f > usable) expected = std::min(expected, usable / f);
    }
    EXPECT_NEAR(scale, expected, 1e-12) << "trial " << trial;
    // Scaled, no wheel asks for more than its grip (to rounding).
    for (int i = 0; i < 4; ++i) {
      EXPECT_LE(scale * std::abs(d.forces(i)),
                grip_limit(d.model, i, d.moment_x, d.moment_y) * (1.0 + 1e-12) + 1e-300)
          << "trial " << trial << ", wheel " << i;
    }
  }
}

}  // namespace
}  // namespace omni::agent
