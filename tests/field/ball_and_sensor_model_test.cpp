// The ball's floor friction and the sensor models as pure functions (no Box2D): their
// expected values come from the specs they are given.

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "field/detail/ball_model.hpp"
#include "field/detail/sensor_model.hpp"

namespace omni::field::detail {
namespace {

constexpr double kStep_s = 0.001;

TEST(BallModel, AKickedBallSlidesThenRollsAtFiveSeventhsOfItsSpeed) {
  const BallSpec spec;
  const double v0 = 4.0;
  BallMotion m{{0.0, v0}, {0.0, 0.0}};  // straight kick along +y: slides, no spin yet
  int steps = 0;
  while (m.roll_field.y < m.velocity_field.y - 1e-12 && steps < 100000) {
    const BallMotion next = ball_floor_step(m, spec, kStep_s);
    if (next.roll_field.y < next.velocity_field.y) {
      // Sliding: friction takes sliding·h off the velocity and spins the ball up 5/2 times as fast.
      EXPECT_NEAR(m.velocity_field.y - next.velocity_field.y, spec.sliding_deceleration_mps2 * kStep_s, 1e-12);
      EXPECT_NEAR(next.roll_field.y - m.roll_field.y, 2.5 * spec.sliding_deceleration_mps2 * kStep_s, 1e-12);
    }
    m = next;
    ++steps;
  }
  EXPECT_NEAR(m.velocity_field.y, 5.0 / 7.0 * v0, 3.5 * spec.sliding_deceleration_mps2 * kStep_s);
  EXPECT_EQ(m.velocity_field.x, 0.0) << "it keeps its direction";
  const double expected_s = (v0 - 5.0 / 7.0 * v0) / spec.sliding_deceleration_mps2;
  EXPECT_NEAR(steps * kStep_s, expected_s, 0.005);
}

TEST(BallModel, ARollingBallDeceleratesAtTheRollingRateAndComesToRest) {
  const BallSpec spec;
  const double v0 = 1.0;
  BallMotion m{{v0 * 0.6, v0 * 0.8}, {v0 * 0.6, v0 * 0.8}};
  const int steps = 1000;
  for (int i = 0; i < steps; ++i) m = ball_floor_step(m, spec, kStep_s);
  EXPECT_NEAR(std::hypot(m.velocity_field.x, m.velocity_field.y), v0 - spec.rolling_deceleration_mps2 * steps * kStep_s,
              1e-9);
  EXPECT_NEAR(m.velocity_field.y / m.velocity_field.x, 0.8 / 0.6, 1e-9);
  EXPECT_EQ(m.roll_field.x, m.velocity_field.x) << "rolling: roll and velocity agree";
  // Slower than one step's rolling loss: at rest, exactly.
  const double slow = 0.5 * spec.rolling_deceleration_mps2 * kStep_s;
  const BallMotion rest = ball_floor_step({{slow, 0.0}, {slow, 0.0}}, spec, kStep_s);
  EXPECT_EQ(rest.velocity_field.x, 0.0);
  EXPECT_EQ(rest.velocity_field.y, 0.0);
}

TEST(SensorModel, AnEncoderCountsTheWheelAngleAndItsFaultsReadZeroOrTheLastCount) {
  const double cpr = 2048 * 3.6 / (2 * 3.141592653589793);  // counts per wheel radian
  NoiseStream noise(7);
  const WheelFaults healthy;
  const std::int64_t a = read_encoder(100, 1.25, cpr, healthy, 0.0, noise);
  EXPECT_EQ(a, std::llround(1.25 * cpr));
  EXPECT_DOUBLE_EQ(encoder_speed_radps(100, a, cpr, kStep_s), static_cast<double>(a - 100) / cpr / kStep_s);
  WheelFaults stuck;
  stuck.encoder_stuck = true;
  const std::int64_t b = read_encoder(a, 9.0, cpr, stuck, 0.0, noise);
  EXPECT_EQ(b, a);
  EXPECT_EQ(encoder_speed_radps(a, b, cpr, kStep_s), 0.0);
  WheelFaults dead;
  dead.encoder_dead = true;
  const std::int64_t c = read_encoder(a, 9.0, cpr, dead, 0.0, noise);
  EXPECT_EQ(c, 0);
}

TEST(SensorModel, FaultyReadingsDrawNoNoiseSoTheStreamStaysInStep) {
  NoiseStream used(11);
  NoiseStream reference(11);
  WheelFaults dead;
  dead.encoder_dead = true;
  dead.motor_open = true;
  (void)read_encoder(5, 1.0, 100.0, dead, 2.0, used);
  EXPECT_EQ(read_current(3.0, dead, 0.1, used), 0.0) << "an open motor draws no current";
  EXPECT_EQ(used.gaussian(1.0), reference.gaussian(1.0)) << "neither drew from the stream";
}

TEST(SensorModel, NoiseIsZeroMeanWithTheRequestedSpreadAndBounded) {
  NoiseStream noise(3);
  const double sigma = 0.05;
  const int n = 200000;
  double sum = 0.0;
  double sum2 = 0.0;
  double largest = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = read_current(0.0, WheelFaults{}, sigma, noise);
    sum += x;
    sum2 += x * x;
    largest = std::max(largest, std::abs(x));
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 5 * sigma / std::sqrt(static_cast<double>(n)));
  EXPECT_NEAR(sd, sigma, 0.01 * sigma);
  EXPECT_LE(largest, 2.0 * std::sqrt(3.0) * sigma) << "Irwin–Hall of four uniforms: at most 2√3 σ";
}

}  // namespace
}  // namespace omni::field::detail
