# What every library shares and nothing else (docs/architecture.md): Result/Status, the
# value checks, the control period and tick time, the hash's hex form, exact shortcuts for a
# few <cmath> calls (exact_math.hpp), the helper thread (helper_thread.hpp), whether the
# processor runs AVX (cpu.hpp) and what the AVX kernels share (avx.hpp). Standard library
# only (and the compiler's <immintrin.h>).
add_library(omni_core checks.cpp helper_thread.cpp hex.cpp sim_time.cpp)
add_library(omni::core ALIAS omni_core)
omni_include_root(omni_core core)
target_link_libraries(omni_core PUBLIC Threads::Threads PRIVATE omni::warnings)
