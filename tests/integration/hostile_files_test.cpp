// omniteam replay on crafted files (issue #10, defect 9): what a reader allocates is
// bounded by what the format allows, whatever the file claims. Each file is read by the
// real binary; its peak resident memory stays under 200 MB and it stops with the reason.

#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "proto/match_log.pb.h"
#include "proto/ssl/ssl_vision.pb.h"
#include "replay/format/frame_codec.hpp"
#include "replay/format/log_format.hpp"
#include "replay/format/log_writer.hpp"
#include "tools/child_process.hpp"
#include "temp_files.hpp"

namespace omni {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using tools::ChildProcess;
using testing_support::temp_path;

constexpr long kBudgetKiB = 200 * 1024;

void put_be(std::string* out, std::uint64_t value, int bytes) {
  for (int i = bytes - 1; i >= 0; --i) out->push_back(static_cast<char>((value >> (8 * i)) & 0xff));
}

struct ReplayRun {
  int code = -1;
  long peak_kib = 0;
  std::string text;
};

ReplayRun replay(const std::vector<std::string>& arguments) {
  std::vector<std::string> argv = {OMNITEAM, "replay"};
  argv.insert(argv.end(), arguments.begin(), arguments.end());
#if defined(__SANITIZE_ADDRESS__)
  // ASan holds freed memory in a quarantine (256 MB by default): the budget is the
  // program's own, so the sanitizer build keeps a small one.
  const std::vector<std::string> environment = {"ASAN_OPTIONS=quarantine_size_mb=16"};
#else
  const std::vector<std::string> environment;
#endif
  ChildProcess child(argv, "hostile", environment);
  ReplayRun run;
  run.code = child.wait(300.0);
  run.peak_kib = child.peak_rss_kib();
  run.text = child.output() + child.errors();
  return run;
}

// Appends `count` frame records whose zlib body claims 60 MB each (zeros compress
// 1000:1); returns the offset of the first.
std::uint64_t append_zlib_bomb_frames(const std::string& path, int count) {
  const std::string zeros(60u << 20, '\0');
  uLongf size = compressBound(static_cast<uLong>(zeros.size()));
  std::string compressed(size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(compressed.data()), &size, reinterpret_cast<const Bytef*>(zeros.data()),
                static_cast<uLong>(zeros.size()), 9) != Z_OK) {
    return 0;
  }
  compressed.resize(size);
  std::string body(4, '\0');
  replay::put_u32(reinterpret_cast<std::uint8_t*>(body.data()), static_cast<std::uint32_t>(zeros.size()));
  body += compressed;
  std::uint8_t head[replay::kRecordHeaderBytes];
  replay::put_u32(head, static_cast<std::uint32_t>(body.size()));
  head[4] = static_cast<std::uint8_t>(replay::RecordType::frame) | replay::kCompressedBit;
  std::uint32_t crc = replay::crc32(std::span<const std::uint8_t>(&head[4], 1));
  crc = replay::crc32(std::span(reinterpret_cast<const std::uint8_t*>(body.data()), body.size()), crc);
  replay::put_u32(head + 5, crc);
  const std::uint64_t at = std::filesystem::file_size(path);
  std::ofstream file(path, std::ios::binary | std::ios::app);
  for (int k = 0; k < count; ++k) {
    file.write(reinterpret_cast<const char*>(head), sizeof head);
    file << body;
  }
  return at;
}

