// The link's datagram tag against the published SipHash-2-4-128 test vectors (the SipHash
// authors' reference vectors: key 00 01 … 0f, message 00 01 … of each length), so the
// trailer is what proto/link_auth.hpp says it is — which key half each direction uses and
// which bytes the tag covers — and not only whatever seal() and open() agree on.

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string>

#include "proto/link_auth.hpp"

namespace omni::proto::link_auth {
namespace {

// SipHash-2-4-128 of the 15-byte message 00 … 0e and of the 28-byte message 00 … 1b under
// the key 00 … 0f (the reference vectors at those lengths).
constexpr std::array<unsigned char, 16> kVector15 = {0x54, 0x93, 0xe9, 0x99, 0x33, 0xb0, 0xa8, 0x11,
                                                     0x7e, 0x08, 0xec, 0x0f, 0x97, 0xcf, 0xc3, 0xd9};
constexpr std::array<unsigned char, 16> kVector28 = {0x06, 0x64, 0xda, 0x16, 0x68, 0x57, 0x4b, 0x88,
                                                     0xb9, 0x35, 0xf3, 0x02, 0x73, 0x58, 0xae, 0xf4};

// Bytes first … first + count − 1.
std::string counting(int first, int count) {
  std::string bytes;
  for (int i = 0; i < count; ++i) bytes.push_back(static_cast<char>(first + i));
  return bytes;
}

// The session key with the reference key in one half and something else in the other.
Key key_with_reference_half(Direction direction) {
  Key key{};
  for (std::size_t i = 0; i < key.size(); ++i) key[i] = static_cast<unsigned char>(0xa0 + i);  // not the reference
  const std::size_t half = direction == Direction::agent_to_server ? 0 : 16;
  for (std::size_t i = 0; i < 16; ++i) key[half + i] = static_cast<unsigned char>(i);
  return key;
}

std::string tag_of(const std::string& datagram) { return datagram.substr(datagram.size() - kTagBytes); }
std::string as_string(const std::array<unsigned char, 16>& bytes) { return std::string(bytes.begin(), bytes.end()); }

TEST(LinkAuthTag, IsSipHash128OfPayloadSessionAndSequenceUnderTheDirectionsHalfOfTheKey) {
  ASSERT_TRUE(initialise());
  // Payload 00 01 02, then the trailer's session id and sequence, little-endian: the tag
  // covers 00 … 0e.
  const std::uint32_t session = 0x06050403;
  const std::uint64_t sequence = 0x0e0d0c0b0a090807;
  for (Direction direction : {Direction::agent_to_server, Direction::server_to_agent}) {
    std::string datagram = counting(0, 3);
    seal(key_with_reference_half(direction), direction, session, sequence, &datagram);
    ASSERT_EQ(datagram.size(), 3 + kTrailerBytes);
    EXPECT_EQ(datagram.substr(0, 15), counting(0, 15)) << "payload, session id, sequence in that order";
    EXPECT_EQ(tag_of(datagram), as_string(kVector15)) << "direction " << static_cast<int>(direction);
    std::uint64_t opened_sequence = 0;
    std::size_t payload = 0;
    EXPECT_TRUE(open(key_with_reference_half(direction), direction, session, datagram.data(), datagram.size(),
                     &opened_sequence, &payload));
    EXPECT_EQ(opened_sequence, sequence);
    EXPECT_EQ(payload, 3u);
  }
  // A longer payload (00 … 0f) with session 13 12 11 10 and sequence 1b … 14: 28 bytes covered.
  std::string datagram = counting(0, 16);
  seal(key_with_reference_half(Direction::agent_to_server), Direction::agent_to_server, 0x13121110, 0x1b1a191817161514,
       &datagram);
  EXPECT_EQ(tag_of(datagram), as_string(kVector28));
}

TEST(LinkAuthTag, EachDirectionDependsOnlyOnItsOwnHalfOfTheKey) {
  ASSERT_TRUE(initialise());
  // The other half changed: the tag stays; its own half changed: the tag changes.
  for (Direction direction : {Direction::agent_to_server, Direction::server_to_agent}) {
    const std::size_t own = direction == Direction::agent_to_server ? 0 : 16;
    const std::size_t other = 16 - own;
    const Key key = key_with_reference_half(direction);
    Key other_changed = key;
    other_changed[other + 5] ^= 0x40;
    Key own_changed = key;
    own_changed[own + 5] ^= 0x40;
    std::string a = counting(0, 3), b = a, c = a;
    seal(key, direction, 1, 1, &a);
    seal(other_changed, direction, 1, 1, &b);
    seal(own_changed, direction, 1, 1, &c);
    EXPECT_EQ(tag_of(a), tag_of(b)) << "direction " << static_cast<int>(direction);
    EXPECT_NE(tag_of(a), tag_of(c)) << "direction " << static_cast<int>(direction);
  }
}

}  // namespace
}  // namespace omni::proto::link_auth
