#include "replay/format/log_writer.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>

namespace omni::replay {
namespace {

std::string file_prefix() {
  std::string bytes(kFileHeaderBytes, '\0');
  for (std::size_t i = 0; i < kLogMagic.size(); ++i) bytes[i] = kLogMagic[i];
  put_u32(reinterpret_cast<std::uint8_t*>(bytes.data()) + 8, kFormatVersion);
  return bytes;
}

}  // namespace

Result<std::unique_ptr<LogWriter>> LogWriter::open(const std::string& path, const proto::log::LogHeader& header,
                                                   const LogWriterOptions& options) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Error{"match log '" + path + "': cannot create it: " + std::strerror(errno)};
  std::unique_ptr<LogWriter> writer(new LogWriter(path, fd, options));
  std::string first = file_prefix();
  writer->frame({RecordType::header, header.SerializeAsString(), std::nullopt}, &first);
  if (!writer->write_all(first)) return *writer->error_;
  writer->stats_.records = 1;
  writer->thread_ = std::thread([w = writer.get()] { w->run(); });
  return writer;
}

LogWriter::LogWriter(std::string path, int fd, const LogWriterOptions& options)
    : path_(std::move(path)), fd_(fd), options_(options), ring_(kRingSlots) {}

LogWriter::~LogWriter() {
  stopping_.store(true);
  {
    std::lock_guard lock(wake_mutex_);
  }
  wake_writer_.notify_one();
  if (thread_.joinable()) thread_.join();
  if (fd_ >= 0) ::close(fd_);
}

Status LogWriter::status() const {
  if (!failed_.load(std::memory_order_acquire)) return Status::success();
  std::lock_guard lock(mutex_);
  return *error_;
}

LogWriterStats LogWriter::stats() const {
  std::lock_guard lock(mutex_);
  LogWriterStats stats = stats_;
  stats.written_play_s = written_play_s_.load();
  return stats;
}

bool LogWriter::must_wait(std::size_t bytes) const {
  const std::uint64_t head = head_.load(std::memory_order_relaxed);
  const std::uint64_t tail = tail_.load(std::memory_order_acquire);
  if (head == tail) return false;  // nothing waiting: always room for one record
  if (head - tail >= kRingSlots) return true;
  if (queued_bytes_.load() + bytes > options_.max_buffered_bytes) return true;
  // Play not yet on disk: from the newest written record (or the first, before any) to now.
  const double written = tail == 0 ? first_play_s_ : written_play_s_.load();
  return play_time_s_ - written > options_.max_unwritten_play_s;
}

bool LogWriter::urgent() const {
  const std::uint64_t head = head_.load(std::memory_order_acquire);
  const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
  if (head == tail) return false;
  if (head - tail >= kRingSlots / 2 || queued_bytes_.load() > options_.max_buffered_bytes / 4) return true;
  const double newest = ring_[(head - 1) % kRingSlots].play_time_s;
  const double written = tail == 0 ? ring_[0].play_time_s : written_play_s_.load();
  return newest - written > options_.max_unwritten_play_s / 2;
}

Status LogWriter::append(RecordType type, const google::protobuf::MessageLite& message,
                         std::optional<std::uint64_t> keyframe_tick) {
  // Serialised straight into its ring slot, whose buffer the slot keeps from record to
  // record: once warm, appending a message allocates nothing.
  const std::size_t size = message.ByteSizeLong();
  Result<Pending*> claimed = claim(type, size);
  if (!claimed) return claimed.error();
  Pending& slot = *claimed.value();
  if (slot.payload.capacity() < size) slot.payload.reserve(std::max<std::size_t>(2 * size, 4096));
  slot.payload.resize(size);
  message.SerializeWithCachedSizesToArray(reinterpret_cast<std::uint8_t*>(slot.payload.data()));
  publish(slot, type, keyframe_tick);
  return Status::success();
}

Status LogWriter::append(RecordType type, std::string payload, std::optional<std::uint64_t> keyframe_tick) {
  Result<Pending*> claimed = claim(type, payload.size());
  if (!claimed) return claimed.error();
  Pending& slot = *claimed.value();
  slot.payload = std::move(payload);
  publish(slot, type, keyframe_tick);
  return Status::success();
}

Result<LogWriter::Pending*> LogWriter::claim(RecordType type, std::size_t size) {
  if (size > max_payload_bytes(type)) {
    return Error{"match log '" + path_ + "': a " + std::string(to_string(type)) + " record of " + std::to_string(size) +
                 " bytes is larger than the format allows"};
  }
  if (Status s = status(); !s) return s.error();
  if (closed_ || stopping_.load()) return Error{"match log '" + path_ + "': already closed"};
  if (first_play_s_ < 0) first_play_s_ = play_time_s_;
  if (must_wait(size)) {
    ++stats_.append_waits;
    for (;;) {
      const std::uint64_t seen = progress_.load();
      if (failed_.load() || !must_wait(size)) break;
      {
        std::lock_guard lock(wake_mutex_);
      }
      wake_writer_.notify_one();
      progress_.wait(seen);  // the writer bumps progress_ after every batch (and on failure)
    }
    if (Status s = status(); !s) return s.error();
  }
  return &ring_[head_.load(std::memory_order_relaxed) % kRingSlots];
}

