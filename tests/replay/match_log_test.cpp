// Recorded matches (in-process agents, the real match runtime and the real log files):
// round trip, seeking, re-simulation, the SSL log format, the viewer page.

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "proto/ssl/ssl_referee.pb.h"
#include "proto/ssl/ssl_simulation_synchronous.pb.h"
#include "proto/ssl/ssl_vision.pb.h"
#include "replay/format/log_reader.hpp"
#include "replay/format/log_writer.hpp"
#include "replay/tools/html_viewer.hpp"
#include "replay/tools/recording.hpp"
#include "replay/tools/seek.hpp"
#include "replay/tools/ssl_log.hpp"
#include "replay/tools/summary.hpp"
#include "replay/tools/verify.hpp"
#include "server/harness/inproc_link.hpp"
#include "server/harness/rig.hpp"
#include "server/record/match_log.hpp"
#include "server/record/match_recorder.hpp"
#include "server/run/match_runner.hpp"
#include "server/runtime/robot_description.hpp"
#include "server/runtime/tick_loop.hpp"
#include "tests/server/ssl_test_peer.hpp"

namespace omni::replay {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("omniteam_log_" + std::to_string(::getpid()) + "_" + name)).string();
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream content;
  content << in.rdbuf();
  return content.str();
}

// One recorded match shared by the tests: 3 v 3, 20 s, a motor failure at 8 s.
class RecordedMatch : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    path_ = new std::string(temp_path("match.omlog"));
    server::MatchRunOptions options;
    options.match.robots_per_team = 3;
    options.match.referee.half_s = 10.0;
    options.inproc_agents = true;
    options.faults = {"blue:1:motor2:open@8s"};
    options.log_path = *path_;
    options.progress_interval_s = 0;
    Result<nlohmann::json> result = server::run_match(options, server::MatchRunHooks::in_process(server::inproc_agents()));
    ASSERT_TRUE(result.ok()) << result.error().message;
    summary_ = new nlohmann::json(result.value());
  }
  static void TearDownTestSuite() {
    std::remove(path_->c_str());
    delete path_;
    delete summary_;
  }
  static std::string* path_;
  static nlohmann::json* summary_;
};
std::string* RecordedMatch::path_ = nullptr;
nlohmann::json* RecordedMatch::summary_ = nullptr;

TEST_F(RecordedMatch, TheLogReadsBackWithEveryRecordFrameAndEvent) {
  const nlohmann::json& log = (*summary_)["log"];
  ASSERT_TRUE(log.is_object());
  EXPECT_EQ(log["bytes"].get<std::uint64_t>(), std::filesystem::file_size(*path_));
  Result<Recording> recording = read_recording(*path_, {}, KeepFrames::yes);
  ASSERT_TRUE(recording.ok()) << recording.error().message;
  const Recording& r = recording.value();
  EXPECT_TRUE(r.stop.clean) << r.stop.reason;
  // Both count the header record.
  EXPECT_EQ(r.records, log["records"].get<std::uint64_t>());
  EXPECT_EQ(r.frames.size(), log["frames"].get<std::uint64_t>());
  EXPECT_EQ(r.events.size(), log["events"].get<std::uint64_t>());
  ASSERT_TRUE(r.end.has_value());
  EXPECT_EQ(r.end->ended(), "final whistle");
  EXPECT_EQ(r.end->frames(), r.frames.size());
  // One frame per vision period (17 ticks), from tick 0.
  ASSERT_GT(r.frames.size(), 1000u);  // 20 s at 17 ms
  for (std::size_t i = 0; i < r.frames.size(); ++i) ASSERT_EQ(r.frames[i].tick, 17 * i);
  // The last frame agrees with the server's own summary.
  EXPECT_EQ(r.frames.back().blue_goals, (*summary_)["score"]["blue"].get<int>());
  EXPECT_EQ(r.frames.back().yellow_goals, (*summary_)["score"]["yellow"].get<int>());
  // The header describes the match.
  EXPECT_EQ(r.header.settings().robots_per_team(), 3u);
  EXPECT_EQ(r.header.settings().blue_strategy(), "basic");
  ASSERT_EQ(r.header.robots_size(), 6);
  EXPECT_EQ(r.header.robots(4).team(), "yellow");
  EXPECT_EQ(r.header.robots(4).number(), 1u);
  EXPECT_EQ(r.header.robots(0).description().axis_angles_rad_size(), 4);
  // The fault, its detection and the adaptation are events; so are the goals.
  bool fault = false, detected = false, kickoff = false;
  for (const proto::log::Event& e : r.events) {
    if (e.kind() == "fault" && e.team() == "blue" && e.robot() == 1) fault = true;
    if (e.kind() == "health" && e.team() == "blue" && e.robot() == 1 && e.detail().find("motor 2 failed") != std::string::npos) {
      detected = true;
      EXPECT_GT(e.time_s(), 8.0);
      EXPECT_LT(e.time_s(), 8.5);
    }
    kickoff |= e.kind() == "kickoff";
  }
  EXPECT_TRUE(fault);
  EXPECT_TRUE(detected);
  EXPECT_TRUE(kickoff);
  // The failed wheel shows in the frames: its agent reports it, the monitor degrades the robot.
  const WorldFrame& late = r.frames.back();
  EXPECT_EQ(late.robots[1].wheel_health[1], proto::WHEEL_HEALTH_FAILED);
  EXPECT_EQ(late.robots[1].health, 2);  // degraded
  EXPECT_EQ(late.robots[1].current_a[1], 0.0);  // an open motor carries no current
}

