// Live SSL-Vision output (issue #14), decoded with the tests' own schema
// (tests/server/ssl_wire/vision_wire.proto, fields required as in the public definitions):
// positions, ids, orientations and geometry as the world has them, the camera layouts,
// noise and drops as configured, latency, determinism, the configuration's checks, a real
// match's output, and multicast inside a network namespace of the test's own.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sched.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/config/match_config.hpp"
#include "server/harness/inproc_link.hpp"
#include "server/match/match_setup.hpp"
#include "server/run/match_runner.hpp"
#include "server/ssl/vision_publisher.hpp"
#include "tests/server/ssl_wire/vision_wire.pb.h"

namespace omni::server {
namespace {

// A UDP socket on 127.0.0.1 (or a multicast group) that collects what arrives.
class Receiver {
 public:
  explicit Receiver(std::uint32_t group = 0, std::uint16_t port = 0) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    const int big = 8 << 20;
    (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
    const int one = 1;
    (void)::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(group != 0 ? group : INADDR_LOOPBACK);
    a.sin_port = htons(port);
    ok_ = ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    if (group != 0) {
      ip_mreq join{};
      join.imr_multiaddr.s_addr = htonl(group);
      join.imr_interface.s_addr = htonl(INADDR_LOOPBACK);
      ok_ = ok_ && ::setsockopt(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &join, sizeof join) == 0;
    }
    socklen_t size = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &size);
    port_ = ntohs(a.sin_port);
  }
  ~Receiver() { ::close(fd_); }
  bool ok() const { return ok_; }
  std::uint16_t port() const { return port_; }
  std::vector<std::string> drain() {
    std::vector<std::string> got;
    char buffer[65536];
    for (;;) {
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n < 0) break;
      got.emplace_back(buffer, static_cast<std::size_t>(n));
    }
    return got;
  }

 private:
  int fd_ = -1;
  bool ok_ = false;
  std::uint16_t port_ = 0;
};

ssl_wire::Wrapper decode(const std::string& bytes) {
  ssl_wire::Wrapper w;
  EXPECT_TRUE(w.ParseFromString(bytes)) << "not a complete SSL_WrapperPacket: " << w.InitializationErrorString();
  return w;
}

double angle_gap(double a, double b) { return std::abs(std::remainder(a - b, 2 * std::numbers::pi)); }

// A 6 v 6 world on a Division B field, robots moved off their kick-off spots and turned
// (one past π, to see the orientation wrapped), the ball rolling.
struct Scene {
  MatchRunOptions options;
  field::World world;
  std::vector<ssl::VisionPublisher::Robot> robots;
};

Scene make_scene(bool division_a = false) {
  MatchRunOptions options;
  options.division_a = division_a;
  options.match.robots_per_team = 6;
  Result<field::World> world = field::World::create(match_world(options));
  EXPECT_TRUE(world.ok());
  Scene scene{options, std::move(world).value(), {}};
  for (int i = 0; i < scene.world.robot_count(); ++i) {
    const bool blue = i < 6;
    scene.robots.push_back({blue, i % 6});
    const field::Pose pose{(blue ? -1.0 : 1.0) * (0.5 + 0.6 * (i % 6)), -2.0 + 0.7 * (i % 6), 0.9 * i - 2.0};
    EXPECT_TRUE(scene.world.place_robot(i, pose).ok());
  }
  scene.world.place_ball({0.3, -0.2}, {1.5, 0.8});
  return scene;
}

ssl::VisionOutputOptions vision_unicast_to(std::uint16_t port) {
  ssl::VisionOutputOptions o;
  o.mode = ssl::OutputMode::unicast;
  o.address = {0x7f000001u, port};
  return o;
}

std::unique_ptr<ssl::VisionPublisher> publisher(const Scene& scene, const ssl::VisionOutputOptions& options,
                                                const ssl::VisionRealism& realism = {}, double epoch_s = 1.7e9) {
  Result<std::unique_ptr<ssl::VisionPublisher>> p = ssl::VisionPublisher::create(options, realism, scene.world, scene.robots, epoch_s);
  EXPECT_TRUE(p.ok()) << (p.ok() ? "" : p.error().message);
  return p.ok() ? std::move(p).value() : nullptr;
}

