// The .omlog format on its own: framing, checksums, compression, index, frame and
// control-block encoding, and a reader that survives any damage.

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "replay/format/control_codec.hpp"
#include "replay/format/frame_codec.hpp"
#include "replay/format/log_reader.hpp"
#include "replay/format/log_writer.hpp"

namespace omni::replay {
namespace {

using ::testing::HasSubstr;

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("omniteam_fmt_" + std::to_string(::getpid()) + "_" + name)).string();
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

proto::log::LogHeader test_header(int robots = 3, int wheels = 4) {
  proto::log::LogHeader header;
  header.set_source("omniteam");
  header.set_software("omniteam test");
  header.mutable_settings()->set_control_period_s(0.001);
  for (int r = 0; r < robots; ++r) {
    proto::log::RobotInfo& info = *header.add_robots();
    info.set_team(r % 2 == 0 ? "blue" : "yellow");
    info.set_number(static_cast<std::uint32_t>(r / 2));
    for (int w = 0; w < wheels; ++w) info.mutable_description()->add_axis_angles_rad(w);
  }
  header.set_keyframe_interval(10);
  return header;
}

WorldFrame test_frame(std::uint64_t tick, int robots, int wheels) {
  WorldFrame f;
  f.tick = tick;
  f.time_s = static_cast<double>(tick) * 0.001;
  f.state_hash = 0x1234567890abcdefull ^ tick;
  f.blue_goals = static_cast<int>(tick / 1000);
  f.game_state = 2;
  for (int r = 0; r < robots; ++r) {
    RobotFrame robot;
    robot.x_m = 0.001 * static_cast<double>(tick) + r;
    robot.y_m = -1.0 + 0.0005 * static_cast<double>(tick);
    robot.orientation_rad = std::remainder(0.01 * static_cast<double>(tick), 6.283185307179586);
    robot.vx_mps = 1.25;
    robot.health = r % 5;
    robot.slip_residual_mps = 0.01 * r;
    robot.wheel_count = wheels;
    for (int w = 0; w < wheels; ++w) {
      robot.wheel_speed_radps[static_cast<std::size_t>(w)] = 10.0 * w - 0.01 * static_cast<double>(tick);
      robot.voltage_v[static_cast<std::size_t>(w)] = 3.3 * w;
      robot.current_a[static_cast<std::size_t>(w)] = -0.2 * w;
    }
    f.robots.push_back(robot);
  }
  f.ball = {0.5, -0.25, 2.0, 0.0};
  return f;
}

// A small log: frames every 17 ticks, control blocks between them, an event now and then.
struct WrittenLog {
  std::vector<WorldFrame> frames;  // quantised, as a reader must return them
  std::uint64_t records = 0;
};

WrittenLog write_test_log(const std::string& path, int frames, bool close = true, LogWriterOptions options = {}) {
  const proto::log::LogHeader header = test_header();
  auto writer = LogWriter::open(path, header, options);
  EXPECT_TRUE(writer.ok());
  WrittenLog log;
  FrameEncoder encoder(10);
  ControlBlockEncoder control({4, 4, 4});
  for (int k = 0; k < frames; ++k) {
    const std::uint64_t tick = 17u * static_cast<std::uint64_t>(k);
    const WorldFrame frame = test_frame(tick, 3, 4);
    const proto::log::Frame record = encoder.encode(frame);
    EXPECT_TRUE(writer.value()->append(RecordType::frame, record, record.keyframe() ? std::optional(tick) : std::nullopt).ok());
    log.frames.push_back(quantised(frame));
    for (std::uint64_t t = tick; t < tick + 17; ++t) {
      control.begin_tick(t);
      for (int r = 0; r < 3; ++r) {
        const std::int32_t duties[4] = {static_cast<std::int32_t>(t % 100), -5, r, 4096};
        control.add_answer(r, duties, 0.0, false, 0, proto::AgentStatus{}, false);
      }
    }
    EXPECT_TRUE(writer.value()->append(RecordType::control, control.take()).ok());
    log.records += 2;
    if (k % 7 == 3) {
      proto::log::Events events;
      proto::log::Event& e = *events.add_events();
      e.set_kind("goal");
      e.set_time_s(frame.time_s);
      EXPECT_TRUE(writer.value()->append(RecordType::events, events).ok());
      ++log.records;
    }
  }
  if (close) {
    proto::log::LogEnd end;
    end.set_frames(static_cast<std::uint64_t>(frames));
    end.set_ended("final whistle");
    EXPECT_TRUE(writer.value()->close(end).ok());
  }
  return log;
}

// Reads every frame sequentially; returns them and the reader's stop.
std::vector<WorldFrame> read_all_frames(LogReader& reader, std::uint64_t* records = nullptr) {
  FrameDecoder decoder({4, 4, 4}, 0.001);
  std::vector<WorldFrame> frames;
  LogRecord record;
  std::uint64_t count = 0;
  while (reader.next(&record)) {
    ++count;
    if (record.type != RecordType::frame) continue;
    proto::log::Frame frame;
    if (!frame.ParseFromString(record.payload)) break;
    WorldFrame decoded;
    if (!decoder.decode(frame, &decoded).ok()) break;
    frames.push_back(decoded);
  }
  if (records != nullptr) *records = count;
  return frames;
}

TEST(LogFormat, Crc32IsTheIeeeChecksum) {
  const std::string text = "123456789";
  EXPECT_EQ(crc32(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size())), 0xCBF43926u);
}

