// Box2D's profiling timer, replaced: b2World::Step reads the clock about 196 times a step (22 robots)
// for b2Profile, which omniteam never reads — a fifth of a 22-robot step spent on
// clock_gettime. Debian's libbox2d calls these three functions through its PLT, so the
// definitions here (linked into every executable that links the field) take their place,
// as a malloc defined in a program takes the C library's. The simulation does not depend on
// the profile, so every result is bit-identical (the pinned state hashes say so); only
// b2World::GetProfile() now reads 0. tests/field/box2d_timer_test.cpp checks it is in force.

#include <box2d/b2_timer.h>

#include "field/detail/box2d_timer.hpp"

b2Timer::b2Timer() {
#if defined(__linux__) || defined(__APPLE__)
  m_start_sec = 0;
  m_start_usec = 0;
#endif
}

void b2Timer::Reset() {}

float b2Timer::GetMilliseconds() const { return 0.0f; }

namespace omni::field::detail {

bool box2d_timer_replaced() { return true; }

}  // namespace omni::field::detail
