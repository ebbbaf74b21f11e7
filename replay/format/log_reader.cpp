#include "replay/format/log_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace omni::replay {

Result<LogReader> LogReader::open(const std::string& path) {
  LogReader reader;
  reader.path_ = path;
  reader.fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (reader.fd_ < 0) return Error{"'" + path + "': cannot open: " + std::strerror(errno)};
  struct stat info {};
  if (::fstat(reader.fd_, &info) != 0 || !S_ISREG(info.st_mode)) return Error{"'" + path + "': not a regular file"};
  reader.size_ = static_cast<std::uint64_t>(info.st_size);
  std::uint8_t prefix[kFileHeaderBytes];
  if (reader.size_ < kFileHeaderBytes || !reader.pread_all(0, prefix, sizeof prefix)) {
    return Error{"'" + path + "': not an omniteam match log (" + std::to_string(reader.size_) +
                 " bytes, shorter than the 12-byte file header)"};
  }
  if (std::memcmp(prefix, kLogMagic.data(), kLogMagic.size()) != 0) {
    return Error{"'" + path + "': not an omniteam match log (offset 0: no \"OMNILOG\" magic)"};
  }
  const std::uint32_t version = get_u32(prefix + 8);
  if (version != kFormatVersion) {
    return Error{"'" + path + "': offset 8: log format version " + std::to_string(version) + "; this omniteam reads version " +
                 std::to_string(kFormatVersion)};
  }
  reader.data_end_ = reader.size_;
  // A closed log: the trailer points at the index.
  if (reader.size_ >= kFileHeaderBytes + kTrailerBytes) {
    std::uint8_t trailer[kTrailerBytes];
    if (reader.pread_all(reader.size_ - kTrailerBytes, trailer, sizeof trailer) &&
        std::memcmp(trailer + 8, kTrailerMagic.data(), kTrailerMagic.size()) == 0) {
      const std::uint64_t at = get_u64(trailer);
      LogRecord record;
      std::uint64_t after = 0;
      std::string problem;
      reader.data_end_ = reader.size_ - kTrailerBytes;
      if (at < kFileHeaderBytes || at >= reader.data_end_) {
        reader.index_problem_ = "the trailer points at offset " + std::to_string(at) + ", outside the file";
        reader.data_end_ = reader.size_;
      } else if (!reader.read_at(at, &record, &after, &problem)) {
        reader.index_problem_ = "index record at offset " + std::to_string(at) + ": " + problem;
      } else if (record.type != RecordType::index) {
        reader.index_problem_ = "the trailer points at a " + std::string(to_string(record.type)) + " record, not the index";
      } else {
        proto::log::Index index;
        if (index.ParseFromString(record.payload)) {
          reader.index_ = std::move(index);
          reader.data_end_ = at;
        } else {
          reader.index_problem_ = "index record at offset " + std::to_string(at) + " does not parse";
        }
      }
    } else {
      reader.index_problem_ = "no index (the log was not closed: a crash or a kill?)";
    }
  } else {
    reader.index_problem_ = "no index (the log was not closed: a crash or a kill?)";
  }
  LogRecord first;
  std::uint64_t next = 0;
  std::string problem;
  if (!reader.read_at(kFileHeaderBytes, &first, &next, &problem)) {
    return Error{"'" + path + "': offset " + std::to_string(kFileHeaderBytes) + ": the header record is damaged: " + problem};
  }
  if (first.type != RecordType::header) {
    return Error{"'" + path + "': offset 12: the first record is a " + std::string(to_string(first.type)) +
                 " record, not the header"};
  }
  if (!reader.header_.ParseFromString(first.payload)) {
    return Error{"'" + path + "': offset 12: the header record does not parse"};
  }
  if (reader.header_.robots_size() > kMaxHeaderRobots) {
    return Error{"'" + path + "': offset 12: the header lists " + std::to_string(reader.header_.robots_size()) +
                 " robots; a log holds at most " + std::to_string(kMaxHeaderRobots)};
  }
  for (const proto::log::RobotInfo& robot : reader.header_.robots()) {
    if (robot.description().axis_angles_rad_size() > kMaxHeaderWheels) {
      return Error{"'" + path + "': offset 12: robot " + robot.team() + " " + std::to_string(robot.number()) + " has " +
                   std::to_string(robot.description().axis_angles_rad_size()) + " wheels; a log holds at most " +
                   std::to_string(kMaxHeaderWheels)};
    }
  }
  reader.position_ = next;
  return reader;
}

LogReader::LogReader(LogReader&& other) noexcept { *this = std::move(other); }

