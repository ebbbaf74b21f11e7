#pragma once
// Reads a .omlog: the header, records one by one (checksums verified, compressed ones
// inflated), and the index of a closed log for seeking. Never trusts the file: a cut,
// a flipped byte, a wrong version or a file that is not a log ends reading with the
// offset and the reason (stop()), never with a crash.

#include <cstdint>
#include <optional>
#include <string>

#include "core/result.hpp"
#include "proto/match_log.pb.h"
#include "replay/format/log_format.hpp"

namespace omni::replay {

struct LogRecord {
  RecordType type = RecordType::header;
  std::uint64_t offset = 0;  ///< of the record's first byte
  std::string payload;       ///< inflated
};

/// Why sequential reading ended.
struct ReadStop {
  bool clean = false;        ///< true: the end of a closed log (the index) or of the data
  std::uint64_t offset = 0;  ///< where reading stopped
  std::string reason;        ///< "end of log", "cut short inside a record's header", …
};

class LogReader {
 public:
  /// Opens the file, checks magic and version, reads the header record and, if the log
  /// was closed, its index. Errors: cannot open, not a log, another version, no header.
  static Result<LogReader> open(const std::string& path);
  LogReader(LogReader&&) noexcept;
  LogReader& operator=(LogReader&&) noexcept;
  ~LogReader();

  const proto::log::LogHeader& header() const { return header_; }
  /// The index of a closed log; none when the log was cut short (or its index is damaged:
  /// index_problem() says why).
  const std::optional<proto::log::Index>& index() const { return index_; }
  const std::string& index_problem() const { return index_problem_; }
  std::uint64_t file_size() const { return size_; }
  const std::string& path() const { return path_; }

  /// The next record after the header (or after seek()). False at the end or at damage;
  /// then stop() says where and why. Index records are not returned.
  bool next(LogRecord* record);
  const ReadStop& stop() const { return stop_; }
  /// Continues sequential reading at a record's offset (from the index).
  void seek(std::uint64_t offset);
  std::uint64_t position() const { return position_; }

 private:
  LogReader() = default;
  /// Reads the record at `offset`; false with *problem set when it is damaged.
  bool read_at(std::uint64_t offset, LogRecord* record, std::uint64_t* next, std::string* problem);
  bool pread_all(std::uint64_t offset, void* out, std::size_t bytes) const;

  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
  std::uint64_t data_end_ = 0;  ///< where the index record starts in a closed log (else size)
  proto::log::LogHeader header_;
  std::optional<proto::log::Index> index_;
  std::string index_problem_;
  std::uint64_t position_ = 0;
  ReadStop stop_;
};

}  // namespace omni::replay