// Steps the world `ticks` times, letting the publisher observe each tick and handing each
// datagram to `seen` with the world as it is when the datagram arrives.
template <class Seen>
void run(Scene& scene, ssl::VisionPublisher& vision, Receiver& receiver, int ticks, Seen seen) {
  const TickRecord record;
  for (int t = 0; t < ticks; ++t) {
    scene.world.step();
    vision.after_tick(record, scene.world);
    for (const std::string& bytes : receiver.drain()) seen(decode(bytes));
  }
}

TEST(SslVision, DetectionsAreTheWorldToTheMillimetreAndTheMilliradian) {
  Scene scene = make_scene();
  Receiver receiver;
  ASSERT_TRUE(receiver.ok());
  const double epoch_s = 1.7e9;
  auto vision = publisher(scene, vision_unicast_to(receiver.port()), {}, epoch_s);
  ASSERT_TRUE(vision);
  int frames = 0;
  std::uint32_t next_number = 0;
  run(scene, *vision, receiver, 1000, [&](const ssl_wire::Wrapper& w) {
    if (!w.has_detection()) return;
    const ssl_wire::Frame& f = w.detection();
    ++frames;
    EXPECT_EQ(f.camera_id(), 0u);
    EXPECT_EQ(f.frame_number(), next_number++);
    EXPECT_NEAR(f.t_capture(), epoch_s + scene.world.time_s(), 1e-6);
    EXPECT_DOUBLE_EQ(f.t_sent(), f.t_capture());
    ASSERT_EQ(f.balls_size(), 1);
    const field::BallState ball = scene.world.ball();
    EXPECT_NEAR(f.balls(0).x(), ball.position_field.x * 1000, 1.0);
    EXPECT_NEAR(f.balls(0).y(), ball.position_field.y * 1000, 1.0);
    ASSERT_EQ(f.robots_blue_size(), 6);
    ASSERT_EQ(f.robots_yellow_size(), 6);
    for (int k = 0; k < 12; ++k) {
      const bool blue = k < 6;
      const ssl_wire::Robot& r = blue ? f.robots_blue(k) : f.robots_yellow(k - 6);
      const int index = blue ? static_cast<int>(r.robot_id()) : 6 + static_cast<int>(r.robot_id());
      const field::Pose& pose = scene.world.robot(index).pose_field;
      EXPECT_NEAR(r.x(), pose.x_m * 1000, 1.0) << "robot " << index;
      EXPECT_NEAR(r.y(), pose.y_m * 1000, 1.0) << "robot " << index;
      EXPECT_LT(angle_gap(r.orientation(), pose.orientation_rad), 1e-3) << "robot " << index;
      EXPECT_LE(std::abs(r.orientation()), std::numbers::pi + 1e-6) << "SSL orientations are −π … π";
    }
  });
  // One frame at t = 0.001 (the first tick), then at every k/60 s up to 1 s.
  int expected = 0;
  for (int k = 0; k / 60.0 <= 1.0 + 1e-9; ++k) ++expected;
  EXPECT_EQ(frames, expected);
  EXPECT_EQ(vision->stats().frames, static_cast<std::uint64_t>(expected));
  EXPECT_EQ(vision->stats().udp.failed, 0u);
}