TEST(LogFormat, ClosedLogReadsBackEveryRecordWithItsIndexAndEnd) {
  const std::string path = temp_path("closed.omlog");
  const WrittenLog written = write_test_log(path, 120);
  Result<LogReader> reader = LogReader::open(path);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  EXPECT_EQ(reader.value().header().software(), "omniteam test");
  ASSERT_TRUE(reader.value().index().has_value()) << reader.value().index_problem();
  EXPECT_EQ(reader.value().index()->keyframes_size(), 12);  // every 10th of 120 frames
  EXPECT_EQ(reader.value().index()->end().ended(), "final whistle");
  std::uint64_t records = 0;
  const std::vector<WorldFrame> frames = read_all_frames(reader.value(), &records);
  EXPECT_EQ(records, written.records);
  ASSERT_EQ(frames.size(), written.frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(frames[i], written.frames[i]) << "frame " << i;
  EXPECT_TRUE(reader.value().stop().clean);
  EXPECT_EQ(reader.value().stop().reason, "end of log");
  std::remove(path.c_str());
}

TEST(LogFormat, CompressionMakesRecordsSmallerAndReadsTheSame) {
  const std::string packed = temp_path("packed.omlog");
  const std::string plain = temp_path("plain.omlog");
  write_test_log(packed, 60);
  LogWriterOptions options;
  options.compress = false;
  write_test_log(plain, 60, true, options);
  EXPECT_LT(std::filesystem::file_size(packed), std::filesystem::file_size(plain));
  Result<LogReader> a = LogReader::open(packed);
  Result<LogReader> b = LogReader::open(plain);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(read_all_frames(a.value()), read_all_frames(b.value()));
  std::remove(packed.c_str());
  std::remove(plain.c_str());
}

TEST(LogFormat, SeekingThroughTheIndexGivesTheSameFramesAsReadingFromTheStart) {
  const std::string path = temp_path("seek.omlog");
  const WrittenLog written = write_test_log(path, 95);
  Result<LogReader> reader = LogReader::open(path);
  ASSERT_TRUE(reader.ok());
  const auto& keyframes = reader.value().index()->keyframes();
  for (int k = 0; k < keyframes.size(); ++k) {
    reader.value().seek(keyframes[k].offset());
    const std::vector<WorldFrame> frames = read_all_frames(reader.value());
    const std::size_t first = static_cast<std::size_t>(k) * 10;
    ASSERT_EQ(frames.size(), written.frames.size() - first);
    EXPECT_EQ(frames.front().tick, keyframes[k].tick());
    for (std::size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(frames[i], written.frames[first + i]);
  }
  std::remove(path.c_str());
}

TEST(LogFormat, AnUnclosedLogReadsUpToItsEndAndSaysItHasNoIndex) {
  const std::string path = temp_path("unclosed.omlog");
  {
    const WrittenLog written = write_test_log(path, 30, false);  // the writer is destroyed unclosed
    (void)written;
  }
  Result<LogReader> reader = LogReader::open(path);
  ASSERT_TRUE(reader.ok());
  EXPECT_FALSE(reader.value().index().has_value());
  EXPECT_THAT(reader.value().index_problem(), HasSubstr("not closed"));
  EXPECT_EQ(read_all_frames(reader.value()).size(), 30u);
  EXPECT_TRUE(reader.value().stop().clean);
  EXPECT_THAT(reader.value().stop().reason, HasSubstr("no index"));
  std::remove(path.c_str());
}

TEST(LogFormat, NotALogWrongVersionAndMissingFilesAreClearErrors) {
  const std::string path = temp_path("bad.omlog");
  write_file(path, "this is a text file, not a log\n");
  Result<LogReader> text = LogReader::open(path);
  ASSERT_FALSE(text.ok());
  EXPECT_THAT(text.error().message, HasSubstr("not an omniteam match log"));
  EXPECT_THAT(text.error().message, HasSubstr("offset 0"));
  write_file(path, "OMN");
  ASSERT_FALSE(LogReader::open(path).ok());
  std::string future(kLogMagic.begin(), kLogMagic.end());
  future += std::string("\x07\x00\x00\x00", 4);
  write_file(path, future);
  Result<LogReader> version = LogReader::open(path);
  ASSERT_FALSE(version.ok());
  EXPECT_THAT(version.error().message, HasSubstr("version 7"));
  EXPECT_THAT(version.error().message, HasSubstr("offset 8"));
  // A header that asks for more robots than a log can hold.
  {
    auto writer = LogWriter::open(path, test_header(65));
    ASSERT_TRUE(writer.ok());
    ASSERT_TRUE(writer.value()->close({}).ok());
  }
  Result<LogReader> crowded = LogReader::open(path);
  ASSERT_FALSE(crowded.ok());
  EXPECT_THAT(crowded.error().message, HasSubstr("65 robots"));
  Result<LogReader> missing = LogReader::open(temp_path("does_not_exist.omlog"));
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.error().message, HasSubstr("cannot open"));
  Result<LogReader> directory = LogReader::open(std::filesystem::temp_directory_path().string());
  ASSERT_FALSE(directory.ok());
  std::remove(path.c_str());
}

TEST(LogFormat, ALogCutAtAHundredRandomOffsetsReadsUpToTheCutAndSaysWhere) {
  const std::string path = temp_path("cut_source.omlog");
  const WrittenLog written = write_test_log(path, 80);
  const std::string bytes = read_file(path);
  std::mt19937_64 random(20261215);
  std::uniform_int_distribution<std::size_t> offset(0, bytes.size() - 1);
  const std::string cut_path = temp_path("cut.omlog");
  int opened = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const std::size_t cut = offset(random);
    write_file(cut_path, bytes.substr(0, cut));
    Result<LogReader> reader = LogReader::open(cut_path);
    if (!reader.ok()) {
      // Only a cut inside the file header or the header record may refuse the file.
      EXPECT_LT(cut, 200u) << reader.error().message;
      EXPECT_FALSE(reader.error().message.empty());
      continue;
    }
    ++opened;
    const std::vector<WorldFrame> frames = read_all_frames(reader.value());
    const ReadStop& stop = reader.value().stop();
    EXPECT_LE(stop.offset, cut) << "cut " << cut;
    EXPECT_FALSE(stop.reason.empty());
    // Every whole frame before the cut is there, and equal to what was written.
    ASSERT_LE(frames.size(), written.frames.size());
    for (std::size_t i = 0; i < frames.size(); ++i) ASSERT_EQ(frames[i], written.frames[i]);
    EXPECT_GE(stop.offset + kRecordHeaderBytes + 4096, cut) << "stopped far before the cut: " << stop.reason;
  }
  EXPECT_GT(opened, 90);
  std::remove(path.c_str());
  std::remove(cut_path.c_str());
}