LogReader& LogReader::operator=(LogReader&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    fd_ = std::exchange(other.fd_, -1);
    size_ = other.size_;
    data_end_ = other.data_end_;
    header_ = std::move(other.header_);
    index_ = std::move(other.index_);
    index_problem_ = std::move(other.index_problem_);
    position_ = other.position_;
    stop_ = std::move(other.stop_);
  }
  return *this;
}

LogReader::~LogReader() {
  if (fd_ >= 0) ::close(fd_);
}

bool LogReader::pread_all(std::uint64_t offset, void* out, std::size_t bytes) const {
  std::size_t done = 0;
  while (done < bytes) {
    const ssize_t n = ::pread(fd_, static_cast<char*>(out) + done, bytes - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

bool LogReader::read_at(std::uint64_t offset, LogRecord* record, std::uint64_t* next, std::string* problem) {
  const std::uint64_t end = offset < data_end_ ? data_end_ : size_;
  if (offset + kRecordHeaderBytes > end) {
    *problem = "cut short inside a record's header (" + std::to_string(end - offset) + " of 9 bytes)";
    return false;
  }
  std::uint8_t head[kRecordHeaderBytes];
  if (!pread_all(offset, head, sizeof head)) {
    *problem = std::string("read error: ") + std::strerror(errno);
    return false;
  }
  const std::uint32_t length = get_u32(head);
  const std::uint8_t type = head[4];
  if (!is_known(type & static_cast<std::uint8_t>(~kCompressedBit))) {
    *problem = "unknown record type " + std::to_string(type) + " (a damaged byte?)";
    return false;
  }
  const auto kind = static_cast<RecordType>(type & ~kCompressedBit);
  if (length > kMaxRecordBytes || length > max_payload_bytes(kind) + 64) {
    *problem = "record length " + std::to_string(length) + " is beyond the format's limit for a " +
               std::string(to_string(kind)) + " record (a damaged byte?)";
    return false;
  }
  if (offset + kRecordHeaderBytes + length > end) {
    *problem = "cut short inside a " + std::string(to_string(static_cast<RecordType>(type & ~kCompressedBit))) +
               " record (" + std::to_string(end - offset - kRecordHeaderBytes) + " of " + std::to_string(length) +
               " payload bytes)";
    return false;
  }
  std::string body(length, '\0');
  if (length > 0 && !pread_all(offset + kRecordHeaderBytes, body.data(), length)) {
    *problem = std::string("read error: ") + std::strerror(errno);
    return false;
  }
  std::uint32_t crc = crc32(std::span<const std::uint8_t>(&head[4], 1));
  crc = crc32(std::span(reinterpret_cast<const std::uint8_t*>(body.data()), body.size()), crc);
  if (crc != get_u32(head + 5)) {
    *problem = "checksum mismatch (the record is damaged)";
    return false;
  }
  record->type = static_cast<RecordType>(type & ~kCompressedBit);
  record->offset = offset;
  if ((type & kCompressedBit) != 0) {
    if (body.size() < 4) {
      *problem = "compressed record without its length";
      return false;
    }
    const std::uint32_t raw = get_u32(reinterpret_cast<const std::uint8_t*>(body.data()));
    if (raw > max_payload_bytes(kind)) {
      *problem = "compressed " + std::string(to_string(kind)) + " record claims " + std::to_string(raw) +
                 " bytes, beyond the format's limit of " + std::to_string(max_payload_bytes(kind));
      return false;
    }
    record->payload.assign(raw, '\0');
    uLongf size = raw;
    if (uncompress(reinterpret_cast<Bytef*>(record->payload.data()), &size,
                   reinterpret_cast<const Bytef*>(body.data()) + 4, static_cast<uLong>(body.size() - 4)) != Z_OK ||
        size != raw) {
      *problem = "compressed record does not inflate";
      return false;
    }
  } else {
    record->payload = std::move(body);
  }
  *next = offset + kRecordHeaderBytes + length;
  return true;
}

void LogReader::seek(std::uint64_t offset) {
  position_ = offset;
  stop_ = {};
}

bool LogReader::next(LogRecord* record) {
  if (!stop_.reason.empty()) return false;
  if (position_ == data_end_) {
    stop_ = {true, position_, index_ ? "end of log" : "end of the data (the log has no index: " + index_problem_ + ")"};
    return false;
  }
  std::string problem;
  std::uint64_t after = 0;
  if (!read_at(position_, record, &after, &problem)) {
    stop_ = {false, position_, problem};
    return false;
  }
  if (record->type == RecordType::index) {
    stop_ = {true, position_, "end of log"};
    return false;
  }
  position_ = after;
  return true;
}

}  // namespace omni::replay