TEST(SslVision, GeometryDescribesTheFieldAndComesFirstThenEverySecond) {
  for (const bool division_a : {false, true}) {
    Scene scene = make_scene(division_a);
    const field::FieldSpec& spec = scene.world.field();
    Receiver receiver;
    auto vision = publisher(scene, vision_unicast_to(receiver.port()));
    ASSERT_TRUE(vision);
    std::vector<double> geometry_times;
    bool first = true;
    run(scene, *vision, receiver, 2500, [&](const ssl_wire::Wrapper& w) {
      if (first) {
        EXPECT_TRUE(w.has_geometry()) << "the geometry comes first";
      }
      first = false;
      if (!w.has_geometry()) return;
      geometry_times.push_back(scene.world.time_s());
      const ssl_wire::FieldSize& f = w.geometry().field();
      EXPECT_EQ(f.field_length(), std::lround(spec.length_m * 1000));
      EXPECT_EQ(f.field_width(), std::lround(spec.width_m * 1000));
      EXPECT_EQ(f.goal_width(), std::lround(spec.goal_width_m * 1000));
      EXPECT_EQ(f.goal_depth(), std::lround(spec.goal_depth_m * 1000));
      EXPECT_EQ(f.boundary_width(), std::lround(spec.boundary_width_m * 1000));
      EXPECT_EQ(f.penalty_area_depth(), std::lround(spec.defense_area_depth_m * 1000));
      EXPECT_EQ(f.penalty_area_width(), std::lround(spec.defense_area_width_m * 1000));
      EXPECT_EQ(f.center_circle_radius(), std::lround(spec.centre_circle_radius_m * 1000));
      EXPECT_NEAR(f.ball_radius(), scene.world.ball_spec().radius_m * 1000, 1e-3);
      EXPECT_NEAR(f.max_robot_radius(), scene.world.robot_spec(0).chassis_radius_m * 1000, 1e-3);
      std::map<std::string, ssl_wire::Line> lines;
      for (const ssl_wire::Line& l : f.field_lines()) lines[l.name()] = l;
      ASSERT_EQ(lines.size(), 12u);
      EXPECT_NEAR(lines["TopTouchLine"].p1().y(), spec.width_m * 500, 1e-3);
      EXPECT_NEAR(lines["BottomTouchLine"].p2().y(), -spec.width_m * 500, 1e-3);
      EXPECT_NEAR(lines["RightGoalLine"].p1().x(), spec.length_m * 500, 1e-3);
      EXPECT_NEAR(lines["LeftPenaltyStretch"].p1().x(), (-spec.length_m / 2 + spec.defense_area_depth_m) * 1000, 1e-3);
      EXPECT_NEAR(lines["LeftPenaltyStretch"].p2().y(), spec.defense_area_width_m * 500, 1e-3);
      ASSERT_EQ(f.field_arcs_size(), 1);
      EXPECT_EQ(f.field_arcs(0).name(), "CenterCircle");
      EXPECT_NEAR(f.field_arcs(0).radius(), spec.centre_circle_radius_m * 1000, 1e-3);
    });
    ASSERT_EQ(geometry_times.size(), 3u) << "at the start, at 1 s and at 2 s";
    EXPECT_NEAR(geometry_times[1], 1.0, 1e-9);
    EXPECT_NEAR(geometry_times[2], 2.0, 1e-9);
  }
}

TEST(SslVision, FourAndEightCamerasSplitTheFloorWithOverlap) {
  for (const int cameras : {2, 4, 8}) {
    Scene scene = make_scene(true);
    ssl::VisionOutputOptions o;
    Receiver receiver;
    o = vision_unicast_to(receiver.port());
    o.cameras = cameras;
    o.camera_overlap_m = 0.5;
    // Robot 0 on the centre spot (every camera's corner), robot 1 deep in the −x, −y corner.
    ASSERT_TRUE(scene.world.place_robot(0, {0.0, 0.0, 0.0}).ok());
    ASSERT_TRUE(scene.world.place_robot(1, {-5.5, -4.0, 0.0}).ok());
    auto vision = publisher(scene, o);
    ASSERT_TRUE(vision);
    ASSERT_EQ(vision->cameras().size(), static_cast<std::size_t>(cameras));
    std::map<std::uint32_t, int> packets;
    std::map<int, std::map<std::uint32_t, int>> seen_by;  // robot → camera → times
    run(scene, *vision, receiver, 100, [&](const ssl_wire::Wrapper& w) {
      if (!w.has_detection()) return;
      const ssl_wire::Frame& f = w.detection();
      ++packets[f.camera_id()];
      const ssl::CameraView& view = vision->cameras().at(f.camera_id());
      for (const ssl_wire::Robot& r : f.robots_blue()) {
        EXPECT_TRUE(view.sees({r.x() / 1000.0, r.y() / 1000.0})) << "camera " << f.camera_id() << " reports what it cannot see";
        ++seen_by[static_cast<int>(r.robot_id())][f.camera_id()];
      }
    });
    ASSERT_EQ(packets.size(), static_cast<std::size_t>(cameras));
    for (const auto& [camera, n] : packets) EXPECT_EQ(n, packets.begin()->second) << "camera " << camera;
    // The centre spot: on the corner of 2 (two cameras) or 4 cameras (grids with rows).
    EXPECT_EQ(seen_by[0].size(), static_cast<std::size_t>(cameras == 2 ? 2 : 4));
    EXPECT_EQ(seen_by[1].size(), 1u);
    EXPECT_EQ(seen_by[1].begin()->first, 0u) << "camera 0 is the −x, −y corner";
    for (int robot = 0; robot < 6; ++robot) EXPECT_FALSE(seen_by[robot].empty()) << "blue " << robot << " seen by no camera";
  }
}

