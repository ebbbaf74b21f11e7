#pragma once
// Writes a .omlog as the match runs. The tick thread hands over serialised records;
// a writer thread compresses, frames and writes them, so the tick never waits on the
// disk. The hand-over buffer is bounded: when it is full, append() waits (a record is
// never dropped). Whatever reaches write(2) survives a killed server; the writer
// thread writes at least every flush_interval_s of wall time.
//
// A write that fails (disk full, no permission, an I/O error) is sticky: every later
// append() and close() returns the error, naming the file, the offset and the reason,
// and the server stops the match.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "kinematics/result.hpp"
#include "proto/match_log.pb.h"
#include "replay/format/log_format.hpp"

namespace omni::replay {

struct LogWriterOptions {
  std::size_t max_buffered_bytes = 32u << 20;  ///< hand-over buffer; append() waits beyond it
  double flush_interval_s = 0.1;               ///< the writer thread writes at least this often
  bool compress = true;                        ///< zlib (level 1) where it makes a record smaller
};

struct LogWriterStats {
  std::uint64_t records = 0;
  std::uint64_t payload_bytes = 0;   ///< before compression
  std::uint64_t file_bytes = 0;      ///< written so far
  std::uint64_t append_waits = 0;    ///< times append() found the buffer full
  double writer_cpu_s = 0.0;         ///< CPU time of the writer thread (known once it has stopped)
};

class LogWriter {
 public:
  /// Creates (truncates) the file and writes the magic, version and header record.
  /// Errors: the file cannot be created or written.
  static Result<std::unique_ptr<LogWriter>> open(const std::string& path, const proto::log::LogHeader& header,
                                                 const LogWriterOptions& options = {});
  ~LogWriter();  ///< stops the thread; an unclosed log stays readable (no index)
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  /// Queues a record. keyframe_tick: this record is a keyframe at that control tick (the
  /// index will point at it). Errors: an earlier write failed; the record is too large.
  Status append(RecordType type, std::string payload, std::optional<std::uint64_t> keyframe_tick = std::nullopt);
  Status append(RecordType type, const google::protobuf::MessageLite& message,
                std::optional<std::uint64_t> keyframe_tick = std::nullopt);

  /// Writes everything queued, then the index (with `end`) and the trailer, and closes
  /// the file. Errors as append().
  Status close(const proto::log::LogEnd& end);

  /// The sticky error, if any (cheap; for the tick thread to poll).
  Status status() const;
  LogWriterStats stats() const;
  const std::string& path() const { return path_; }

 private:
  struct Pending {
    RecordType type;
    std::string payload;
    std::optional<std::uint64_t> keyframe_tick;
  };
  LogWriter(std::string path, int fd, const LogWriterOptions& options);
  void run();
  bool write_all(const std::string& bytes);  // on the writer thread (or before it starts)
  void frame(const Pending& record, std::string* out);

  std::string path_;
  int fd_ = -1;
  LogWriterOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable wake_writer_;
  std::condition_variable space_;
  std::deque<Pending> queue_;
  std::size_t queued_bytes_ = 0;
  bool stopping_ = false;
  bool writing_ = false;  // the writer thread holds records taken from the queue
  std::optional<Error> error_;
  LogWriterStats stats_;
  std::uint64_t offset_ = 0;  // writer thread only (after open)
  std::vector<proto::log::IndexEntry> index_;  // writer thread only
  std::thread thread_;
  bool closed_ = false;
};

}  // namespace omni::replay