void LogWriter::publish(Pending& slot, RecordType type, std::optional<std::uint64_t> keyframe_tick) {
  slot.type = type;
  slot.keyframe_tick = keyframe_tick;
  slot.play_time_s = play_time_s_;
  queued_bytes_.fetch_add(slot.payload.size());
  stats_.payload_bytes += slot.payload.size();
  ++stats_.records;
  head_.store(head_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  // The writer wakes by itself every flush interval; only a filling ring hurries it.
  if (urgent()) wake_writer_.notify_one();
}

void LogWriter::frame(const Pending& record, std::string* out) {
  std::uint8_t type = static_cast<std::uint8_t>(record.type);
  const std::string* body = &record.payload;
  std::string compressed;
  if (options_.compress && record.payload.size() >= 128) {
    uLongf size = compressBound(static_cast<uLong>(record.payload.size()));
    compressed.resize(4 + size);
    if (compress2(reinterpret_cast<Bytef*>(compressed.data()) + 4, &size,
                  reinterpret_cast<const Bytef*>(record.payload.data()), static_cast<uLong>(record.payload.size()),
                  1) == Z_OK &&
        size + 4 < record.payload.size()) {
      compressed.resize(4 + size);
      put_u32(reinterpret_cast<std::uint8_t*>(compressed.data()), static_cast<std::uint32_t>(record.payload.size()));
      body = &compressed;
      type |= kCompressedBit;
    }
  }
  std::uint8_t head[kRecordHeaderBytes];
  put_u32(head, static_cast<std::uint32_t>(body->size()));
  head[4] = type;
  std::uint32_t crc = crc32(std::span<const std::uint8_t>(&head[4], 1));
  crc = crc32(std::span(reinterpret_cast<const std::uint8_t*>(body->data()), body->size()), crc);
  put_u32(head + 5, crc);
  if (record.keyframe_tick) {
    proto::log::IndexEntry entry;
    entry.set_tick(*record.keyframe_tick);
    entry.set_offset(offset_ + out->size());
    index_.push_back(entry);
  }
  out->append(reinterpret_cast<const char*>(head), sizeof head);
  out->append(*body);
}

bool LogWriter::write_all(const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string reason = n < 0 ? std::strerror(errno) : "nothing written";
      {
        std::lock_guard lock(mutex_);
        error_ = Error{"match log '" + path_ + "': write failed at offset " + std::to_string(offset_ + done) + ": " + reason};
      }
      failed_.store(true, std::memory_order_release);
      progress_.fetch_add(1);
      progress_.notify_all();
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  offset_ += bytes.size();
  std::lock_guard lock(mutex_);
  stats_.file_bytes = offset_;
  return true;
}

void LogWriter::run() {
  // Normal priority: a writer that only runs on an idle core fell behind by minutes under
  // a CPU-bound tick thread (issue #10, defect 8). The ring bounds how far it may fall.
  const auto interval = std::chrono::duration<double>(options_.flush_interval_s);
  std::string bytes;
  for (;;) {
    {
      std::unique_lock lock(wake_mutex_);
      wake_writer_.wait_for(lock, interval, [&] { return stopping_.load() || urgent(); });
    }
    const bool stop = stopping_.load();
    const std::uint64_t head = head_.load(std::memory_order_acquire);
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    bytes.clear();
    std::size_t taken_bytes = 0;
    double newest_play_s = written_play_s_.load();
    for (std::uint64_t i = tail; i < head; ++i) {
      Pending& record = ring_[i % kRingSlots];
      frame(record, &bytes);
      taken_bytes += record.payload.size();
      newest_play_s = record.play_time_s;
      record.payload.clear();
    }
    const bool ok = bytes.empty() || write_all(bytes);
    if (ok) {
      written_play_s_.store(newest_play_s);
      queued_bytes_.fetch_sub(taken_bytes);
      tail_.store(head, std::memory_order_release);
    }
    progress_.fetch_add(1);
    progress_.notify_all();
    if (!ok || (stop && head_.load() == head)) {
      rusage usage{};
      if (getrusage(RUSAGE_THREAD, &usage) == 0) {
        std::lock_guard lock(mutex_);
        stats_.writer_cpu_s = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                              1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
      }
      return;
    }
  }
}

Status LogWriter::close(const proto::log::LogEnd& end) {
  if (closed_) return Error{"match log '" + path_ + "': already closed"};
  closed_ = true;
  stopping_.store(true);
  {
    std::lock_guard lock(wake_mutex_);
  }
  wake_writer_.notify_one();
  if (thread_.joinable()) thread_.join();
  if (Status s = status(); !s) return s;
  // The writer thread has drained the queue; the rest is written from here.
  proto::log::Index index;
  for (const proto::log::IndexEntry& entry : index_) *index.add_keyframes() = entry;
  *index.mutable_end() = end;
  std::string bytes;
  const std::uint64_t index_offset = offset_;
  frame({RecordType::index, index.SerializeAsString(), std::nullopt}, &bytes);
  std::uint8_t trailer[kTrailerBytes];
  put_u64(trailer, index_offset);
  for (std::size_t i = 0; i < kTrailerMagic.size(); ++i) trailer[8 + i] = static_cast<std::uint8_t>(kTrailerMagic[i]);
  bytes.append(reinterpret_cast<const char*>(trailer), sizeof trailer);
  if (!write_all(bytes)) return status();
  if (::close(fd_) != 0) {
    fd_ = -1;
    return Error{"match log '" + path_ + "': closing failed: " + std::strerror(errno)};
  }
  fd_ = -1;
  return Status::success();
}

}  // namespace omni::replay
