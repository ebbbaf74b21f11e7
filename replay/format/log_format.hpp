#pragma once
// The .omlog file layout (DESIGN.md "Match logs"). Everything multi-byte is
// little-endian.
//
//   file    = magic "OMNILOG\n" (8 bytes), u32 format version, records…, [trailer]
//   record  = u32 payload length, u8 type, u32 CRC-32 of (type byte, payload), payload
//             type bit 7 set: the payload is zlib-compressed and starts with its u32
//             uncompressed length
//   trailer = u64 offset of the index record, "OMNIIDX\n" — written when the log is
//             closed; a log cut short by a crash has none and is read by scanning.
//
// The first record is the header; then frames, control blocks and events in the order
// the match produced them; a closed log ends with the index (keyframes and LogEnd).

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace omni::replay {

inline constexpr std::array<char, 8> kLogMagic{'O', 'M', 'N', 'I', 'L', 'O', 'G', '\n'};
inline constexpr std::array<char, 8> kTrailerMagic{'O', 'M', 'N', 'I', 'I', 'D', 'X', '\n'};
inline constexpr std::uint32_t kFormatVersion = 1;
inline constexpr std::size_t kFileHeaderBytes = 12;
inline constexpr std::size_t kRecordHeaderBytes = 9;
inline constexpr std::size_t kTrailerBytes = 16;
/// Larger records are refused by the writer and reported as damage by the reader.
inline constexpr std::uint32_t kMaxRecordBytes = 64u << 20;
/// A header may list at most this many robots of at most this many wheels each.
inline constexpr int kMaxHeaderRobots = 64;
inline constexpr int kMaxHeaderWheels = 8;

enum class RecordType : std::uint8_t { header = 1, frame = 2, control = 3, events = 4, index = 5 };
inline constexpr std::uint8_t kCompressedBit = 0x80;

/// The largest payload (inflated) a record of this type may have: what the biggest match
/// (64 robots of 8 wheels) writes, with room to spare — so a crafted record cannot make a
/// reader allocate more (issue #10, defect 9). Frames and events: 1 MiB; control blocks:
/// 4 MiB; headers: 4 MiB; the index: 64 MiB (one keyframe a second for years of play).
std::uint32_t max_payload_bytes(RecordType type);

std::string_view to_string(RecordType type);
bool is_known(std::uint8_t type_without_flag);

/// CRC-32 (IEEE 802.3, as zlib's crc32), continued from `crc`.
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

inline void put_u32(std::uint8_t* out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void put_u64(std::uint8_t* out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline std::uint32_t get_u32(const std::uint8_t* in) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(in[i]) << (8 * i);
  return v;
}
inline std::uint64_t get_u64(const std::uint8_t* in) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(in[i]) << (8 * i);
  return v;
}

}  // namespace omni::replay
