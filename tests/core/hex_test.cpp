#include <cstdio>

#include <gtest/gtest.h>

#include "core/hex.hpp"

namespace omni {
namespace {

TEST(Hex16, SixteenLowerCaseDigitsWithLeadingZeros) {
  for (std::uint64_t value : {0ull, 1ull, 0xabcull, 0x8c1749c24e23e3b3ull, ~0ull}) {
    char expected[17];
    std::snprintf(expected, sizeof expected, "%016llx", static_cast<unsigned long long>(value));
    EXPECT_EQ(hex16(value), expected);
  }
}

}  // namespace
}  // namespace omni
