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

proto::ssl::SSL_WrapperPacket geometry(const proto::log::LogHeader& header) {
  proto::ssl::SSL_WrapperPacket packet;
  proto::ssl::SSL_GeometryFieldSize& f = *packet.mutable_geometry()->mutable_field();
  const proto::log::FieldInfo& info = header.field();
  const auto mm = [](double m) { return static_cast<std::int32_t>(std::lround(m * 1000)); };
  f.set_field_length(mm(info.length_m()));
  f.set_field_width(mm(info.width_m()));
  f.set_goal_width(mm(info.goal_width_m()));
  f.set_goal_depth(mm(info.goal_depth_m()));
  f.set_boundary_width(mm(info.boundary_m()));
  f.set_penalty_area_depth(mm(info.defense_area_depth_m()));
  f.set_penalty_area_width(mm(info.defense_area_width_m()));
  return packet;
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

Status export_ssl_log(const Recording& recording, const std::string& path) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Error{"'" + path + "': cannot create: " + std::strerror(errno)};
  std::string bytes = "SSL_LOG_FILE";
  put_be32(&bytes, 1);
  const std::int64_t base = base_time_ns(recording.header);
  const auto message = [&](std::int64_t time_ns, int type, const std::string& payload) {
    put_be64(&bytes, static_cast<std::uint64_t>(time_ns));
    put_be32(&bytes, static_cast<std::uint32_t>(type));
    put_be32(&bytes, static_cast<std::uint32_t>(payload.size()));
    bytes += payload;
  };
  const double half_s = recording.header.settings().half_s();
  std::uint32_t counter = 0;
  int last_state = -1;
  int last_blue = -1;
  int last_yellow = -1;
  std::uint64_t command_time_us = 0;
  for (std::size_t k = 0; k < recording.frames.size(); ++k) {
    const WorldFrame& f = recording.frames[k];
    const std::int64_t t_ns = base + static_cast<std::int64_t>(std::llround(f.time_s * 1e9));
    const double t_s = static_cast<double>(t_ns) * 1e-9;
    if (k % 60 == 0) message(t_ns, kSslVision2014, geometry(recording.header).SerializeAsString());
    // The referee first: a reader applies it to the vision frame of the same moment.
    const bool changed = f.game_state != last_state || f.blue_goals != last_blue || f.yellow_goals != last_yellow;
    if (changed || k % 6 == 0) {
      if (f.game_state != last_state) {
        ++counter;
        command_time_us = static_cast<std::uint64_t>(t_ns / 1000);
      }
      last_state = f.game_state;
      last_blue = f.blue_goals;
      last_yellow = f.yellow_goals;
      proto::ssl::Referee referee;
      referee.set_source_identifier("omniteam");
      referee.set_packet_timestamp(static_cast<std::uint64_t>(t_ns / 1000));
      const bool last = k + 1 == recording.frames.size() && recording.end.has_value();
      referee.set_stage(last ? proto::ssl::Referee::POST_GAME
                             : f.time_s < half_s || half_s <= 0 ? proto::ssl::Referee::NORMAL_FIRST_HALF
                                                               : proto::ssl::Referee::NORMAL_SECOND_HALF);
      referee.set_command(command_for(f.game_state));
      referee.set_command_counter(counter);
      referee.set_command_timestamp(command_time_us);
      for (const bool blue : {true, false}) {
        proto::ssl::Referee::TeamInfo& team = blue ? *referee.mutable_blue() : *referee.mutable_yellow();
        team.set_name(blue ? recording.header.settings().blue_strategy() : recording.header.settings().yellow_strategy());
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
    proto::ssl::SSL_DetectionBall& ball = *d.add_balls();
    ball.set_confidence(1.0f);
    ball.set_x(static_cast<float>(f.ball.x_m * 1000));
    ball.set_y(static_cast<float>(f.ball.y_m * 1000));
    ball.set_pixel_x(0);
    ball.set_pixel_y(0);
    for (std::size_t r = 0; r < f.robots.size() && r < static_cast<std::size_t>(recording.header.robots_size()); ++r) {
      const RobotFrame& robot = f.robots[r];
      if (!robot.present) continue;
      const proto::log::RobotInfo& info = recording.header.robots(static_cast<int>(r));
      proto::ssl::SSL_DetectionRobot& det = info.team() == "blue" ? *d.add_robots_blue() : *d.add_robots_yellow();
      det.set_confidence(1.0f);
      det.set_robot_id(info.number());
      det.set_x(static_cast<float>(robot.x_m * 1000));
      det.set_y(static_cast<float>(robot.y_m * 1000));
      det.set_orientation(static_cast<float>(robot.orientation_rad));
      det.set_pixel_x(0);
      det.set_pixel_y(0);
      det.set_height(150);
    }
    message(t_ns, kSslVision2014, packet.SerializeAsString());
  }
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) return Error{"'" + path + "': write failed: " + std::strerror(errno)};
  return Status::success();
}

Result<Recording> read_ssl_log(const std::string& path) {
  // Streamed: the file is read one message at a time, never whole (a sparse or huge file
  // must not become one allocation); each message is bounded by kMaxSslMessage.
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

  struct Detection {
    double x_m, y_m, orientation_rad;
  };
  struct Camera {
    std::map<std::pair<int, int>, Detection> robots;  // (team 0 blue / 1 yellow, id)
    bool has_ball = false;
    float ball_confidence = 0;
    double ball_x = 0, ball_y = 0;
  };
  struct Raw {
    double time_s;
    std::map<std::pair<int, int>, Detection> robots;
    bool has_ball;
    double ball_x, ball_y;
    int blue_goals, yellow_goals, state;
  };
  std::map<std::uint32_t, Camera> cameras;
  std::vector<Raw> raw;
  std::set<std::pair<int, int>> seen;
  std::int64_t first_ns = 0;
  bool have_first = false;
  double last_emitted_s = -1e9;
  int blue_goals = 0;
  int yellow_goals = 0;
  int state = 0;
  int last_command = -1;
  std::size_t at = 16;
  rec.stop = {true, file_size, "end of log"};
  std::string payload;
  while (at < file_size) {
    if (file_size - at < 16) {
      rec.stop = {false, at, "cut short inside a message header (" + std::to_string(file_size - at) + " of 16 bytes)"};
      break;
    }
    unsigned char head[16];
    if (!in.read(reinterpret_cast<char*>(head), sizeof head)) {
      rec.stop = {false, at, "read error"};
      break;
    }
    const auto time_ns = static_cast<std::int64_t>(get_be(head, 8));
    const auto type = static_cast<std::int32_t>(get_be(head + 8, 4));
    const auto size = static_cast<std::int32_t>(get_be(head + 12, 4));
    if (size < 0 || static_cast<std::uint32_t>(size) > kMaxSslMessage) {
      rec.stop = {false, at, "message size " + std::to_string(size) + " is not plausible (a damaged byte?)"};
      break;
    }
    if (file_size - at - 16 < static_cast<std::size_t>(size)) {
      rec.stop = {false, at, "cut short inside a message (" + std::to_string(file_size - at - 16) + " of " +
                                 std::to_string(size) + " bytes)"};
      break;
    }
    payload.resize(static_cast<std::size_t>(size));
    if (size > 0 && !in.read(payload.data(), size)) {
      rec.stop = {false, at, "read error"};
      break;
    }
    const std::size_t message_at = at;
    at += 16 + static_cast<std::size_t>(size);
    ++rec.records;
    if (!have_first) {
      first_ns = time_ns;
      have_first = true;
    }
    // In double: two int64 receive times from a file need not have a difference that fits.
    const double t = (static_cast<double>(time_ns) - static_cast<double>(first_ns)) * 1e-9;
    if (type == kSslVision2014 || type == kSslVision2010) {
      proto::ssl::SSL_WrapperPacket packet;
      if (!packet.ParseFromString(payload)) {
        rec.stop = {false, message_at, "vision packet does not parse"};
        break;
      }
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
      if (!packet.has_detection()) continue;
      const proto::ssl::SSL_DetectionFrame& d = packet.detection();
      // The SSL's fields have at most 8 cameras and robot ids 0 … 15: anything beyond is
      // skipped, so a crafted log cannot grow the import without bound.
      if (d.camera_id() >= kMaxSslCameras) continue;
      Camera& camera = cameras[d.camera_id()];
      camera.robots.clear();
      for (int team = 0; team < 2; ++team) {
        for (const proto::ssl::SSL_DetectionRobot& r : team == 0 ? d.robots_blue() : d.robots_yellow()) {
          if (!r.has_robot_id() || r.robot_id() >= kMaxSslRobotIds) continue;
          const std::pair<int, int> key{team, static_cast<int>(r.robot_id())};
          camera.robots[key] = {r.x() / 1000.0, r.y() / 1000.0, static_cast<double>(r.orientation())};
          seen.insert(key);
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
      if (t - last_emitted_s < 1.0 / 60 - 1e-6) continue;
      last_emitted_s = t;
      Raw frame{t, {}, false, 0, 0, blue_goals, yellow_goals, state};
      float best = -1;
      for (const auto& [id, cam] : cameras) {
        for (const auto& [key, det] : cam.robots) frame.robots.emplace(key, det);
        if (cam.has_ball && cam.ball_confidence > best) {
          best = cam.ball_confidence;
          frame.has_ball = true;
          frame.ball_x = cam.ball_x;
          frame.ball_y = cam.ball_y;
        }
      }
      raw.push_back(std::move(frame));
    } else if (type == kSslReferee2013) {
      proto::ssl::Referee referee;
      if (!referee.ParseFromString(payload)) {
        rec.stop = {false, message_at, "referee message does not parse"};
        break;
      }
      rec.header.mutable_settings()->set_blue_strategy(referee.blue().name());
      rec.header.mutable_settings()->set_yellow_strategy(referee.yellow().name());
      const auto event = [&](const std::string& kind, const std::string& team, const std::string& detail) {
        proto::log::Event& e = rec.events.emplace_back();
        e.set_time_s(t);
        e.set_tick(t > 0.0 && t < 1e15 ? static_cast<std::uint64_t>(std::llround(t / 0.001)) : 0);
        e.set_kind(kind);
        e.set_team(team);
        e.set_robot(-1);
        e.set_detail(detail);
      };
      if (static_cast<int>(referee.blue().score()) > blue_goals) event("goal", "blue", "score " + std::to_string(referee.blue().score()) + " : " + std::to_string(referee.yellow().score()));
      if (static_cast<int>(referee.yellow().score()) > yellow_goals) event("goal", "yellow", "score " + std::to_string(referee.blue().score()) + " : " + std::to_string(referee.yellow().score()));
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
  }
  // The robots the log saw: blue by id, then yellow by id.
  std::vector<std::pair<int, int>> robots(seen.begin(), seen.end());
  std::map<std::pair<int, int>, std::size_t> slot;
  int per_team[2] = {0, 0};
  for (const auto& key : robots) {
    slot[key] = static_cast<std::size_t>(rec.header.robots_size());
    proto::log::RobotInfo& info = *rec.header.add_robots();
    info.set_team(key.first == 0 ? "blue" : "yellow");
    info.set_number(static_cast<std::uint32_t>(key.second));
    info.set_chassis_radius_m(0.09);
    ++per_team[key.first];
  }
  rec.header.mutable_settings()->set_robots_per_team(static_cast<std::uint32_t>(std::max(per_team[0], per_team[1])));
  for (const Raw& r : raw) {
    WorldFrame frame;
    frame.time_s = r.time_s;
    frame.tick = static_cast<std::uint64_t>(std::llround(r.time_s / 0.001));
    frame.blue_goals = r.blue_goals;
    frame.yellow_goals = r.yellow_goals;
    frame.game_state = r.state;
    frame.robots.resize(robots.size());
    for (RobotFrame& robot : frame.robots) robot.present = false;
    for (const auto& [key, det] : r.robots) {
      RobotFrame& robot = frame.robots[slot[key]];
      robot.present = true;
      robot.x_m = det.x_m;
      robot.y_m = det.y_m;
      robot.orientation_rad = det.orientation_rad;
    }
    if (r.has_ball) frame.ball = {r.ball_x, r.ball_y, 0, 0};
    rec.frames.push_back(std::move(frame));
  }
  if (!rec.frames.empty()) {
    proto::log::LogEnd end;
    end.set_blue_goals(static_cast<std::uint32_t>(blue_goals));
    end.set_yellow_goals(static_cast<std::uint32_t>(yellow_goals));
    end.set_duration_s(rec.frames.back().time_s - rec.frames.front().time_s);
    end.set_frames(rec.frames.size());
    end.set_events(rec.events.size());
    end.set_ended(rec.stop.clean ? "end of the SSL log" : "SSL log damaged");
    rec.end = end;
  }
  return rec;
}

}  // namespace omni::replay