TEST(SslVision, NoiseAndDropsAreAsConfiguredAndSeeded) {
  const double sigma_m = 0.02;
  const double sigma_rad = 0.01;
  const double drop = 0.25;
  auto sample = [&](std::uint64_t seed, std::vector<std::string>* bytes) {
    Scene scene = make_scene();
    scene.world.place_ball({0.3, -0.2});  // everything still: the truth is fixed
    Receiver receiver;
    ssl::VisionOutputOptions o = vision_unicast_to(receiver.port());
    o.drop_probability = drop;
    o.rate_hz = 500;  // many frames, quickly
    auto vision = publisher(scene, o, {sigma_m, sigma_rad, 0.0, seed});
    std::vector<double> dx, dtheta;
    std::size_t detections = 0;
    std::size_t possible = 0;
    run(scene, *vision, receiver, 4000, [&](const ssl_wire::Wrapper& w) {
      if (!w.has_detection()) return;
      if (bytes != nullptr) bytes->push_back(w.SerializeAsString());
      const ssl_wire::Frame& f = w.detection();
      possible += 13;
      detections += static_cast<std::size_t>(f.balls_size() + f.robots_blue_size() + f.robots_yellow_size());
      for (const ssl_wire::Robot& r : f.robots_blue()) {
        const field::Pose& truth = scene.world.robot(static_cast<int>(r.robot_id())).pose_field;
        dx.push_back(r.x() / 1000.0 - truth.x_m);
        dtheta.push_back(std::remainder(r.orientation() - truth.orientation_rad, 2 * std::numbers::pi));
      }
    });
    const auto moments = [](const std::vector<double>& v) {
      double mean = 0;
      for (double x : v) mean += x;
      mean /= static_cast<double>(v.size());
      double var = 0;
      for (double x : v) var += (x - mean) * (x - mean);
      return std::pair{mean, std::sqrt(var / static_cast<double>(v.size() - 1))};
    };
    const auto [mean_x, sd_x] = moments(dx);
    const auto [mean_t, sd_t] = moments(dtheta);
    const double n = static_cast<double>(dx.size());
    EXPECT_GT(n, 5000);
    EXPECT_NEAR(sd_x, sigma_m, 0.05 * sigma_m);
    EXPECT_NEAR(sd_t, sigma_rad, 0.05 * sigma_rad);
    EXPECT_LT(std::abs(mean_x), 5 * sigma_m / std::sqrt(n));
    EXPECT_LT(std::abs(mean_t), 5 * sigma_rad / std::sqrt(n));
    const double kept = static_cast<double>(detections) / static_cast<double>(possible);
    EXPECT_NEAR(kept, 1 - drop, 5 * std::sqrt(drop * (1 - drop) / static_cast<double>(possible)));
    EXPECT_EQ(vision->stats().dropped_detections, possible - detections);
  };
  std::vector<std::string> first, again, other;
  sample(5, &first);
  sample(5, &again);
  sample(6, &other);
  EXPECT_EQ(first, again) << "the same seed sends the same bytes";
  EXPECT_NE(first, other);
}

