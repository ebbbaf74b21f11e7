#include "replay/tools/ssl_log.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <set>

#include "proto/ssl/ssl_referee.pb.h"
#include "proto/ssl/ssl_vision.pb.h"
#include "server/ssl/vision_packets.hpp"

namespace omni::replay {
namespace {

constexpr std::uint32_t kMaxSslMessage = 16u << 20;
constexpr std::uint32_t kMaxSslCameras = 16;   // the largest SSL fields use 8
constexpr std::uint32_t kMaxSslRobotIds = 16;  // SSL robot ids are 0 … 15

void put_be32(std::string* out, std::uint32_t v) {
  for (int i = 3; i >= 0; --i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void put_be64(std::string* out, std::uint64_t v) {
  for (int i = 7; i >= 0; --i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
std::uint64_t get_be(const unsigned char* in, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | in[i];
  return v;
}

std::int64_t base_time_ns(const proto::log::LogHeader& header) {
  std::tm parts{};
  if (strptime(header.created_utc().c_str(), "%Y-%m-%dT%H:%M:%SZ", &parts) == nullptr) return 0;
  return static_cast<std::int64_t>(timegm(&parts)) * 1'000'000'000;
}

// The geometry packet of the live vision output, from the field the log's header holds
// (the centre circle is the SSL rules' 0.5 m of both divisions: the header has no radius).
proto::ssl::SSL_WrapperPacket geometry(const proto::log::LogHeader& header) {
  const proto::log::FieldInfo& info = header.field();
  field::FieldSpec f;
  f.length_m = info.length_m();
  f.width_m = info.width_m();
  f.goal_width_m = info.goal_width_m();
  f.goal_depth_m = info.goal_depth_m();
  f.boundary_width_m = info.boundary_m();
  f.defense_area_depth_m = info.defense_area_depth_m();
  f.defense_area_width_m = info.defense_area_width_m();
  double widest = 0;
  for (const proto::log::RobotInfo& r : header.robots()) widest = std::max(widest, r.chassis_radius_m());
  return server::ssl::geometry_packet(f, info.ball_radius_m(), widest);
}

proto::ssl::Referee::Command command_for(int game_state) {
  // omniteam's referee does not name the kicking team in a frame: play is NORMAL_START
  // (kick-off) or FORCE_START (running, free kick), a stop is STOP.
  switch (game_state) {
    case 1: return proto::ssl::Referee::NORMAL_START;
    case 2:
    case 3: return proto::ssl::Referee::FORCE_START;
    default: return proto::ssl::Referee::STOP;
  }
}

}  // namespace

Result<SslLogWriter> SslLogWriter::create(const std::string& path) {
  SslLogWriter writer;
  writer.path_ = path;
  writer.out_.open(path, std::ios::binary | std::ios::trunc);
  if (!writer.out_) return Error{"'" + path + "': cannot create: " + std::strerror(errno)};
  std::string prefix = "SSL_LOG_FILE";
  put_be32(&prefix, 1);
  writer.out_.write(prefix.data(), static_cast<std::streamsize>(prefix.size()));
  return writer;
}

void SslLogWriter::add(const proto::log::LogHeader& header, const WorldFrame& frame) {
  if (!have_header_) {
    header_ = header;
    have_header_ = true;
  }
  // One frame behind: the last one is written by finish(), which knows it is the last.
  if (pending_) write(*pending_, false);
  pending_ = frame;
}

Status SslLogWriter::finish(bool log_closed) {
  if (pending_) write(*pending_, log_closed);
  pending_.reset();
  out_.close();
  if (!out_) return Error{"'" + path_ + "': write failed: " + std::strerror(errno)};
  return Status::success();
}

void SslLogWriter::write(const WorldFrame& f, bool last) {
  std::string bytes;
  const std::int64_t base = base_time_ns(header_);
  const auto message = [&](std::int64_t time_ns, int type, const std::string& payload) {
    put_be64(&bytes, static_cast<std::uint64_t>(time_ns));
    put_be32(&bytes, static_cast<std::uint32_t>(type));
    put_be32(&bytes, static_cast<std::uint32_t>(payload.size()));
    bytes += payload;
  };
  const double half_s = header_.settings().half_s();
  const std::uint64_t k = frames_++;
  const std::int64_t t_ns = base + static_cast<std::int64_t>(std::llround(f.time_s * 1e9));
  const double t_s = static_cast<double>(t_ns) * 1e-9;
  if (k % 60 == 0) message(t_ns, kSslVision2014, geometry(header_).SerializeAsString());
  // The referee first: a reader applies it to the vision frame of the same moment.
  const bool changed = f.game_state != last_state_ || f.blue_goals != last_blue_ || f.yellow_goals != last_yellow_;
  if (changed || k % 6 == 0 || last) {
    if (f.game_state != last_state_) {
      ++counter_;
      command_time_us_ = static_cast<std::uint64_t>(t_ns / 1000);
    }
    last_state_ = f.game_state;
    last_blue_ = f.blue_goals;
    last_yellow_ = f.yellow_goals;
    proto::ssl::Referee referee;
    referee.set_source_identifier("omniteam");
    referee.set_packet_timestamp(static_cast<std::uint64_t>(t_ns / 1000));
    referee.set_stage(last ? proto::ssl::Referee::POST_GAME
                           : f.time_s < half_s || half_s <= 0 ? proto::ssl::Referee::NORMAL_FIRST_HALF
                                                             : proto::ssl::Referee::NORMAL_SECOND_HALF);
    referee.set_command(command_for(f.game_state));
    referee.set_command_counter(counter_);
    referee.set_command_timestamp(command_time_us_);
    for (const bool blue : {true, false}) {
      proto::ssl::Referee::TeamInfo& team = blue ? *referee.mutable_blue() : *referee.mutable_yellow();
      team.set_name(blue ? header_.settings().blue_strategy() : header_.settings().yellow_strategy());
      team.set_score(static_cast<std::uint32_t>(blue ? f.blue_goals : f.yellow_goals));
      team.set_red_cards(0);
      team.set_yellow_cards(0);
      team.set_timeouts(4);
      team.set_timeout_time(300'000'000);
      team.set_goalkeeper(0);
    }
    referee.set_blue_team_on_positive_half(false);
    message(t_ns, kSslReferee2013, referee.SerializeAsString());
  }
  proto::ssl::SSL_WrapperPacket packet;
  proto::ssl::SSL_DetectionFrame& d = *packet.mutable_detection();
  d.set_frame_number(static_cast<std::uint32_t>(k));
  d.set_t_capture(t_s);
  d.set_t_sent(t_s);
  d.set_camera_id(0);
  server::ssl::add_ball(d, {f.ball.x_m, f.ball.y_m});
  for (std::size_t r = 0; r < f.robots.size() && r < static_cast<std::size_t>(header_.robots_size()); ++r) {
    const RobotFrame& robot = f.robots[r];
    if (!robot.present) continue;
    const proto::log::RobotInfo& info = header_.robots(static_cast<int>(r));
    server::ssl::add_robot(d, {info.team() == "blue", info.number(), {robot.x_m, robot.y_m}, robot.orientation_rad});
  }
  message(t_ns, kSslVision2014, packet.SerializeAsString());
  out_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

Status export_ssl_log(const Recording& recording, const std::string& path) {
  Result<SslLogWriter> writer = SslLogWriter::create(path);
  if (!writer) return writer.error();
  for (const WorldFrame& frame : recording.frames) writer.value().add(recording.header, frame);
  return writer.value().finish(recording.end.has_value());
}

namespace {

// Calls handle(time_ns, type, payload, offset) for each message of an SSL log, reading one
// message at a time (a sparse or huge file never becomes one allocation; each message is
// bounded by kMaxSslMessage). handle returns "" to go on, or why reading stops at that
// message. Returns where and why reading ended, and counts the messages in *messages.
template <class Handle>
ReadStop for_each_ssl_message(const std::string& path, std::size_t file_size, std::uint64_t* messages, Handle handle) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {false, 0, std::string("cannot open: ") + std::strerror(errno)};
  in.seekg(16);
  std::size_t at = 16;
  std::string payload;
  while (at < file_size) {
    if (file_size - at < 16) {
      return {false, at, "cut short inside a message header (" + std::to_string(file_size - at) + " of 16 bytes)"};
    }
    unsigned char head[16];
    if (!in.read(reinterpret_cast<char*>(head), sizeof head)) return {false, at, "read error"};
    const auto time_ns = static_cast<std::int64_t>(get_be(head, 8));
    const auto type = static_cast<std::int32_t>(get_be(head + 8, 4));
    const auto size = static_cast<std::int32_t>(get_be(head + 12, 4));
    if (size < 0 || static_cast<std::uint32_t>(size) > kMaxSslMessage) {
      return {false, at, "message size " + std::to_string(size) + " is not plausible (a damaged byte?)"};
    }
    if (file_size - at - 16 < static_cast<std::size_t>(size)) {
      return {false, at, "cut short inside a message (" + std::to_string(file_size - at - 16) + " of " +
                             std::to_string(size) + " bytes)"};
    }
    payload.resize(static_cast<std::size_t>(size));
    if (size > 0 && !in.read(payload.data(), size)) return {false, at, "read error"};
    const std::size_t message_at = at;
    at += 16 + static_cast<std::size_t>(size);
    ++*messages;
    const std::string problem = handle(time_ns, type, payload, message_at);
    if (!problem.empty()) return {false, message_at, problem};
  }
  return {true, file_size, "end of log"};
}

using RobotKey = std::pair<int, int>;  // (team: 0 blue, 1 yellow; SSL robot id)

}  // namespace

Result<Recording> read_ssl_log(const std::string& path, const FrameVisitor& visit, KeepFrames keep) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"'" + path + "': cannot open: " + std::strerror(errno)};
  in.seekg(0, std::ios::end);
  const auto file_size = static_cast<std::size_t>(std::max<std::streamoff>(0, in.tellg()));
  in.seekg(0, std::ios::beg);
  unsigned char prefix[16] = {};
  in.read(reinterpret_cast<char*>(prefix), sizeof prefix);
  if (file_size < 16 || !in || std::memcmp(prefix, "SSL_LOG_FILE", 12) != 0) {
    return Error{"'" + path + "': offset 0: not an SSL log file (no \"SSL_LOG_FILE\" header)"};
  }
  const auto version = static_cast<std::int32_t>(get_be(prefix + 12, 4));
  if (version != 1) {
    return Error{"'" + path + "': offset 12: SSL log version " + std::to_string(version) + "; version 1 is supported"};
  }
  in.close();
  Recording rec;
  rec.kind = LogKind::ssl;
  rec.file_bytes = file_size;
  rec.header.set_source("ssl-log");
  rec.header.set_software("SSL log file");
  rec.header.mutable_settings()->set_control_period_s(0.001);
  rec.header.set_vision_period_s(1.0 / 60);
  proto::log::FieldInfo& field = *rec.header.mutable_field();
  field.set_length_m(12.0);  // until a geometry packet says otherwise
  field.set_width_m(9.0);
  field.set_goal_width_m(1.8);
  field.set_goal_depth_m(0.18);
  field.set_boundary_m(0.3);
  field.set_defense_area_depth_m(1.8);
  field.set_defense_area_width_m(3.6);
  field.set_ball_radius_m(0.0215);

  // Pass one: the header — the robots the log saw, the field, the team names — so that
  // every frame of pass two can be handed out complete as it is made.
  std::set<RobotKey> seen;
  std::uint64_t ignored = 0;
  (void)for_each_ssl_message(path, file_size, &ignored, [&](std::int64_t, std::int32_t type, const std::string& payload,
                                                            std::size_t) -> std::string {
    if (type == kSslVision2014 || type == kSslVision2010) {
      proto::ssl::SSL_WrapperPacket packet;
      if (!packet.ParseFromString(payload)) return "vision packet does not parse";
      if (packet.has_geometry() && packet.geometry().has_field()) {
        const proto::ssl::SSL_GeometryFieldSize& g = packet.geometry().field();
        if (g.field_length() > 0 && g.field_width() > 0) {
          field.set_length_m(g.field_length() / 1000.0);
          field.set_width_m(g.field_width() / 1000.0);
          field.set_goal_width_m(g.goal_width() / 1000.0);
          field.set_goal_depth_m(g.goal_depth() / 1000.0);
          field.set_boundary_m(g.boundary_width() / 1000.0);
          if (g.has_penalty_area_depth()) field.set_defense_area_depth_m(g.penalty_area_depth() / 1000.0);
          if (g.has_penalty_area_width()) field.set_defense_area_width_m(g.penalty_area_width() / 1000.0);
        }
      }
      if (!packet.has_detection()) return "";
      const proto::ssl::SSL_DetectionFrame& d = packet.detection();
      // The SSL's fields have at most 8 cameras and robot ids 0 … 15: anything beyond is
      // skipped, so a crafted log cannot grow the import without bound.
      if (d.camera_id() >= kMaxSslCameras) return "";
      for (int team = 0; team < 2; ++team) {
        for (const proto::ssl::SSL_DetectionRobot& r : team == 0 ? d.robots_blue() : d.robots_yellow()) {
          if (r.has_robot_id() && r.robot_id() < kMaxSslRobotIds) seen.insert({team, static_cast<int>(r.robot_id())});
        }
      }
    } else if (type == kSslReferee2013) {
      proto::ssl::Referee referee;
      if (!referee.ParseFromString(payload)) return "referee message does not parse";
      rec.header.mutable_settings()->set_blue_strategy(referee.blue().name());
      rec.header.mutable_settings()->set_yellow_strategy(referee.yellow().name());
    }
    return "";
  });
  // The robots the log saw: blue by id, then yellow by id.
  std::map<RobotKey, std::size_t> slot;
  int per_team[2] = {0, 0};
  for (const RobotKey& key : seen) {
    slot[key] = static_cast<std::size_t>(rec.header.robots_size());
    proto::log::RobotInfo& info = *rec.header.add_robots();
    info.set_team(key.first == 0 ? "blue" : "yellow");
    info.set_number(static_cast<std::uint32_t>(key.second));
    info.set_chassis_radius_m(0.09);
    ++per_team[key.first];
  }
  rec.header.mutable_settings()->set_robots_per_team(static_cast<std::uint32_t>(std::max(per_team[0], per_team[1])));

  // Pass two: the cameras' detections merged into frames at up to 60 Hz, the referee's
  // score, stage and commands, each frame handed out as it is made.
  struct Detection {
    double x_m, y_m, orientation_rad;
  };
  struct Camera {
    std::map<RobotKey, Detection> robots;
    bool has_ball = false;
    float ball_confidence = 0;
    double ball_x = 0, ball_y = 0;
  };
  std::map<std::uint32_t, Camera> cameras;
  std::int64_t first_ns = 0;
  bool have_first = false;
  double last_emitted_s = -1e9;
  int blue_goals = 0;
  int yellow_goals = 0;
  int state = 0;
  int last_command = -1;
  WorldFrame frame;
  rec.stop = for_each_ssl_message(path, file_size, &rec.records, [&](std::int64_t time_ns, std::int32_t type,
                                                                     const std::string& payload, std::size_t) -> std::string {
    if (!have_first) {
      first_ns = time_ns;
      have_first = true;
    }
    // In double: two int64 receive times from a file need not have a difference that fits.
    const double t = (static_cast<double>(time_ns) - static_cast<double>(first_ns)) * 1e-9;
    if (type == kSslVision2014 || type == kSslVision2010) {
      proto::ssl::SSL_WrapperPacket packet;
      if (!packet.ParseFromString(payload)) return "vision packet does not parse";
      if (!packet.has_detection()) return "";
      const proto::ssl::SSL_DetectionFrame& d = packet.detection();
      if (d.camera_id() >= kMaxSslCameras) return "";
      Camera& camera = cameras[d.camera_id()];
      camera.robots.clear();
      for (int team = 0; team < 2; ++team) {
        for (const proto::ssl::SSL_DetectionRobot& r : team == 0 ? d.robots_blue() : d.robots_yellow()) {
          if (!r.has_robot_id() || r.robot_id() >= kMaxSslRobotIds) continue;
          camera.robots[{team, static_cast<int>(r.robot_id())}] = {r.x() / 1000.0, r.y() / 1000.0,
                                                                   static_cast<double>(r.orientation())};
        }
      }
      camera.has_ball = false;
      camera.ball_confidence = -1;
      for (const proto::ssl::SSL_DetectionBall& b : d.balls()) {
        if (b.confidence() > camera.ball_confidence) {
          camera.has_ball = true;
          camera.ball_confidence = b.confidence();
          camera.ball_x = b.x() / 1000.0;
          camera.ball_y = b.y() / 1000.0;
        }
      }
      if (t - last_emitted_s < 1.0 / 60 - 1e-6) return "";
      last_emitted_s = t;
      frame.time_s = t;
      frame.tick = t > 0.0 && t < 1e15 ? static_cast<std::uint64_t>(std::llround(t / 0.001)) : 0;
      frame.blue_goals = blue_goals;
      frame.yellow_goals = yellow_goals;
      frame.game_state = state;
      frame.robots.assign(seen.size(), RobotFrame{});
      for (RobotFrame& robot : frame.robots) robot.present = false;
      frame.ball = {};
      float best = -1;
      for (const auto& [id, cam] : cameras) {
        for (const auto& [key, det] : cam.robots) {
          const auto found = slot.find(key);
          if (found == slot.end()) continue;  // beyond where pass one stopped
          RobotFrame& robot = frame.robots[found->second];
          robot.present = true;
          robot.x_m = det.x_m;
          robot.y_m = det.y_m;
          robot.orientation_rad = det.orientation_rad;
        }
        if (cam.has_ball && cam.ball_confidence > best) {
          best = cam.ball_confidence;
          frame.ball = {cam.ball_x, cam.ball_y, 0, 0};
        }
      }
      if (visit) visit(rec.header, frame);
      rec.note_frame(frame, keep == KeepFrames::yes);
    } else if (type == kSslReferee2013) {
      proto::ssl::Referee referee;
      if (!referee.ParseFromString(payload)) return "referee message does not parse";
      const auto event = [&](const std::string& kind, const std::string& team, const std::string& detail) {
        proto::log::Event e;
        e.set_time_s(t);
        e.set_tick(t > 0.0 && t < 1e15 ? static_cast<std::uint64_t>(std::llround(t / 0.001)) : 0);
        e.set_kind(kind);
        e.set_team(team);
        e.set_robot(-1);
        e.set_detail(detail);
        rec.note_event(std::move(e));
      };
      const std::string score = "score " + std::to_string(referee.blue().score()) + " : " + std::to_string(referee.yellow().score());
      if (static_cast<int>(referee.blue().score()) > blue_goals) event("goal", "blue", score);
      if (static_cast<int>(referee.yellow().score()) > yellow_goals) event("goal", "yellow", score);
      blue_goals = static_cast<int>(referee.blue().score());
      yellow_goals = static_cast<int>(referee.yellow().score());
      const int command = referee.command();
      if (command != last_command) {
        event("referee", "", proto::ssl::Referee::Command_Name(referee.command()));
        last_command = command;
      }
      switch (referee.command()) {
        case proto::ssl::Referee::NORMAL_START:
        case proto::ssl::Referee::FORCE_START: state = 2; break;
        case proto::ssl::Referee::PREPARE_KICKOFF_BLUE:
        case proto::ssl::Referee::PREPARE_KICKOFF_YELLOW: state = 1; break;
        case proto::ssl::Referee::DIRECT_FREE_BLUE:
        case proto::ssl::Referee::DIRECT_FREE_YELLOW:
        case proto::ssl::Referee::INDIRECT_FREE_BLUE:
        case proto::ssl::Referee::INDIRECT_FREE_YELLOW: state = 3; break;
        default: state = 0; break;
      }
    }
    // Tracker packets (5), the index (6) and unknown types are skipped.
    return "";
  });
  if (rec.frame_count > 0) {
    proto::log::LogEnd end;
    end.set_blue_goals(static_cast<std::uint32_t>(blue_goals));
    end.set_yellow_goals(static_cast<std::uint32_t>(yellow_goals));
    end.set_duration_s(rec.last_frame->time_s - rec.first_frame->time_s);
    end.set_frames(rec.frame_count);
    end.set_events(rec.events.size() + rec.events_not_kept);
    end.set_ended(rec.stop.clean ? "end of the SSL log" : "SSL log damaged");
    rec.end = end;
  }
  return rec;
}

}  // namespace omni::replay