TEST(LogFormat, FlippedBytesAreCaughtByTheChecksumsAndNeverCrashTheReader) {
  const std::string path = temp_path("flip_source.omlog");
  write_test_log(path, 60);
  const std::string bytes = read_file(path);
  std::mt19937_64 random(7);
  std::uniform_int_distribution<std::size_t> offset(0, bytes.size() - 1);
  const std::string flipped_path = temp_path("flipped.omlog");
  int caught = 0;
  for (int trial = 0; trial < 100; ++trial) {
    std::string damaged = bytes;
    const std::size_t at = offset(random);
    damaged[at] = static_cast<char>(damaged[at] ^ (1 << (trial % 8)));
    write_file(flipped_path, damaged);
    Result<LogReader> reader = LogReader::open(flipped_path);
    if (!reader.ok()) continue;
    const std::vector<WorldFrame> frames = read_all_frames(reader.value());
    const ReadStop& stop = reader.value().stop();
    if (!stop.clean) {
      ++caught;
      EXPECT_LE(stop.offset, at);
    }
    EXPECT_LE(frames.size(), 60u);
  }
  // A flip inside the index or the trailer leaves the records readable (the reader scans);
  // anywhere else it stops reading at the damaged record.
  EXPECT_GT(caught, 50);
  std::remove(path.c_str());
  std::remove(flipped_path.c_str());
}