TEST_F(RecordedMatch, SeekingThroughTheIndexGivesTheFrameReadingFromTheStartGives) {
  Result<Recording> recording = read_recording(*path_, {}, KeepFrames::yes);
  ASSERT_TRUE(recording.ok());
  const std::vector<WorldFrame>& frames = recording.value().frames;
  for (double t : {0.0, 0.5, 7.99, 8.0, 10.0, 12.345, 17.2, 19.9, 1000.0}) {
    Result<SeekResult> seek = frame_at(*path_, t);
    ASSERT_TRUE(seek.ok()) << seek.error().message;
    EXPECT_TRUE(seek.value().used_index);
    // At most one keyframe interval decoded (plus the one after the moment).
    EXPECT_LE(seek.value().frames_decoded, 61u);
    const WorldFrame* expected = &frames.front();
    for (const WorldFrame& f : frames) {
      if (f.time_s <= t + 1e-9) expected = &f;
    }
    EXPECT_EQ(seek.value().frame, *expected) << "t = " << t;
  }
}

TEST_F(RecordedMatch, ARobotSeriesCoversTheIntervalFromTheIndex) {
  Result<RobotSeries> series = robot_series(*path_, "blue:1", 7.5, 9.0);
  ASSERT_TRUE(series.ok()) << series.error().message;
  ASSERT_GE(series.value().samples.size(), 85u);
  EXPECT_GE(series.value().samples.front().time_s, 7.5);
  EXPECT_LE(series.value().samples.back().time_s, 9.0);
  EXPECT_EQ(series.value().samples.front().robot.wheel_health[1], proto::WHEEL_HEALTH_OK);
  EXPECT_EQ(series.value().samples.back().robot.wheel_health[1], proto::WHEEL_HEALTH_FAILED);
  EXPECT_FALSE(robot_series(*path_, "green:1", 0, 1).ok());
  EXPECT_FALSE(robot_series(*path_, "blue:9", 0, 1).ok());
  EXPECT_FALSE(robot_series(*path_, "blue:1", 5, 1).ok());
  EXPECT_EQ(parse_time("41.5s").value(), 41.5);
  EXPECT_EQ(parse_time("1:05").value(), 65.0);
  EXPECT_FALSE(parse_time("soon").ok());
}

TEST_F(RecordedMatch, VerifyReSimulatesEveryFrameWithIdenticalStateHashes) {
  Result<VerifyReport> report = verify_log(*path_);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_TRUE(report.value().matches) << report.value().divergence;
  EXPECT_EQ(report.value().frames_checked, report.value().frames_in_log);
  EXPECT_EQ(report.value().frames_checked, (*summary_)["log"]["frames"].get<std::uint64_t>());
  EXPECT_NEAR(report.value().sim_time_s, 20.0, 0.05);
}

// Copies the log record by record, changing one agent output (one wheel's duty of one
// robot in the control block that holds `tick`).
// Copies a log record by record through `edit` (which may change a record's payload),
// with the header as `edit_header` leaves it; keyframes stay keyframes.
void copy_log(const std::string& from, const std::string& to, const std::function<void(proto::log::LogHeader&)>& edit_header,
              const std::function<void(LogRecord&)>& edit) {
  Result<LogReader> reader = LogReader::open(from);
  ASSERT_TRUE(reader.ok());
  proto::log::LogHeader header = reader.value().header();
  if (edit_header) edit_header(header);
  auto writer = LogWriter::open(to, header);
  ASSERT_TRUE(writer.ok());
  LogRecord record;
  while (reader.value().next(&record)) {
    if (edit) edit(record);
    std::optional<std::uint64_t> keyframe;
    if (record.type == RecordType::frame) {
      proto::log::Frame frame;
      ASSERT_TRUE(frame.ParseFromString(record.payload));
      if (frame.keyframe()) keyframe = frame.tick();
    }
    ASSERT_TRUE(writer.value()->append(record.type, record.payload, keyframe).ok());
  }
  ASSERT_TRUE(writer.value()->close(reader.value().index()->end()).ok());
}

void alter_one_output(const std::string& from, const std::string& to, std::uint64_t tick) {
  bool altered = false;
  copy_log(from, to, {}, [&](LogRecord& record) {
    if (record.type != RecordType::control || altered) return;
    proto::log::ControlBlock block;
    ASSERT_TRUE(block.ParseFromString(record.payload));
    if (block.first_tick() <= tick && tick < block.first_tick() + block.ticks()) {
      // The first duty of the block: robot 0's (or the first answering robot's) wheel 1.
      block.set_duty_delta(0, block.duty_delta(0) + 400);
      record.payload = block.SerializeAsString();
      altered = true;
    }
  });
  ASSERT_TRUE(altered);
}

TEST_F(RecordedMatch, VerifyFailsAtTheFirstDivergenceWhenOneRecordedOutputIsAltered) {
  const std::string altered = temp_path("altered.omlog");
  alter_one_output(*path_, altered, 5000);
  Result<VerifyReport> report = verify_log(altered);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_FALSE(report.value().matches);
  // The frames before the altered tick still match; the first one after it does not.
  const std::uint64_t first_bad_frame = (5000 / 17) + 1;
  EXPECT_LE(report.value().frames_checked, first_bad_frame + 1);
  EXPECT_GE(report.value().frames_checked, first_bad_frame - 1);
  EXPECT_THAT(report.value().divergence, HasSubstr("t = 5.0"));
  EXPECT_THAT(report.value().divergence, HasSubstr("state hash"));
  EXPECT_THAT(report.value().divergence, HasSubstr("recorded"));
  EXPECT_THAT(report.value().divergence, HasSubstr("re-simulated"));
  std::remove(altered.c_str());
}

