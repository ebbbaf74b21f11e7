#include "field/detail/sensor_model.hpp"

#include <cmath>

#include "core/exact_math.hpp"

namespace omni::field::detail {

std::uint64_t NoiseStream::next() {
  state_ += 0x9e3779b97f4a7c15ull;
  std::uint64_t z = state_;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

double NoiseStream::gaussian(double sigma) {
  if (sigma == 0.0) return 0.0;
  const std::uint64_t bits = next();
  const double sum =
      static_cast<double>((bits & 0xffff) + ((bits >> 16) & 0xffff) + ((bits >> 32) & 0xffff) + (bits >> 48)) / 65536.0;
  // Four U(0, 1): mean 2, variance 4/12.
  return sigma * (sum - 2.0) * std::sqrt(3.0);
}

std::int64_t read_encoder(std::int64_t previous_count, double wheel_angle_rad, double counts_per_wheel_rad,
                          const WheelFaults& faults, double noise_counts, NoiseStream& noise) {
  if (faults.encoder_dead) return 0;
  if (faults.encoder_stuck) return previous_count;
  return llround_exact(wheel_angle_rad * counts_per_wheel_rad + noise.gaussian(noise_counts));
}

double encoder_speed_radps(std::int64_t previous_count, std::int64_t count, double counts_per_wheel_rad, double h) {
  return static_cast<double>(count - previous_count) / counts_per_wheel_rad / h;
}

double read_current(double current_a, const WheelFaults& faults, double noise_a, NoiseStream& noise) {
  return faults.motor_open ? 0.0 : current_a + noise.gaussian(noise_a);
}

}  // namespace omni::field::detail