TEST(LogWriter, ADiskThatIsFullIsAnErrorNamingTheFileOffsetAndReason) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full on this machine";
  Result<std::unique_ptr<LogWriter>> writer = LogWriter::open("/dev/full", test_header());
  ASSERT_FALSE(writer.ok());
  EXPECT_THAT(writer.error().message, HasSubstr("/dev/full"));
  EXPECT_THAT(writer.error().message, HasSubstr("offset 0"));
  EXPECT_THAT(writer.error().message, HasSubstr("No space left on device"));
}

TEST(LogWriter, ADirectoryThatDoesNotExistIsAnError) {
  Result<std::unique_ptr<LogWriter>> writer = LogWriter::open(temp_path("no_such_dir") + "/match.omlog", test_header());
  ASSERT_FALSE(writer.ok());
  EXPECT_THAT(writer.error().message, HasSubstr("cannot create"));
  EXPECT_THAT(writer.error().message, HasSubstr("No such file or directory"));
}

TEST(LogWriter, ABoundedBufferMakesAppendWaitButLosesNothing) {
  const std::string path = temp_path("bounded.omlog");
  LogWriterOptions options;
  options.max_buffered_bytes = 4096;  // a few records
  options.flush_interval_s = 0.001;
  const WrittenLog written = write_test_log(path, 200, true, options);
  Result<LogReader> reader = LogReader::open(path);
  ASSERT_TRUE(reader.ok());
  EXPECT_EQ(read_all_frames(reader.value()), written.frames);
  std::remove(path.c_str());
}

TEST(LogWriter, WritesReachTheFileWithinTheFlushIntervalWithoutClosing) {
  const std::string path = temp_path("flush.omlog");
  LogWriterOptions options;
  options.flush_interval_s = 0.05;
  auto writer = LogWriter::open(path, test_header(), options);
  ASSERT_TRUE(writer.ok());
  const auto before = std::filesystem::file_size(path);
  FrameEncoder encoder(10);
  ASSERT_TRUE(writer.value()->append(RecordType::frame, encoder.encode(test_frame(0, 3, 4)), 0).ok());
  // Polled, bounded: the writer thread wakes at least every 50 ms.
  for (int i = 0; i < 200 && std::filesystem::file_size(path) == before; ++i) usleep(5000);
  EXPECT_GT(std::filesystem::file_size(path), before);
  std::remove(path.c_str());
}

TEST(FrameCodec, DifferenceFramesNeedTheirKeyframeAndReproduceTheQuantisedFrame) {
  FrameEncoder encoder(3);
  FrameDecoder decoder({4, 4}, 0.001);
  std::vector<proto::log::Frame> records;
  for (int k = 0; k < 7; ++k) records.push_back(encoder.encode(test_frame(100u * static_cast<std::uint64_t>(k), 2, 4)));
  EXPECT_TRUE(records[0].keyframe());
  EXPECT_FALSE(records[1].keyframe());
  EXPECT_TRUE(records[3].keyframe());
  WorldFrame out;
  EXPECT_FALSE(decoder.decode(records[1], &out).ok());  // no keyframe yet
  for (int k = 0; k < 7; ++k) {
    ASSERT_TRUE(decoder.decode(records[static_cast<std::size_t>(k)], &out).ok());
    EXPECT_EQ(out, quantised(test_frame(100u * static_cast<std::uint64_t>(k), 2, 4)));
  }
  // Resolution: 1 mm.
  EXPECT_NEAR(out.robots[1].x_m, test_frame(600, 2, 4).robots[1].x_m, 0.0005);
  FrameDecoder wrong({4}, 0.001);
  Status s = wrong.decode(records[0], &out);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.error().message, HasSubstr("header's robots need"));
}