TEST_F(RecordedMatch, EveryToolReadsADamagedLogUpToTheDamageWithoutCrashing) {
  std::ifstream in(*path_, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Result<Recording> whole = read_recording(*path_, {}, KeepFrames::yes);
  ASSERT_TRUE(whole.ok());
  std::mt19937_64 random(99);
  std::uniform_int_distribution<std::size_t> offset(0, bytes.size() - 1);
  const std::string damaged_path = temp_path("damaged.omlog");
  for (int trial = 0; trial < 24; ++trial) {
    std::string damaged = bytes;
    const std::size_t at = offset(random);
    if (trial % 2 == 0) {
      damaged.resize(at);  // cut
    } else {
      damaged[at] = static_cast<char>(damaged[at] ^ 0x10);  // one flipped bit
    }
    std::ofstream(damaged_path, std::ios::binary | std::ios::trunc).write(damaged.data(), static_cast<std::streamsize>(damaged.size()));
    Result<Recording> r = read_recording(damaged_path, {}, KeepFrames::yes);
    if (!r.ok()) {
      EXPECT_FALSE(r.error().message.empty());
      continue;
    }
    // What was read is what was recorded, up to where reading stopped.
    ASSERT_LE(r.value().frames.size(), whole.value().frames.size());
    for (std::size_t i = 0; i < r.value().frames.size(); ++i) ASSERT_EQ(r.value().frames[i], whole.value().frames[i]);
    if (!r.value().stop.clean) {
      EXPECT_LE(r.value().stop.offset, at);
    }
    (void)summary_text(r.value());
    (void)html_viewer(r.value());
    Result<SeekResult> seek = frame_at(damaged_path, 9.5);
    if (seek.ok()) {
      EXPECT_LE(seek.value().frame.time_s, 9.5 + 1e-9);
    }
    if (trial % 6 == 1) {
      // The re-simulation matches every frame the damaged log still holds.
      Result<VerifyReport> verify = verify_log(damaged_path);
      ASSERT_TRUE(verify.ok()) << verify.error().message;
      EXPECT_TRUE(verify.value().matches || verify.value().frames_checked == 0) << verify.value().divergence;
    }
  }
  std::remove(damaged_path.c_str());
}

TEST_F(RecordedMatch, SummaryNamesTeamsScoreEventsAndHealthHistory) {
  Result<Recording> recording = read_recording(*path_, {}, KeepFrames::yes);
  ASSERT_TRUE(recording.ok());
  const nlohmann::json j = summary_json(recording.value());
  for (const char* key : {"schema", "score", "sim_time_s", "frames", "events", "robots", "goals", "blue", "yellow"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_NEAR(j["sim_time_s"].get<double>(), 20.0, 0.05);
  EXPECT_EQ(j["frames"].get<std::size_t>(), recording.value().frames.size());
  EXPECT_EQ(j["score"], (*summary_)["score"]);
  const std::string text = summary_text(recording.value());
  EXPECT_THAT(text, HasSubstr("blue (basic) v yellow (formation)"));
  EXPECT_THAT(text, HasSubstr("motor 2 failed"));
  EXPECT_THAT(text, HasSubstr("Robots (health history)"));
  EXPECT_THAT(text, HasSubstr("complete"));
}

TEST_F(RecordedMatch, TheToolsReadFramesStreamedInOrderWithTheHeaderCompleteFromTheFirst) {
  Result<Recording> kept = read_recording(*path_, {}, KeepFrames::yes);
  ASSERT_TRUE(kept.ok());
  std::vector<WorldFrame> streamed;
  Result<Recording> recording = read_recording(*path_, [&](const proto::log::LogHeader& header, const WorldFrame& frame) {
    EXPECT_EQ(header.robots_size(), kept.value().header.robots_size());
    streamed.push_back(frame);
  });
  ASSERT_TRUE(recording.ok());
  EXPECT_TRUE(recording.value().frames.empty()) << "a streamed read keeps no frames";
  EXPECT_EQ(recording.value().frame_count, kept.value().frames.size());
  EXPECT_EQ(streamed, kept.value().frames);
  ASSERT_TRUE(recording.value().last_frame.has_value());
  EXPECT_EQ(*recording.value().last_frame, kept.value().frames.back());
  EXPECT_EQ(*recording.value().first_frame, kept.value().frames.front());

  // The SSL export frame by frame writes the very bytes of the whole-recording export, and
  // its import (two passes) hands out each frame with every robot already in the header.
  const std::string whole = temp_path("whole.log");
  const std::string streamed_path = temp_path("streamed.log");
  ASSERT_TRUE(export_ssl_log(kept.value(), whole).ok());
  Result<SslLogWriter> writer = SslLogWriter::create(streamed_path);
  ASSERT_TRUE(writer.ok());
  for (const WorldFrame& frame : streamed) writer.value().add(kept.value().header, frame);
  ASSERT_TRUE(writer.value().finish(kept.value().end.has_value()).ok());
  EXPECT_EQ(read_file(whole), read_file(streamed_path));
  int first_robots = -1;
  Result<Recording> imported = read_recording(streamed_path, [&](const proto::log::LogHeader& header, const WorldFrame& frame) {
    if (first_robots < 0) first_robots = header.robots_size();
    EXPECT_EQ(frame.robots.size(), static_cast<std::size_t>(header.robots_size()));
  });
  ASSERT_TRUE(imported.ok());
  EXPECT_EQ(first_robots, imported.value().header.robots_size());
  EXPECT_EQ(first_robots, kept.value().header.robots_size());
  std::remove(whole.c_str());
  std::remove(streamed_path.c_str());
}

TEST_F(RecordedMatch, SslExportThenImportGivesTheSamePositionsToTheMillimetre) {
  Result<Recording> recording = read_recording(*path_, {}, KeepFrames::yes);
  ASSERT_TRUE(recording.ok());
  const std::string ssl = temp_path("match.log");
  ASSERT_TRUE(export_ssl_log(recording.value(), ssl).ok());
  Result<LogKind> kind = detect_log_kind(ssl);
  ASSERT_TRUE(kind.ok());
  EXPECT_EQ(kind.value(), LogKind::ssl);
  Result<Recording> imported = read_recording(ssl, {}, KeepFrames::yes);
  ASSERT_TRUE(imported.ok()) << imported.error().message;
  const Recording& in = imported.value();
  EXPECT_TRUE(in.stop.clean) << in.stop.reason;
  ASSERT_EQ(in.frames.size(), recording.value().frames.size());
  ASSERT_EQ(in.header.robots_size(), 6);
  EXPECT_NEAR(in.header.field().length_m(), 9.0, 1e-9);
  EXPECT_EQ(in.header.settings().blue_strategy(), "basic");
  for (std::size_t k = 0; k < in.frames.size(); ++k) {
    const WorldFrame& a = recording.value().frames[k];
    const WorldFrame& b = in.frames[k];
    ASSERT_NEAR(a.time_s, b.time_s, 1e-6);
    ASSERT_NEAR(a.ball.x_m, b.ball.x_m, 0.001);
    ASSERT_NEAR(a.ball.y_m, b.ball.y_m, 0.001);
    EXPECT_EQ(a.blue_goals, b.blue_goals);
    for (int r = 0; r < 6; ++r) {
      // The imported robots are ordered blue by id, then yellow: the same order here.
      const auto i = static_cast<std::size_t>(r);
      ASSERT_EQ(a.robots[i].present, b.robots[i].present) << "frame " << k << " robot " << r;
      if (!a.robots[i].present) continue;
      ASSERT_NEAR(a.robots[i].x_m, b.robots[i].x_m, 0.001);
      ASSERT_NEAR(a.robots[i].y_m, b.robots[i].y_m, 0.001);
      // SSL orientations are −π … π: the same angle, maybe a turn apart.
      ASSERT_NEAR(std::remainder(a.robots[i].orientation_rad - b.robots[i].orientation_rad, 2 * std::numbers::pi), 0.0, 1e-3);
    }
  }
  // The goals come back as events from the referee messages.
  int goals = 0;
  for (const proto::log::Event& e : in.events) goals += e.kind() == "goal";
  EXPECT_EQ(goals, (*summary_)["score"]["blue"].get<int>() + (*summary_)["score"]["yellow"].get<int>());
  // Cut anywhere, an SSL log reads up to the cut and says where it stopped.
  std::ifstream whole(ssl, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(whole)), std::istreambuf_iterator<char>());
  const std::string cut_path = temp_path("match_cut.log");
  for (int k = 1; k <= 20; ++k) {
    const std::size_t cut = bytes.size() * static_cast<std::size_t>(k) / 21 + static_cast<std::size_t>(k);
    std::ofstream(cut_path, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(cut));
    Result<Recording> partial = read_recording(cut_path, {}, KeepFrames::yes);
    ASSERT_TRUE(partial.ok()) << partial.error().message;
    EXPECT_LE(partial.value().stop.offset, cut);
    EXPECT_LE(partial.value().frames.size(), in.frames.size());
    if (!partial.value().stop.clean) {
      EXPECT_THAT(partial.value().stop.reason, HasSubstr("cut short"));
    }
  }
  std::remove(cut_path.c_str());
  // Seeking works on SSL logs too.
  Result<SeekResult> seek = frame_at(ssl, 12.0);
  ASSERT_TRUE(seek.ok());
  EXPECT_NEAR(seek.value().frame.time_s, 12.0, 0.02);
  std::remove(ssl.c_str());
}

TEST_F(RecordedMatch, TheViewerPageIsSelfContainedAndHoldsTheMatch) {
  Result<Recording> recording = read_recording(*path_, {}, KeepFrames::yes);
  ASSERT_TRUE(recording.ok());
  const std::string page = html_viewer(recording.value());
  EXPECT_THAT(page, HasSubstr("<canvas id=\"field\""));
  EXPECT_THAT(page, HasSubstr("id=\"slider\""));
  EXPECT_THAT(page, Not(HasSubstr("http://")));
  EXPECT_THAT(page, Not(HasSubstr("https://")));
  EXPECT_THAT(page, Not(HasSubstr("<script src")));
  EXPECT_THAT(page, Not(HasSubstr("<link")));
  // The data cannot end its script element early.
  const auto data = page.find("<script id=\"data\"");
  const auto end = page.find("</script>", data);
  EXPECT_EQ(page.find('<', data + 20), end);
}

TEST(SslLog, CamerasAreMergedRefereeMessagesBecomeEventsAndDamageIsReported) {
  const std::string path = temp_path("hand_made.log");
  std::string bytes = "SSL_LOG_FILE";
  const auto be32 = [&](std::uint32_t v) { for (int i = 3; i >= 0; --i) bytes.push_back(static_cast<char>((v >> (8 * i)) & 0xff)); };
  const auto be64 = [&](std::uint64_t v) { for (int i = 7; i >= 0; --i) bytes.push_back(static_cast<char>((v >> (8 * i)) & 0xff)); };
  const auto message = [&](std::uint64_t ns, int type, const std::string& payload) {
    be64(ns);
    be32(static_cast<std::uint32_t>(type));
    be32(static_cast<std::uint32_t>(payload.size()));
    bytes += payload;
  };
  be32(1);
  const std::uint64_t base = 1'700'000'000'000'000'000ull;
  for (int k = 0; k < 10; ++k) {
    for (std::uint32_t camera = 0; camera < 2; ++camera) {
      proto::ssl::SSL_WrapperPacket packet;
      proto::ssl::SSL_DetectionFrame& d = *packet.mutable_detection();
      d.set_camera_id(camera);
      d.set_frame_number(static_cast<std::uint32_t>(k));
      proto::ssl::SSL_DetectionRobot& robot = camera == 0 ? *d.add_robots_blue() : *d.add_robots_yellow();
      robot.set_robot_id(camera == 0 ? 3 : 7);
      robot.set_x(camera == 0 ? -1000.0f - 10.0f * static_cast<float>(k) : 2000.0f);
      robot.set_y(500.0f);
      robot.set_orientation(1.0f);
      if (camera == 1) {
        proto::ssl::SSL_DetectionBall& ball = *d.add_balls();
        ball.set_confidence(0.9f);
        ball.set_x(100.0f * static_cast<float>(k));
        ball.set_y(-200.0f);
      }
      message(base + static_cast<std::uint64_t>(k) * 20'000'000 + camera * 1'000'000, kSslVision2014, packet.SerializeAsString());
    }
    if (k == 5) {
      proto::ssl::Referee referee;
      referee.set_command(proto::ssl::Referee::STOP);
      referee.mutable_blue()->set_name("Tigers");
      referee.mutable_blue()->set_score(1);
      referee.mutable_yellow()->set_name("ER-Force");
      referee.mutable_yellow()->set_score(0);
      message(base + static_cast<std::uint64_t>(k) * 20'000'000 + 5'000'000, kSslReferee2013, referee.SerializeAsString());
    }
  }
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  Result<Recording> recording = read_recording(path, {}, KeepFrames::yes);
  ASSERT_TRUE(recording.ok()) << recording.error().message;
  const Recording& r = recording.value();
  EXPECT_TRUE(r.stop.clean);
  ASSERT_EQ(r.header.robots_size(), 2);
  EXPECT_EQ(r.header.robots(0).team(), "blue");
  EXPECT_EQ(r.header.robots(0).number(), 3u);
  EXPECT_EQ(r.header.robots(1).team(), "yellow");
  EXPECT_EQ(r.header.settings().blue_strategy(), "Tigers");
  ASSERT_EQ(r.frames.size(), 10u);
  const WorldFrame& last = r.frames.back();
  EXPECT_TRUE(last.robots[0].present);
  EXPECT_TRUE(last.robots[1].present);  // from the other camera
  EXPECT_NEAR(last.robots[0].x_m, -1.09, 1e-6);
  EXPECT_NEAR(last.ball.x_m, 0.8, 1e-6);  // the frame of camera 0 at k = 9 merges camera 1's k = 8 ball
  EXPECT_EQ(last.blue_goals, 1);
  bool goal = false;
  for (const proto::log::Event& e : r.events) goal |= e.kind() == "goal" && e.team() == "blue";
  EXPECT_TRUE(goal);
  // Cut in the middle of a message: read up to it, and say where.
  const std::string cut = temp_path("hand_made_cut.log");
  std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() - 5));
  Result<Recording> partial = read_recording(cut, {}, KeepFrames::yes);
  ASSERT_TRUE(partial.ok());
  EXPECT_FALSE(partial.value().stop.clean);
  EXPECT_THAT(partial.value().stop.reason, HasSubstr("cut short"));
  EXPECT_GE(partial.value().frames.size(), 9u);
  // Another version.
  bytes[15] = 2;
  std::ofstream(cut, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  Result<Recording> version = read_recording(cut, {}, KeepFrames::yes);
  ASSERT_FALSE(version.ok());
  EXPECT_THAT(version.error().message, HasSubstr("version 2"));
  std::remove(path.c_str());
  std::remove(cut.c_str());
}

TEST(MatchLog, RunsOfMissedAnswersBecomeLostPacketEvents) {
  server::MatchRunOptions options;
  options.match.robots_per_team = 1;
  options.inproc_agents = true;
  Result<server::MatchSetup> setup = server::setup_match(options);
  ASSERT_TRUE(setup.ok());
  const std::string path = temp_path("lost.omlog");
  auto writer = LogWriter::open(path, server::make_log_header(options, setup.value(), 1.0 / 60));
  ASSERT_TRUE(writer.ok());
  auto recorder = server::MatchRecorder::create(*writer.value(), *setup.value().world, *setup.value().match, {},
                                                options.control_period);
  ASSERT_TRUE(recorder.ok());
  std::vector<proto::WheelOutput> outputs(2);
  // The loop's record of tick t: blue answered, yellow as given.
  auto tick_record = [&](int t, bool yellow, server::OutputFate (&fates)[2]) {
    fates[0] = server::OutputFate::answered;
    fates[1] = yellow ? server::OutputFate::answered : server::OutputFate::missed;
    server::TickRecord record;
    record.tick = static_cast<std::uint64_t>(t);
    record.outputs = outputs;
    record.fates = fates;
    return record;
  };
  for (int t = 0; t < 10; ++t) {
    // Yellow 0 misses ticks 3, 4, 5 and everything from 8 on.
    server::OutputFate fates[2];
    for (auto& out : outputs) out.set_tick(static_cast<std::uint64_t>(t));
    recorder.value()->after_tick(tick_record(t, !(t >= 3 && t <= 5) && t < 8, fates), *setup.value().world);
  }
  ASSERT_TRUE(recorder.value()->finish("test").ok());
  Result<Recording> recording = read_recording(path, {}, KeepFrames::yes);
  ASSERT_TRUE(recording.ok());
  std::vector<proto::log::Event> lost;
  for (const proto::log::Event& e : recording.value().events) {
    if (e.kind() == "lost_packets") lost.push_back(e);
  }
  ASSERT_EQ(lost.size(), 2u);
  EXPECT_EQ(lost[0].team(), "yellow");
  EXPECT_EQ(lost[0].tick(), 3u);
  EXPECT_THAT(lost[0].detail(), HasSubstr("no answer to 3 control tick(s)"));
  EXPECT_EQ(lost[1].tick(), 8u);
  EXPECT_THAT(lost[1].detail(), HasSubstr("2 control tick(s), up to the end"));
  std::remove(path.c_str());
  // In realtime a run shorter than the limit is normal jitter, not an event.
  auto writer2 = LogWriter::open(path, server::make_log_header(options, setup.value(), 1.0 / 60));
  ASSERT_TRUE(writer2.ok());
  auto realtime = server::MatchRecorder::create(*writer2.value(), *setup.value().world, *setup.value().match, {},
                                                options.control_period, 3);
  ASSERT_TRUE(realtime.ok());
  for (int t = 0; t < 10; ++t) {
    server::OutputFate fates[2];
    const bool yellow = t != 2 && !(t >= 5 && t <= 7);  // 1 missed, then 3 missed
    realtime.value()->after_tick(tick_record(t, yellow, fates), *setup.value().world);
  }
  ASSERT_TRUE(realtime.value()->finish("test").ok());
  Result<Recording> second = read_recording(path, {}, KeepFrames::yes);
  ASSERT_TRUE(second.ok());
  int events = 0;
  for (const proto::log::Event& e : second.value().events) {
    if (e.kind() == "lost_packets") {
      ++events;
      EXPECT_EQ(e.tick(), 5u);
    }
  }
  EXPECT_EQ(events, 1);
  std::remove(path.c_str());
}

TEST(MatchLog, AMotorTimeoutInTheWorldBecomesAnEventNamingTheRobot) {
  server::MatchRunOptions options;
  options.match.robots_per_team = 1;
  options.inproc_agents = true;
  Result<server::MatchSetup> setup = server::setup_match(options);
  ASSERT_TRUE(setup.ok());
  const std::string path = temp_path("timeout.omlog");
  auto writer = LogWriter::open(path, server::make_log_header(options, setup.value(), 1.0 / 60));
  ASSERT_TRUE(writer.ok());
  auto recorder = server::MatchRecorder::create(*writer.value(), *setup.value().world, *setup.value().match, {},
                                                options.control_period);
  ASSERT_TRUE(recorder.ok());
  std::vector<proto::WheelOutput> outputs(2);
  server::OutputFate fates[2] = {server::OutputFate::answered, server::OutputFate::answered};
  field::FieldEvent timeout;
  timeout.kind = field::FieldEvent::Kind::motor_timeout;
  timeout.robot = 1;  // yellow 0
  for (int t = 0; t < 5; ++t) {
    for (auto& out : outputs) out.set_tick(static_cast<std::uint64_t>(t));
    server::TickRecord record;
    record.tick = static_cast<std::uint64_t>(t);
    record.outputs = outputs;
    record.fates = fates;
    if (t == 3) record.field_events = std::span<const field::FieldEvent>(&timeout, 1);
    recorder.value()->after_tick(record, *setup.value().world);
  }
  ASSERT_TRUE(recorder.value()->finish("test").ok());
  Result<Recording> recording = read_recording(path, {}, KeepFrames::yes);
  ASSERT_TRUE(recording.ok());
  std::vector<proto::log::Event> timeouts;
  for (const proto::log::Event& e : recording.value().events) {
    if (e.kind() == "motor_timeout") timeouts.push_back(e);
  }
  ASSERT_EQ(timeouts.size(), 1u);
  EXPECT_EQ(timeouts[0].team(), "yellow");
  EXPECT_EQ(timeouts[0].robot(), 0);
  EXPECT_EQ(timeouts[0].tick(), 3u);
  EXPECT_THAT(timeouts[0].detail(), HasSubstr("motors cut to 0 V"));
  std::remove(path.c_str());
}

TEST(MatchLog, ALogThatCannotBeCreatedStopsTheMatchBeforeItStarts) {
  server::MatchRunOptions options;
  options.match.robots_per_team = 1;
  options.match.referee.half_s = 1.0;
  options.inproc_agents = true;
  options.progress_interval_s = 0;
  options.log_path = temp_path("no_such_directory") + "/match.omlog";
  Result<nlohmann::json> result = server::run_match(options, server::MatchRunHooks::in_process(server::inproc_agents()));
  ASSERT_FALSE(result.ok());
  EXPECT_THAT(result.error().message, HasSubstr("match log"));
  EXPECT_THAT(result.error().message, HasSubstr("No such file or directory"));
}

}  // namespace
}  // namespace omni::replay

