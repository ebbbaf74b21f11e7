#pragma once
// A 64-bit value as 16 lower-case hex digits: how state hashes are shown everywhere
// (summaries, verify's report, the pinned hashes in the tests).

#include <cstdint>
#include <string>

namespace omni {

std::string hex16(std::uint64_t value);

}  // namespace omni