TEST(ControlCodec, OutputsRoundTripTickByTickWithExtrasOnlyWhenTheyChange) {
  ControlBlockEncoder encoder({4, 3});
  proto::AgentStatus failed;
  failed.add_wheel_health(proto::WHEEL_HEALTH_OK);
  failed.add_wheel_health(proto::WHEEL_HEALTH_FAILED);
  failed.add_wheel_health(proto::WHEEL_HEALTH_OK);
  failed.add_wheel_health(proto::WHEEL_HEALTH_OK);
  failed.mutable_capability()->set_speed_scale(0.5);
  for (std::uint64_t t = 10; t < 30; ++t) {
    encoder.begin_tick(t);
    const std::int32_t a[4] = {static_cast<std::int32_t>(t), -static_cast<std::int32_t>(t), 0, 4096};
    encoder.add_answer(0, a, t == 20 ? 3.0 : 0.0, false, 0, t >= 25 ? failed : proto::AgentStatus{}, false);
    if (t % 3 != 0) {
      const std::int32_t b[3] = {1, 2, static_cast<std::int32_t>(t * t)};
      encoder.add_answer(1, b, 0.0, true, t % 2, proto::AgentStatus{}, t == 29);
    }
  }
  const proto::log::ControlBlock block = encoder.take();
  EXPECT_EQ(block.ticks(), 20u);
  EXPECT_TRUE(encoder.empty());
  // Robot 0: first answer, the kick at 20 and back, the failure at 25. Robot 1: first, the
  // lag changes, the refusal.
  EXPECT_LT(block.extras_size(), 20);
  ControlBlockDecoder decoder({4, 3});
  ASSERT_TRUE(decoder.load(block).ok());
  for (std::uint64_t t = 10; t < 30; ++t) {
    ASSERT_TRUE(decoder.has_tick());
    EXPECT_EQ(decoder.tick(), t);
    decoder.advance();
    ASSERT_TRUE(decoder.received(0));
    EXPECT_EQ(decoder.answer(0).duty[0], static_cast<std::int32_t>(t));
    EXPECT_EQ(decoder.answer(0).duty[1], -static_cast<std::int32_t>(t));
    EXPECT_EQ(decoder.answer(0).duty[3], 4096);
    EXPECT_EQ(decoder.answer(0).kick_speed_mps, t == 20 ? 3.0 : 0.0);
    EXPECT_EQ(decoder.answer(0).status.wheel_health_size(), t >= 25 ? 4 : 0);
    EXPECT_EQ(decoder.answer(0).status.has_capability(), t >= 25);
    EXPECT_EQ(decoder.received(1), t % 3 != 0);
    if (t % 3 != 0) {
      EXPECT_EQ(decoder.answer(1).duty[2], static_cast<std::int32_t>(t * t));
      EXPECT_EQ(decoder.answer(1).output_tick_lag, t % 2);
      EXPECT_EQ(decoder.answer(1).refused, t == 29);
      EXPECT_TRUE(decoder.answer(1).dribbler_on);
    }
  }
  EXPECT_FALSE(decoder.has_tick());
  // The next block must continue at tick 30.
  proto::log::ControlBlock gap = block;
  gap.set_first_tick(50);
  Status s = decoder.load(gap);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.error().message, HasSubstr("tick 30 was expected"));
  // Numbers that do not match the flags are refused, not read past the end.
  proto::log::ControlBlock short_block = block;
  short_block.mutable_duty_delta()->RemoveLast();
  ControlBlockDecoder fresh({4, 3});
  EXPECT_FALSE(fresh.load(short_block).ok());
}