namespace omni::replay {
namespace {

TEST(RecordingLimits, EventsBeyondTheKeptNumberAreCountedNotKept) {
  Recording recording;
  for (std::size_t k = 0; k < kMaxEventsKept + 5; ++k) {
    proto::log::Event e;
    e.set_time_s(static_cast<double>(k));
    recording.note_event(std::move(e));
  }
  EXPECT_EQ(recording.events.size(), kMaxEventsKept);
  EXPECT_EQ(recording.events_not_kept, 5u);
  EXPECT_EQ(recording.events.back().time_s(), static_cast<double>(kMaxEventsKept - 1)) << "the first ones are kept";
}

}  // namespace
}  // namespace omni::replay

namespace omni::replay {
namespace {

// A link that answers every tick (through the real in-process agents) but, from one tick
// on, reports that it gave up on one robot — as the UDP hub does for an agent that
// answers, but persistently too slowly. A stand-in for the hub in this unit test; the real
// hub's rule is tested in AgentHub.LockstepStopsWaitingForAnAgentThatMissesOrIsPersistentlySlow.
class GivingUpLink final : public server::AgentLink {
 public:
  GivingUpLink(server::AgentLink& inner, std::size_t robots, int robot, std::uint64_t from_tick)
      : inner_(inner), given_up_(robots), robot_(robot), from_tick_(from_tick) {}
  void exchange(std::span<const proto::ControlTick> ticks, std::span<proto::WheelOutput> outputs,
                std::span<bool> received) override {
    inner_.exchange(ticks, outputs, received);
    if (!ticks.empty() && ticks[0].tick() >= from_tick_) {
      given_up_[static_cast<std::size_t>(robot_)] = "its agent's 40 answers over the last 1.0 s each took over 50 ms";
    }
  }
  std::span<const std::string> given_up_at(std::uint64_t) override { return given_up_; }