TEST(SslVision, LatencyDelaysTheSendNotTheCapture) {
  Scene scene = make_scene();
  Receiver receiver;
  const double epoch_s = 1.7e9;
  const double latency_s = 0.05;
  auto vision = publisher(scene, vision_unicast_to(receiver.port()), {0, 0, latency_s, 1}, epoch_s);
  ASSERT_TRUE(vision);
  std::map<long, field::Vec2> ball_at;  // world tick → ball position then
  const TickRecord record;
  int checked = 0;
  for (int t = 0; t < 600; ++t) {
    scene.world.step();
    ball_at[scene.world.tick()] = scene.world.ball().position_field;
    vision->after_tick(record, scene.world);
    for (const std::string& bytes : receiver.drain()) {
      const ssl_wire::Wrapper w = decode(bytes);
      if (!w.has_detection()) continue;
      const ssl_wire::Frame& f = w.detection();
      const double captured = f.t_capture() - epoch_s;
      EXPECT_NEAR(f.t_sent() - f.t_capture(), latency_s, 1e-6);
      EXPECT_NEAR(scene.world.time_s() - captured, latency_s, 0.5e-3) << "sent when the latency has passed";
      const field::Vec2 then = ball_at.at(std::lround(captured / scene.world.step_s()));
      EXPECT_NEAR(f.balls(0).x(), then.x * 1000, 1.0) << "the ball where it was at the capture";
      EXPECT_GT(std::abs(f.balls(0).x() - scene.world.ball().position_field.x * 1000), 10.0) << "the ball has moved on since";
      ++checked;
    }
  }
  EXPECT_GT(checked, 25);
  // What is in flight is what the latency holds back, however long vision runs.
  EXPECT_LE(vision->in_flight(), static_cast<std::size_t>(std::ceil(latency_s * 60)) + 1);
  EXPECT_GE(vision->in_flight(), 1u);
}

TEST(SslVision, BadOptionsAreRefusedSayingWhat) {
  Scene scene = make_scene();
  const auto refused = [&](ssl::VisionOutputOptions o, const std::string& words) {
    Result<std::unique_ptr<ssl::VisionPublisher>> p = ssl::VisionPublisher::create(o, {}, scene.world, scene.robots, 0);
    ASSERT_FALSE(p.ok());
    EXPECT_NE(p.error().message.find(words), std::string::npos) << p.error().message;
  };
  ssl::VisionOutputOptions o = vision_unicast_to(10020);
  o.cameras = 3;
  refused(o, "cameras: 3");
  o = vision_unicast_to(10020);
  o.rate_hz = 0;
  refused(o, "rate_hz");
  o = vision_unicast_to(10020);
  o.address = ssl::kDefaultMulticastVision;
  refused(o, "is a multicast address");
  o.mode = ssl::OutputMode::multicast;
  o.address = ssl::kDefaultUnicastVision;
  refused(o, "is not a multicast address");
  o = vision_unicast_to(10020);
  o.drop_probability = 1.5;
  refused(o, "vision_drop_probability");
  std::vector<ssl::VisionPublisher::Robot> too_few(scene.robots.begin(), scene.robots.begin() + 3);
  EXPECT_FALSE(ssl::VisionPublisher::create(vision_unicast_to(10020), {}, scene.world, too_few, 0).ok());
  for (const char* bad : {"127.0.0.1", "localhost:10020", "127.0.0.1:0", "127.0.0.1:70000", "127.0.0.1:10020x", "1.2.3:5"}) {
    EXPECT_FALSE(ssl::UdpAddress::parse(bad).ok()) << bad;
  }
  EXPECT_TRUE(ssl::UdpAddress::parse("127.0.0.1:0", true).ok()) << "an address to listen on may ask for any free port";
  EXPECT_FALSE(ssl::UdpAddress::parse("127.0.0.1:65536", true).ok());
  Result<ssl::UdpAddress> good = ssl::UdpAddress::parse("224.5.23.2:10006");
  ASSERT_TRUE(good.ok());
  EXPECT_TRUE(good.value().multicast());
  EXPECT_EQ(good.value().text(), "224.5.23.2:10006");
}