// Writes a log of `frames` unchanged frames of `robots` robots with 8 wheels each.
bool write_long_log(const std::string& path, int robots, int frames) {
  proto::log::LogHeader header;
  header.set_source("omniteam");
  header.mutable_settings()->set_control_period_s(0.001);
  header.mutable_settings()->set_robots_per_team(static_cast<std::uint32_t>(robots / 2));
  for (int r = 0; r < robots; ++r) {
    proto::log::RobotInfo& info = *header.add_robots();
    info.set_team(r < robots / 2 ? "blue" : "yellow");
    info.set_number(static_cast<std::uint32_t>(r % (robots / 2)));
    for (int w = 0; w < replay::kMaxFrameWheels; ++w) info.mutable_description()->add_axis_angles_rad(0.5 + 0.7 * w);
  }
  auto opened = replay::LogWriter::open(path, header);
  if (!opened) return false;
  auto writer = std::move(opened).value();
  replay::FrameEncoder encoder(frames);
  replay::WorldFrame frame;
  frame.robots.resize(static_cast<std::size_t>(robots));
  for (replay::RobotFrame& robot : frame.robots) robot.wheel_count = replay::kMaxFrameWheels;
  for (int k = 0; k < frames; ++k) {
    frame.tick = 17u * static_cast<std::uint64_t>(k);
    frame.time_s = static_cast<double>(frame.tick) * 0.001;
    writer->set_play_time(frame.time_s);
    if (!writer->append(replay::RecordType::frame, encoder.encode(frame), k == 0 ? std::optional<std::uint64_t>(0) : std::nullopt)) {
      return false;
    }
  }
  proto::log::LogEnd end;
  end.set_frames(static_cast<std::uint64_t>(frames));
  end.set_duration_s(frame.time_s);
  return writer->close(end).ok();
}

TEST(HostileFiles, ThirtyThousandFramesOf64RobotsAreStreamedByEveryReplayTool) {
  // Unchanged difference frames compress to a few bytes each, but each decodes to 64
  // robots of 8 wheels (about 20 KB): held whole, this log would take 600 MB.
  const std::string path = temp_path("long.omlog");
  constexpr int kRobots = 64;
  constexpr int kFrames = 30000;
  // Written by a child process: a forked child's peak RSS counts what its parent held when
  // it forked, and this process is the parent of every tool measured below.
  const pid_t writer = ::fork();
  if (writer == 0) ::_exit(write_long_log(path, kRobots, kFrames) ? 0 : 1);
  int status = -1;
  ASSERT_EQ(::waitpid(writer, &status, 0), writer);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the log could not be written";
  std::printf("log of %d frames: %llu bytes\n", kFrames, static_cast<unsigned long long>(std::filesystem::file_size(path)));
  const std::string html = temp_path("long.html");
  const std::string ssl = temp_path("long.ssl.log");
  const std::vector<std::vector<std::string>> tools = {{path},
                                                       {path, "--html", html},
                                                       {path, "--export-ssl", ssl},
                                                       {path, "--at", "400s"},
                                                       {path, "--robot", "blue:3", "--from", "0", "--to", "600"},
                                                       {ssl},
                                                       {ssl, "--at", "400s"}};
  for (const auto& arguments : tools) {
    std::string named;
    for (const std::string& a : arguments) named += " " + a;
    SCOPED_TRACE("omniteam replay" + named);
    const ReplayRun run = replay(arguments);
    EXPECT_EQ(run.code, 0) << run.text.substr(0, 400);
    EXPECT_LT(run.peak_kib, kBudgetKiB) << "peak RSS " << run.peak_kib << " KiB";
    std::printf("omniteam replay%s: peak RSS %ld KiB\n", named.c_str(), run.peak_kib);
  }
  EXPECT_GT(std::filesystem::file_size(html), 1000u);
  std::remove(path.c_str());
  std::remove(html.c_str());
  std::remove(ssl.c_str());
}

TEST(HostileFiles, AnSslLogWithEveryCameraAndRobotIdStaysBounded) {
  // 12 000 small vision packets, each from a new camera with robots of huge ids, each a
  // frame later than the last: the import used to keep every camera and every id.
  const std::string path = temp_path("ids.log");
  std::string bytes = "SSL_LOG_FILE";
  put_be(&bytes, 1, 4);
  for (std::uint32_t k = 0; k < 12000; ++k) {
    proto::ssl::SSL_WrapperPacket packet;
    proto::ssl::SSL_DetectionFrame* d = packet.mutable_detection();
    d->set_frame_number(k);
    d->set_t_capture(k / 60.0);
    d->set_t_sent(k / 60.0);
    d->set_camera_id(k * 7919u);
    for (std::uint32_t r = 0; r < 3; ++r) {
      proto::ssl::SSL_DetectionRobot* robot = d->add_robots_blue();
      robot->set_robot_id(k * 3 + r);
      robot->set_confidence(1);
      robot->set_x(0);
      robot->set_y(0);
      robot->set_pixel_x(0);
      robot->set_pixel_y(0);
    }
    const std::string payload = packet.SerializeAsString();
    put_be(&bytes, static_cast<std::uint64_t>(k) * 17'000'000ull, 8);
    put_be(&bytes, 4, 4);  // vision 2014
    put_be(&bytes, payload.size(), 4);
    bytes += payload;
  }
  { std::ofstream(path, std::ios::binary) << bytes; }
  const ReplayRun run = replay({path});
  EXPECT_EQ(run.code, 0) << run.text;
  EXPECT_LT(run.peak_kib, kBudgetKiB) << "peak RSS " << run.peak_kib << " KiB";
  std::printf("peak RSS %ld KiB\n", run.peak_kib);
  std::remove(path.c_str());
}