 private:
  server::AgentLink& inner_;
  std::vector<std::string> given_up_;
  int robot_;
  std::uint64_t from_tick_;
};

TEST(MatchLog, ARobotTheLinkGaveUpOnWhileItStillAnsweredReSimulatesFromTheLog) {
  // The monitor takes such a robot out although its answers are all in the log; before the
  // give-up was recorded, --verify re-simulated it playing on and diverged.
  const std::string path = temp_path("given_up.omlog");
  server::MatchRunOptions options;
  options.match.robots_per_team = 2;
  options.match.referee.half_s = 3.0;
  options.inproc_agents = true;
  options.log_path = path;
  Result<server::MatchSetup> setup = server::setup_match(options);
  ASSERT_TRUE(setup.ok()) << setup.error().message;
  field::World& world = *setup.value().world;
  server::Match& match = *setup.value().match;
  const server::TickLoopConfig config{options.control_period, server::TickLoopConfig{}.vision_period_s};
  auto log = LogWriter::open(path, server::make_log_header(options, setup.value(), config.vision_period_s));
  ASSERT_TRUE(log.ok()) << log.error().message;
  auto recorder = server::MatchRecorder::create(*log.value(), world, match, setup.value().faults, options.control_period);
  ASSERT_TRUE(recorder.ok());
  server::InprocLink agents = server::inproc_agents_for(setup.value().spec, options.control_period).value();
  constexpr int kGivenUp = 3;  // yellow 1
  GivingUpLink link(agents, static_cast<std::size_t>(world.robot_count()), kGivenUp, 1500);
  server::TickLoop loop = server::TickLoop::create(world, link, match, config).value();
  loop.observe(*recorder.value());
  loop.run(2 * options.match.referee.half_s + 1.0);
  ASSERT_TRUE(recorder.value()->finish("final whistle").ok());
  ASSERT_TRUE(match.monitor().records()[kGivenUp].removed) << "the monitor took the robot out";

  Result<Recording> recording = read_recording(path);
  ASSERT_TRUE(recording.ok());
  bool logged = false;
  for (const proto::log::Event& e : recording.value().events) {
    logged = logged || (e.kind() == "link_given_up" && e.team() == "yellow" && e.robot() == 1);
  }
  EXPECT_TRUE(logged) << "the give-up is an event of the log";
  Result<VerifyReport> report = verify_log(path, {});
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_TRUE(report.value().matches) << report.value().divergence;
  EXPECT_EQ(report.value().frames_checked, recording.value().frame_count);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace omni::replay

namespace omni::replay {
namespace {

// Steps a synchronous match as its client: every step commands both blue robots (one by
// local, one by global velocity, turning), and a few steps teleport the ball and robots
// (one taken off the field and put back). Stops when the match stops answering.
void synchronous_client(std::uint16_t port, int* answered) {
  const test::UdpPeer client;
  for (int k = 0;; ++k) {
    proto::ssl::SimulationSyncRequest request;
    request.set_sim_step(1.0f / 60);
    proto::ssl::RobotCommand& a = *request.mutable_robot_control()->add_robot_commands();
    a.set_id(0);
    a.mutable_move_command()->mutable_local_velocity()->set_forward(0.6f + 0.01f * static_cast<float>(k % 7));
    a.mutable_move_command()->mutable_local_velocity()->set_left(0.1f);
    a.mutable_move_command()->mutable_local_velocity()->set_angular(0.5f);
    proto::ssl::RobotCommand& b = *request.mutable_robot_control()->add_robot_commands();
    b.set_id(1);
    b.mutable_move_command()->mutable_global_velocity()->set_vel_x(0.3f);
    b.mutable_move_command()->mutable_global_velocity()->set_vel_y(k % 40 < 20 ? 0.4f : -0.4f);
    b.mutable_move_command()->mutable_global_velocity()->set_vel_angular(-0.8f);
    b.set_kick_speed(k % 30 == 0 ? 4.0f : 0.0f);
    b.set_dribbler_speed(k % 50 < 25 ? 1000.0f : 0.0f);
    proto::ssl::SimulatorControl& control = *request.mutable_simulator_command()->mutable_control();
    if (k == 40) {
      control.mutable_teleport_ball()->set_x(0.5f);
      control.mutable_teleport_ball()->set_y(-0.5f);
      control.mutable_teleport_ball()->set_vx(1.0f);
      proto::ssl::TeleportRobot& t = *control.add_teleport_robot();
      t.mutable_id()->set_id(1);
      t.mutable_id()->set_team(proto::ssl::YELLOW);
      t.set_x(1.0f);
      t.set_y(1.0f);
      t.set_orientation(0.5f);
    } else if (k == 60 || k == 80) {
      proto::ssl::TeleportRobot& t = *control.add_teleport_robot();
      t.mutable_id()->set_id(1);
      t.mutable_id()->set_team(proto::ssl::BLUE);
      t.set_present(k == 80);
      t.set_x(-1.0f);
      t.set_y(0.0f);
    } else {
      request.clear_simulator_command();
    }
    const std::string bytes = request.SerializeAsString();
    bool got = false;
    for (int attempt = 0; attempt < (k == 0 ? 100 : 1) && !got; ++attempt) {
      client.send_to(port, bytes);
      got = client.receive(k == 0 ? 0.1 : 2.0).has_value();
    }
    if (!got) break;
    ++*answered;
  }
}

TEST(MatchLog, AMatchPlayedByOutsideSoftwareReSimulatesFromItsRecordedInputs) {
  server::MatchRunOptions options;
  options.match.robots_per_team = 2;
  options.match.blue = server::kExternalStrategy;
  options.match.yellow = "basic";
  options.match.referee.half_s = 1.0;
  options.inproc_agents = true;
  options.progress_interval_s = 0;
  options.synchronous.enabled = true;
  options.synchronous.listen = {0x7f000001u, test::free_udp_port()};
  options.synchronous.idle_limit_s = 2;
  options.log_path = temp_path("outside.omlog");
  int answered = 0;
  std::thread client(synchronous_client, options.synchronous.listen.port, &answered);
  Result<nlohmann::json> summary = server::run_match(options, server::MatchRunHooks::in_process(server::inproc_agents()));
  client.join();
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  ASSERT_GT(answered, 100) << "the client stepped too little of the match";
  EXPECT_EQ(summary.value()["synchronous"]["teleports"].get<int>(), 4) << "ball, yellow 1, blue 1 out and back";

  // The log holds what outside software did.
  int orders = 0, placements = 0;
  {
    Result<LogReader> reader = LogReader::open(options.log_path);
    ASSERT_TRUE(reader.ok());
    EXPECT_TRUE(reader.value().header().outside_inputs_recorded());
    LogRecord record;
    while (reader.value().next(&record)) {
      if (record.type != RecordType::events) continue;
      proto::log::Events events;
      ASSERT_TRUE(events.ParseFromString(record.payload));
      for (const proto::log::Event& e : events.events()) {
        orders += e.kind() == "outside_order";
        placements += e.kind() == "outside_placement";
      }
    }
  }
  EXPECT_GT(orders, 50);
  EXPECT_EQ(placements, 4);

  // Re-simulated from them, every frame matches.
  Result<VerifyReport> report = verify_log(options.log_path);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_TRUE(report.value().matches) << report.value().divergence;
  EXPECT_EQ(report.value().frames_checked, report.value().frames_in_log);

  // Without the recorded teleports, or the recorded orders, the re-simulation is another
  // match: verify says where.
  const std::string stripped = temp_path("outside_stripped.omlog");
  const auto strip = [&](const std::string& kind, std::uint64_t from_tick) {
    copy_log(options.log_path, stripped, {}, [&](LogRecord& record) {
      if (record.type != RecordType::events) return;
      proto::log::Events events;
      ASSERT_TRUE(events.ParseFromString(record.payload));
      proto::log::Events kept;
      for (const proto::log::Event& e : events.events()) {
        if (e.kind() != kind || e.tick() < from_tick) *kept.add_events() = e;
      }
      record.payload = kept.SerializeAsString();
    });
  };
  strip("outside_placement", 0);
  Result<VerifyReport> without = verify_log(stripped);
  ASSERT_TRUE(without.ok()) << without.error().message;
  EXPECT_FALSE(without.value().matches);
  EXPECT_THAT(without.value().divergence, HasSubstr("state hash"));
  EXPECT_THAT(without.value().divergence, HasSubstr("t = 0.680 s")) << "the first teleport's command phase (step 40 × 17 ticks)";
  // The orders tell the agents what to do (their recorded answers drive the re-simulated
  // wheels): without them the world is the same, the commands are not.
  strip("outside_order", 17 * 30);
  Result<VerifyReport> no_orders = verify_log(stripped);
  ASSERT_TRUE(no_orders.ok()) << no_orders.error().message;
  EXPECT_FALSE(no_orders.value().matches);
  EXPECT_THAT(no_orders.value().divergence, HasSubstr("the same world, but robot blue 0's command")) << no_orders.value().divergence;
  std::remove(options.log_path.c_str());
  std::remove(stripped.c_str());
}

TEST(MatchLog, ALogOfOutsideInputsFromBeforeTheyWereRecordedIsNotReSimulatedAndVerifySaysWhy) {
  server::MatchRunOptions options;
  options.match.robots_per_team = 1;
  options.match.referee.half_s = 0.25;
  options.inproc_agents = true;
  options.progress_interval_s = 0;
  options.simulation_control.enabled = true;
  options.simulation_control.listen = {0x7f000001u, 0};
  options.log_path = temp_path("teleports.omlog");
  Result<nlohmann::json> summary = server::run_match(options, server::MatchRunHooks::in_process(server::inproc_agents()));
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  ASSERT_TRUE(verify_log(options.log_path).ok()) << "a log that records its outside inputs re-simulates";
  // The same log as an older omniteam wrote it: no outside_inputs_recorded.
  const std::string older = temp_path("teleports_older.omlog");
  copy_log(options.log_path, older,
           [](proto::log::LogHeader& header) {
             header.set_outside_inputs_recorded(false);
             header.set_software("omniteam 0.0.9");
           },
           {});
  Result<VerifyReport> report = verify_log(older);
  ASSERT_FALSE(report.ok());
  EXPECT_THAT(report.error().message, HasSubstr("the simulation control's teleports"));
  EXPECT_THAT(report.error().message, HasSubstr("omniteam 0.0.9"));
  EXPECT_THAT(report.error().message, HasSubstr("cannot be re-simulated"));
  std::remove(options.log_path.c_str());
  std::remove(older.c_str());
}

}  // namespace
}  // namespace omni::replay