TEST(ControlCodec, AnswersThatDoNotFitTheRobotAreRefusedAtLoad) {
  // A log is outside input: the same bytes that crashed the monitor over the link
  // (issue #10, defect 2) must be refused when a block is loaded, naming what is wrong.
  ControlBlockEncoder encoder({4});
  encoder.begin_tick(0);
  const std::int32_t duties[4] = {0, 0, 0, 0};
  proto::AgentStatus status;
  for (int w = 0; w < 4; ++w) status.add_wheel_health(proto::WHEEL_HEALTH_OK);
  status.mutable_capability()->set_speed_scale(1.0);
  encoder.add_answer(0, duties, 0.0, false, 0, status, false);
  const proto::log::ControlBlock good = encoder.take();
  ASSERT_EQ(good.extras_size(), 1);
  for (int numbers : {0, 8, 9, 10, 12, 30, 150}) {
    proto::log::ControlBlock block = good;
    for (int i = 0; i < numbers; ++i) block.mutable_extras(0)->mutable_capability()->add_achievable_motions(0.5);
    ControlBlockDecoder decoder({4});
    const Status s = decoder.load(block);
    const bool fits = numbers % 3 == 0 && numbers <= 9;
    EXPECT_EQ(s.ok(), fits) << numbers << " numbers";
    if (!fits) {
      EXPECT_THAT(s.error().message, HasSubstr("achievable_motions")) << numbers << " numbers";
    }
  }
  proto::log::ControlBlock extra_wheels = good;
  extra_wheels.mutable_extras(0)->add_wheel_health(proto::WHEEL_HEALTH_OK);
  ControlBlockDecoder decoder({4});
  const Status s = decoder.load(extra_wheels);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.error().message, HasSubstr("wheel_health"));
}

TEST(LogWriter, UnderACpuBoundTickThreadTheFileTrailsTheMatchByAtMostTheBound) {
  // Issue #10, defect 8: a writer thread that only ran on an idle core fell behind by
  // minutes. Here both cores are kept busy by other threads and the tick thread appends as
  // fast as it can: the play on disk must never be more than max_unwritten_play_s (plus the
  // one record in hand) behind what was appended.
  const std::string path = temp_path("bounded_play.omlog");
  LogWriterOptions options;
  options.max_unwritten_play_s = 0.5;
  proto::log::LogHeader header;
  header.set_source("test");
  Result<std::unique_ptr<LogWriter>> writer = LogWriter::open(path, header, options);
  ASSERT_TRUE(writer.ok()) << writer.error().message;
  std::atomic<bool> stop{false};
  std::vector<std::thread> load;
  for (int i = 0; i < 2; ++i) {
    load.emplace_back([&stop] {
      volatile double x = 1.0;
      while (!stop.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
    });
  }
  std::mt19937 random(5);
  std::string payload(4000, '\0');
  constexpr double kFrame_s = 1.0 / 60;
  constexpr int kFrames = 60 * 30;  // 30 s of play
  double worst_lag_s = 0.0;
  for (int k = 0; k < kFrames; ++k) {
    for (char& c : payload) c = static_cast<char>(random() & 0x0f);  // compressible, not trivially
    const double play_s = k * kFrame_s;
    writer.value()->set_play_time(play_s);
    ASSERT_TRUE(writer.value()->append(RecordType::frame, payload).ok());
    worst_lag_s = std::max(worst_lag_s, play_s - writer.value()->stats().written_play_s);
  }
  stop = true;
  for (std::thread& t : load) t.join();
  EXPECT_LE(worst_lag_s, options.max_unwritten_play_s + kFrame_s + 1e-9);
  EXPECT_GT(worst_lag_s, 0.0) << "the writer does run behind the tick thread";
  // What the bound promises a killed server: the file already holds all but the last 0.5 s.
  Result<LogReader> reader = LogReader::open(path);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  LogRecord record;
  int frames_on_disk = 0;
  while (reader.value().next(&record)) frames_on_disk += record.type == RecordType::frame;
  EXPECT_GE(frames_on_disk, kFrames - static_cast<int>(std::ceil((options.max_unwritten_play_s + kFrame_s) / kFrame_s)) - 1);
  ASSERT_TRUE(writer.value()->close({}).ok());
  std::remove(path.c_str());
}

}  // namespace
}  // namespace omni::replay
