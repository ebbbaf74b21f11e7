#pragma once
// What the processor can run, for the few tick paths with a vector form beside the
// portable one (each gives the portable answer bit for bit). Standard library only.

namespace omni {

/// Whether this processor runs AVX (256-bit vector) instructions. Asked once.
bool cpu_has_avx();

}  // namespace omni