TEST(SslVision, TheConfigurationTurnsItOnAndNamesWhatIsWrong) {
  Result<LoadedConfig> loaded = parse_match_config("ssl { vision { mode: \"multicast\" cameras: 4 } }\nrealism { vision_drop_probability: 0.1 }", "m.txtpb");
  ASSERT_TRUE(loaded.ok());
  Result<MatchRunOptions> o = match_run_options(loaded.value());
  ASSERT_TRUE(o.ok()) << o.error().message;
  EXPECT_EQ(o.value().vision.mode, ssl::OutputMode::multicast);
  EXPECT_EQ(o.value().vision.address.text(), "224.5.23.2:10020") << "the multicast mode's own default address";
  EXPECT_EQ(o.value().vision.cameras, 4);
  EXPECT_DOUBLE_EQ(o.value().vision.drop_probability, 0.1);
  // Round trip: the configuration written from the options runs the same vision.
  Result<MatchRunOptions> again = match_run_options(match_config_of(o.value()));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.value().vision.address.text(), "224.5.23.2:10020");
  EXPECT_EQ(again.value().vision.cameras, 4);
  // The default is off, to 127.0.0.1:10020.
  Result<MatchRunOptions> plain = match_run_options(proto::MatchConfig{});
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain.value().vision.mode, ssl::OutputMode::off);
  EXPECT_EQ(plain.value().vision.address.text(), "127.0.0.1:10020");
  for (const auto& [text, words] : std::vector<std::pair<std::string, std::string>>{
           {"ssl { vision { mode: \"loud\" } }", "m.txtpb:1:16: ssl.vision.mode: 'loud' is not off, unicast or multicast"},
           {"ssl { vision { cameras: 3 } }", "ssl.vision.cameras: 3"},
           {"ssl { vision { mode: \"unicast\" address: \"224.5.23.2:10020\" } }", "ssl.vision.address: 224.5.23.2:10020 is a multicast"},
           {"ssl { vision { address: \"here\" } }", "ssl.vision.address: 'here' is not an IPv4 address"},
           {"realism { vision_drop_probability: 2 }", "realism.vision_drop_probability: 2 is not 0"},
           {"ssl { vision { rate_hz: 5000 } }", "ssl.vision.rate_hz"}}) {
    Result<LoadedConfig> l = parse_match_config(text, "m.txtpb");
    ASSERT_TRUE(l.ok()) << text;
    Result<MatchRunOptions> r = match_run_options(l.value());
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_NE(r.error().message.find(words), std::string::npos) << r.error().message;
  }
}

TEST(SslExternalTeamConfig, AnExternalTeamNeedsRealtimeAndItsPortsAreChecked) {
  const auto options = [](const std::string& text) { return match_run_options(parse_match_config(text, "m.txtpb").value()); };
  Result<MatchRunOptions> lockstep = options("blue { strategy: \"external\" }");
  ASSERT_FALSE(lockstep.ok());
  EXPECT_NE(lockstep.error().message.find("blue.strategy: external"), std::string::npos) << lockstep.error().message;
  EXPECT_NE(lockstep.error().message.find("realtime"), std::string::npos) << lockstep.error().message;
  Result<MatchRunOptions> ok = options(
      "yellow { strategy: \"external\" } clock { clock: \"realtime\" } ssl { yellow_control: \"127.0.0.1:20302\" "
      "yellow_controller: \"127.0.0.1:40000\" }");
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(ok.value().yellow_external.listen.text(), "127.0.0.1:20302");
  ASSERT_TRUE(ok.value().yellow_external.controller.has_value());
  EXPECT_EQ(ok.value().yellow_external.controller->text(), "127.0.0.1:40000");
  EXPECT_EQ(ok.value().blue_external.listen.text(), "127.0.0.1:10301") << "the simulation protocol's blue port";
  EXPECT_FALSE(ok.value().blue_external.controller.has_value());
  Result<MatchRunOptions> again = match_run_options(match_config_of(ok.value()));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.value().yellow_external.controller->text(), "127.0.0.1:40000");
  for (const auto& [text, words] : std::vector<std::pair<std::string, std::string>>{
           {"ssl { blue_control: \"224.5.23.2:10301\" }", "ssl.blue_control: 224.5.23.2:10301 is a multicast address"},
           {"ssl { yellow_control: \"10302\" }", "ssl.yellow_control: '10302' is not an IPv4 address"},
           {"ssl { blue_controller: \"me\" }", "ssl.blue_controller: 'me'"}}) {
    Result<MatchRunOptions> r = options(text);
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_NE(r.error().message.find(words), std::string::npos) << r.error().message;
  }
}

nlohmann::json play(MatchRunOptions options) {
  options.inproc_agents = true;
  options.clock.clock = Clock::lockstep;
  options.progress_interval_s = 0;
  Result<nlohmann::json> summary = run_match(options, MatchRunHooks::in_process(inproc_agents()));
  EXPECT_TRUE(summary.ok()) << (summary.ok() ? "" : summary.error().message);
  return summary.ok() ? summary.value() : nlohmann::json();
}

