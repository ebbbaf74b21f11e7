#pragma once
// A test executable's replacement of the global operator new that counts its calls, for the
// tests of STYLE.md §12 (a tick allocates nothing). Include it in exactly one file of an
// executable of its own: the replacement holds for the whole program.

#include <atomic>
#include <cstdlib>
#include <new>

namespace omni::testing {
inline std::atomic<long> allocations{0};
}  // namespace omni::testing

void* operator new(std::size_t size) {
  ++omni::testing::allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
// The replacement operator new above takes its memory from malloc, so free() is the right
// release; GCC 12 at -O1 and above (the sanitizer build) still pairs the inlined
// `new TestClass` with this free() and warns of a mismatch.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop
