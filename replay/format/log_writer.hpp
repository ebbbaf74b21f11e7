#pragma once
// Writes a .omlog as the match runs. The tick thread hands over serialised records
// through a single-producer, single-consumer ring (no lock on the tick thread's path); a
// writer thread at normal priority compresses, frames and writes them. The hand-over is
// bounded by play not yet on disk: append() waits while the records waiting span more
// than max_unwritten_play_s of play (and by count and bytes), so the file never trails
// the match by more than that — a killed server loses at most that much, and a write
// error is noticed within it. A record is never dropped. Whatever reaches write(2)
// survives a killed server; the writer also writes at least every flush_interval_s.
//
// A write that fails (disk full, no permission, an I/O error) is sticky: every later
// append() and close() returns the error, naming the file, the offset and the reason,
// and the server stops the match.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/result.hpp"
#include "proto/match_log.pb.h"
#include "replay/format/log_format.hpp"

namespace omni::replay {

struct LogWriterOptions {
  std::size_t max_buffered_bytes = 32u << 20;  ///< hand-over buffer; append() waits beyond it
  double max_unwritten_play_s = 0.5;           ///< append() waits while more play than this is not yet written [s]
  double flush_interval_s = 0.1;               ///< the writer thread writes at least this often [s of wall time]
  bool compress = true;                        ///< zlib (level 1) where it makes a record smaller
};

struct LogWriterStats {
  std::uint64_t records = 0;
  std::uint64_t payload_bytes = 0;   ///< before compression
  std::uint64_t file_bytes = 0;      ///< written so far
  std::uint64_t append_waits = 0;    ///< times append() waited for the writer
  double written_play_s = 0.0;       ///< play time of the newest record on disk [s]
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

  /// Stamps the records appended from now on with this play (sim) time [s]. Tick thread.
  void set_play_time(double play_time_s) { play_time_s_ = play_time_s; }

  /// The sticky error, if any (cheap; for the tick thread to poll).
  Status status() const;
  LogWriterStats stats() const;
  const std::string& path() const { return path_; }

 private:
  struct Pending {
    RecordType type{};
    std::string payload;
    std::optional<std::uint64_t> keyframe_tick;
    double play_time_s = 0.0;
  };
  // A power of two. Half a second of an 11 v 11 match is about 60 records, so 256 slots
  // leave room; each slot keeps the buffer of the last record it held, so more slots hold
  // more memory (4096 held 5 MB, measured by Soak.*).
  static constexpr std::size_t kRingSlots = 256;
  LogWriter(std::string path, int fd, const LogWriterOptions& options);
  void run();
  bool write_all(const std::string& bytes);  // on the writer thread (or before it starts)
  void frame(const Pending& record, std::string* out);
  bool must_wait(std::size_t bytes) const;    // tick thread: the ring is full, or holds too much
  // Tick thread: the next ring slot, once there is room for `size` bytes (waiting for the
  // writer if need be); publish() hands it to the writer.
  Result<Pending*> claim(RecordType type, std::size_t size);
  void publish(Pending& slot, RecordType type, std::optional<std::uint64_t> keyframe_tick);
  bool urgent() const;                        // the writer should not wait for its interval

  std::string path_;
  int fd_ = -1;
  LogWriterOptions options_;
  // The ring: the tick thread fills slots and advances head_; the writer thread takes
  // them and advances tail_, then bumps progress_ (what a waiting append() sleeps on).
  std::vector<Pending> ring_;
  std::atomic<std::uint64_t> head_{0};
  std::atomic<std::uint64_t> tail_{0};
  std::atomic<std::uint64_t> progress_{0};
  std::atomic<std::size_t> queued_bytes_{0};
  std::atomic<double> written_play_s_{0.0};
  std::atomic<bool> stopping_{false};
  std::atomic<bool> failed_{false};
  double play_time_s_ = 0.0;  // tick thread
  double first_play_s_ = -1.0;  // tick thread: play time of the first record
  // The writer sleeps on this between batches; the tick thread only notifies it.
  std::mutex wake_mutex_;
  std::condition_variable wake_writer_;
  mutable std::mutex mutex_;  // error_ and the writer's stats
  std::optional<Error> error_;
  LogWriterStats stats_;      // records, payload_bytes, append_waits: tick thread; the rest under mutex_
  std::uint64_t offset_ = 0;  // writer thread only (after open)
  std::vector<proto::log::IndexEntry> index_;  // writer thread only
  std::thread thread_;
  bool closed_ = false;
};

}  // namespace omni::replay