TEST(SslVision, AMatchSendsVisionAndPlaysExactlyAsWithout) {
  MatchRunOptions options;
  options.match.robots_per_team = 3;
  options.match.referee.half_s = 1.0;
  options.match.vision_noise_m = 0.003;
  options.match.vision_latency_frames = 1;
  options.match.seed = 11;
  const nlohmann::json without = play(options);
  Receiver receiver;
  options.vision = vision_unicast_to(receiver.port());
  options.vision.cameras = 4;
  const nlohmann::json with = play(options);
  EXPECT_EQ(with.value("state_hash", "a"), without.value("state_hash", "b")) << "vision output changes nothing";
  ASSERT_TRUE(with.contains("vision"));
  const double sim_s = with["sim_time_s"].get<double>();
  const auto frames = with["vision"]["frames"].get<std::uint64_t>();
  EXPECT_NEAR(static_cast<double>(frames), 60 * sim_s, 2.0);
  int detections = 0;
  std::map<std::uint32_t, int> per_camera;
  std::map<std::uint32_t, std::uint32_t> robots_seen;  // id → bit per team
  for (const std::string& bytes : receiver.drain()) {
    const ssl_wire::Wrapper w = decode(bytes);
    if (!w.has_detection()) continue;
    ++detections;
    ++per_camera[w.detection().camera_id()];
    for (const ssl_wire::Robot& r : w.detection().robots_blue()) robots_seen[r.robot_id()] |= 1;
    for (const ssl_wire::Robot& r : w.detection().robots_yellow()) robots_seen[r.robot_id()] |= 2;
  }
  EXPECT_EQ(static_cast<std::uint64_t>(detections), with["vision"]["detection_packets"].get<std::uint64_t>());
  EXPECT_EQ(per_camera.size(), 4u);
  ASSERT_EQ(robots_seen.size(), 3u);
  for (const auto& [id, teams] : robots_seen) EXPECT_EQ(teams, 3u) << "robot " << id << " of both teams";
  EXPECT_EQ(with["vision"]["send_failures"].get<std::uint64_t>(), 0u);
  EXPECT_FALSE(without.contains("vision"));
}

// Multicast only inside a network namespace of the test's own, with multicast enabled on
// its loopback (never from the machine's own namespace: there it would leave through the
// real interface). The child process makes the namespace, sends and receives there, and
// exits 0 (received and decoded), 1 (failed) or 77 (no namespace here: skipped).
TEST(SslVision, MulticastInsideANetworkNamespace) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (::unshare(CLONE_NEWNET) != 0 && ::unshare(CLONE_NEWUSER | CLONE_NEWNET) != 0) ::_exit(77);
    if (std::system("ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo") != 0) ::_exit(77);
    Scene scene = make_scene();
    Receiver receiver(ssl::kDefaultMulticastVision.ipv4, 10020);
    if (!receiver.ok()) ::_exit(1);
    ssl::VisionOutputOptions o;
    o.mode = ssl::OutputMode::multicast;
    o.address = ssl::kDefaultMulticastVision;
    o.multicast_interface = "127.0.0.1";
    Result<std::unique_ptr<ssl::VisionPublisher>> vision = ssl::VisionPublisher::create(o, {}, scene.world, scene.robots, 0);
    if (!vision.ok()) ::_exit(1);
    int frames = 0;
    const TickRecord record;
    for (int t = 0; t < 100; ++t) {
      scene.world.step();
      vision.value()->after_tick(record, scene.world);
      for (const std::string& bytes : receiver.drain()) {
        ssl_wire::Wrapper w;
        if (!w.ParseFromString(bytes)) ::_exit(1);
        if (w.has_detection() && w.detection().robots_blue_size() == 6) ++frames;
      }
    }
    ::_exit(frames >= 6 ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  if (WEXITSTATUS(status) == 77) GTEST_SKIP() << "no network namespace here (unshare -n needs root or user namespaces)";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "multicast vision was not received inside the namespace";
}

}  // namespace
}  // namespace omni::server
