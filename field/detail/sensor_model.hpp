#pragma once
// What a robot measures of itself, without Box2D: seeded sensor noise, the wheel encoder
// (with its faults) and the motor-current sense. World calls these once per wheel and
// step, in a fixed order, so the noise stream — and with it the whole run — is the same
// on every machine.

#include <cstdint>

#include "field/faults.hpp"

namespace omni::field::detail {

/// Zero-mean noise from a seeded stream with a fixed algorithm, so it is the same on every
/// standard library. Each deviate is the Irwin–Hall sum of four uniforms (one 64-bit draw
/// split into four 16-bit parts), scaled to the requested standard deviation: bell-shaped,
/// bounded at ±3.46 σ, and a tenth of the cost of Box–Muller — it runs ≈ 200 times per
/// step on a full field. A zero sigma draws nothing.
class NoiseStream {
 public:
  explicit NoiseStream(std::uint64_t seed) : state_(seed) {}
  double gaussian(double sigma);

 private:
  std::uint64_t next();  // SplitMix64 as a stream: passes BigCrush, one add and a few multiplies
  std::uint64_t state_;
};

/// The encoder's count after a step: the wheel's angle in counts with noise, rounded; a
/// dead encoder reads 0, a stuck one keeps its last count (neither draws noise).
std::int64_t read_encoder(std::int64_t previous_count, double wheel_angle_rad, double counts_per_wheel_rad,
                          const WheelFaults& faults, double noise_counts, NoiseStream& noise);

/// The wheel's speed [rad/s] that two consecutive counts, a step of h seconds apart, say.
/// Worked out when asked (World::encoder_speed_radps), not each step: nothing in the
/// simulation reads it.
double encoder_speed_radps(std::int64_t previous_count, std::int64_t count, double counts_per_wheel_rad, double h);

/// The current sense: the motor's current with noise; an open motor reads exactly 0 (and
/// draws no noise).
double read_current(double current_a, const WheelFaults& faults, double noise_a, NoiseStream& noise);

}  // namespace omni::field::detail
