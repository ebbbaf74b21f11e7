#include "replay/format/log_format.hpp"

#include <zlib.h>

namespace omni::replay {

std::uint32_t max_payload_bytes(RecordType type) {
  switch (type) {
    case RecordType::frame:
    case RecordType::events: return 1u << 20;
    case RecordType::control:
    case RecordType::header: return 4u << 20;
    case RecordType::index: return kMaxRecordBytes;
  }
  return 1u << 20;
}

std::string_view to_string(RecordType type) {
  switch (type) {
    case RecordType::header: return "header";
    case RecordType::frame: return "frame";
    case RecordType::control: return "control block";
    case RecordType::events: return "events";
    case RecordType::index: return "index";
  }
  return "unknown";
}

bool is_known(std::uint8_t type) {
  return type >= static_cast<std::uint8_t>(RecordType::header) && type <= static_cast<std::uint8_t>(RecordType::index);
}

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  // zlib's implementation (table-driven, IEEE polynomial); lengths above 4 GiB in chunks.
  uLong value = crc;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const std::size_t chunk = std::min<std::size_t>(bytes.size() - done, 1u << 30);
    value = ::crc32(value, bytes.data() + done, static_cast<uInt>(chunk));
    done += chunk;
  }
  return static_cast<std::uint32_t>(value);
}

}  // namespace omni::replay
