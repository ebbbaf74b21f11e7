#include "core/cpu.hpp"

namespace omni {

bool cpu_has_avx() {
  static const bool available = __builtin_cpu_supports("avx");
  return available;
}

}  // namespace omni