TEST(HostileFiles, AnSslLogWhoseReceiveTimesSpanTheWholeInt64RangeReadsWithFiniteTimes) {
  // Found by the ssl_log fuzz target: the difference of two int64 receive times overflowed
  // (undefined behaviour, caught by UBSan in the sanitizer build).
  const std::string path = temp_path("times.log");
  std::string bytes = "SSL_LOG_FILE";
  put_be(&bytes, 1, 4);
  proto::ssl::SSL_WrapperPacket packet;
  packet.mutable_detection()->set_frame_number(1);
  packet.mutable_detection()->set_t_capture(0);
  packet.mutable_detection()->set_t_sent(0);
  packet.mutable_detection()->set_camera_id(0);
  const std::string payload = packet.SerializeAsString();
  for (std::uint64_t time : {std::uint64_t{0x7fffffffffffffff}, std::uint64_t{0x8000000000000000}, std::uint64_t{0}}) {
    put_be(&bytes, time, 8);
    put_be(&bytes, 4, 4);  // vision 2014
    put_be(&bytes, payload.size(), 4);
    bytes += payload;
  }
  { std::ofstream(path, std::ios::binary) << bytes; }
  const ReplayRun run = replay({path, "--summary-json", "-"});
  EXPECT_EQ(run.code, 0) << run.text.substr(0, 400);
  EXPECT_THAT(run.text, Not(HasSubstr("runtime error")));
  EXPECT_THAT(run.text, HasSubstr("\"records\": 3")) << "every message read";
  EXPECT_THAT(run.text, HasSubstr("\"complete\": true"));
  std::remove(path.c_str());
}

TEST(HostileFiles, ASparseHalfGigabyteSslLogIsStreamedNotLoaded) {
  const std::string path = temp_path("sparse.log");
  {
    std::ofstream file(path, std::ios::binary);
    std::string prefix = "SSL_LOG_FILE";
    put_be(&prefix, 1, 4);
    file << prefix;
  }
  std::filesystem::resize_file(path, 512ull << 20);  // zeros: empty messages of an unknown type
  const ReplayRun run = replay({path, "--summary-json", "-"});
  EXPECT_EQ(run.code, 0) << run.text.substr(0, 400);
  EXPECT_LT(run.peak_kib, kBudgetKiB) << "peak RSS " << run.peak_kib << " KiB: the file was loaded whole";
  std::remove(path.c_str());
}

TEST(HostileFiles, AMatchLogRecordThatInflatesBeyondItsTypesLimitIsRefusedWithItsOffset) {
  const std::string path = temp_path("bomb.omlog");
  proto::log::LogHeader header;
  header.set_source("omniteam");
  { auto writer = replay::LogWriter::open(path, header).value(); }  // header only, unclosed
  // Built in a function: the child's peak RSS counts what this process holds when it forks.
  const std::uint64_t at = append_zlib_bomb_frames(path, 20);
  ASSERT_GT(at, 0u);
  const ReplayRun run = replay({path});
  EXPECT_LT(run.peak_kib, kBudgetKiB) << "peak RSS " << run.peak_kib << " KiB";
  std::printf("peak RSS %ld KiB\n", run.peak_kib);
  EXPECT_THAT(run.text, HasSubstr("offset " + std::to_string(at)));
  EXPECT_THAT(run.text, HasSubstr("beyond the format's limit"));
  std::remove(path.c_str());
}

}  // namespace
}  // namespace omni
