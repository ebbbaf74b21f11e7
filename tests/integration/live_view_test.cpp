// Issue #15: the live view in a real browser. A lockstep match with in-process agents is
// served with --view; headless Chromium, driven through its DevTools pipe with real mouse
// events, watches it, drags the ball, injects a fault, pauses, steps, changes the speed —
// and a second browser without the steering token watches and is refused. What the page
// drew is checked against the match's log, and the log re-simulates (--verify).

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cdp_browser.hpp"
#include "replay/tools/recording.hpp"
#include "replay/tools/verify.hpp"
#include "tools/child_process.hpp"
#include "temp_files.hpp"
#include "tests/server/loopback_http.hpp"

namespace omni {
namespace {

using tools::ChildProcess;
using testing_support::temp_path;
using Json = nlohmann::json;

const Json& robot_named(const Json& probe, const std::string& name) {
  for (const Json& r : probe["robots"]) {
    if (r["name"] == name) return r;
  }
  static const Json none;
  return none;
}

void sleep_s(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

// POST /steer to the view at `link` (http://127.0.0.1:PORT/#token=…) with its token; the
// reply's first line ("" if none came within 3 s).
std::string steer(const std::string& link, const std::string& body) {
  std::smatch m;
  if (!std::regex_search(link, m, std::regex(":([0-9]+)/#token=([0-9a-f]+)"))) return "";
  const std::string reply = test::http_exchange(static_cast<std::uint16_t>(std::stoi(m[1])),
                                                "POST /steer HTTP/1.1\r\nX-Omniteam-Token: " + m[2].str() +
                                                    "\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body);
  return reply.substr(0, reply.find("\r\n"));
}

// Agent processes outlive a pause longer than their 1 s server-silence limit, in either
// clock: while the clock is held, the hub keeps repeating the last tick to them.
TEST(LiveView, AgentProcessesSurviveAPauseLongerThanTheirSilenceLimitInBothClocks) {
  for (const std::string clock : {"lockstep", "realtime"}) {
    const std::string summary = temp_path("paused_" + clock + ".json");
    ChildProcess match({OMNITEAM, "match", "--robots-per-team", "2", "--duration-s", "2", "--clock", clock, "--view", "0",
                        "--view-paused", "--quiet", "--summary-json", summary},
                       "paused_match_" + clock);
    std::string link;
    for (int k = 0; k < 600 && link.empty(); ++k) {
      std::smatch m;
      const std::string said = match.errors();
      if (std::regex_search(said, m, std::regex("\\(steer: (\\S+)\\)"))) link = m[1];
      sleep_s(0.05);
    }
    ASSERT_FALSE(link.empty()) << match.errors();
    sleep_s(2.5);  // held, well past the agents' 1 s silence limit
    EXPECT_EQ(steer(link, R"({"action":"resume"})"), "HTTP/1.1 200 OK") << clock;
    ASSERT_EQ(match.wait(60.0), 0) << clock << ": " << match.errors();
    std::ifstream in(summary);
    const Json s = Json::parse(in, nullptr, false);
    ASSERT_TRUE(s.is_object()) << clock;
    EXPECT_EQ(s["stopped"], false) << clock;
    for (const Json& robot : s["robots"]) {
      EXPECT_EQ(robot["taken_out"], "") << clock << ": " << robot["team"] << " " << robot["number"] << " was given up";
      EXPECT_GT(robot["packets"]["held"].get<int>(), 0) << clock << ": the last tick was repeated while held";
      // Lockstep: most of the 2000 ticks answered. Realtime: how many answers come in time
      // depends on the machine's load (913 under ASan beside a build); that they answer at
      // all once the clock runs is what says they outlived the pause.
      EXPECT_GT(robot["answered"].get<int>(), clock == "lockstep" ? 1000 : 0) << clock;
    }
    std::filesystem::remove(summary);
  }
}

TEST(LiveView, HeadlessChromiumWatchesAndSteersALiveMatchAndTheLogReSimulates) {
  ASSERT_EQ(::access("/usr/bin/chromium", X_OK), 0) << "chromium is missing: ./setup.sh installs it";
  const std::string log = temp_path("live.omlog");
  ChildProcess server({OMNITEAM_SERVER, "--match", "--agents", "inproc", "--robots-per-team", "3", "--half-s", "15",
                       "--view", "0", "--view-paused", "--log", log},
                      "live_view_server");
  ASSERT_TRUE(server.wait_for_output("(steer: ", 60.0)) << server.errors();
  std::smatch m;
  const std::string out = server.output();
  ASSERT_TRUE(std::regex_search(out, m, std::regex("live view: (http://127\\.0\\.0\\.1:[0-9]+/) \\(steer: (\\S+)\\)"))) << out;
  const std::string watching = m[1], steering = m[2];
  ASSERT_THAT(steering, ::testing::StartsWith(watching + "#token="));

  test::HeadlessBrowser a(temp_path("browser_a"));
  ASSERT_TRUE(a.started());
  ASSERT_TRUE(a.open(steering));
  // Held from the start, after the kick-off's first frame.
  Json p = a.wait_for([](const Json& q) { return q["live"]["connected"] == true && q["live"]["frames_received"] >= 1 &&
                                                 q["live"]["paused"] == true; },
                      30.0);
  ASSERT_TRUE(p.is_object());
  ASSERT_EQ(p["live"]["paused"], true) << p.dump();
  EXPECT_TRUE(p["errors"].empty()) << p["errors"].dump();
  EXPECT_EQ(p["live"]["steering"], true);
  const Json first = p;  // compared with the log's frame of the same tick below
  const double ppm = first["pixels_per_metre"].get<double>();

  // Drag the ball 120 px right and 60 px down; the placement waits for the next step.
  const double bx = first["ball"]["x_px"].get<double>(), by = first["ball"]["y_px"].get<double>();
  a.drag(bx, by, bx + 120, by + 60);
  p = a.wait_for([](const Json& q) { return q["live"]["answers"] >= 1; }, 10.0);
  ASSERT_EQ(p["live"]["last_answer"]["status"], 200) << p["live"].dump();
  EXPECT_EQ(p["live"]["last_answer"]["action"], "place_ball");

  // Select blue 1 by clicking it, and inject an open motor on its wheel 1.
  const Json& blue1 = robot_named(first, "blue:1");
  ASSERT_TRUE(blue1.is_object());
  a.click(blue1["x_px"].get<double>(), blue1["y_px"].get<double>());
  p = a.wait_for([](const Json& q) { return q["selected"] == "blue:1"; }, 10.0);
  ASSERT_EQ(p["selected"], "blue:1");
  ASSERT_TRUE(a.choose("fault_wheel", "1"));
  ASSERT_TRUE(a.choose("fault_kind", "motor_open"));
  ASSERT_TRUE(a.click_element("fault"));
  p = a.wait_for([](const Json& q) { return q["live"]["answers"] >= 2; }, 10.0);
  ASSERT_EQ(p["live"]["last_answer"]["status"], 200) << p["live"].dump();
  EXPECT_EQ(p["live"]["last_answer"]["action"], "fault");

  // One step: the next frame comes, with the ball where it was dropped; then held again.
  const std::uint64_t tick0 = first["tick"].get<std::uint64_t>();
  ASSERT_TRUE(a.click_element("step"));
  p = a.wait_for([&](const Json& q) { return q["tick"].get<std::uint64_t>() > tick0 && q["live"]["paused"] == true; }, 10.0);
  ASSERT_GT(p["tick"].get<std::uint64_t>(), tick0);
  const Json stepped = p;
  EXPECT_NEAR(stepped["ball"]["x_px"].get<double>(), bx + 120, 2.0) << "the ball is drawn where it was dropped";
  EXPECT_NEAR(stepped["ball"]["y_px"].get<double>(), by + 60, 2.0);

  // Paused: the sim clock stands.
  sleep_s(1.0);
  EXPECT_EQ(a.probe()["tick"], stepped["tick"]) << "a paused match does not advance";

  // 1×, resume: the page follows the match; the fault shows in blue 1's health.
  ASSERT_TRUE(a.choose("live_speed", "1"));
  p = a.wait_for([](const Json& q) { return q["live"]["speed"] == "1"; }, 10.0);
  ASSERT_EQ(p["live"]["speed"], "1");
  ASSERT_TRUE(a.click_element("pause"));  // it reads "resume" while paused
  p = a.wait_for([](const Json& q) { return q["live"]["paused"] == false && q["t"].get<double>() > 0.2; }, 10.0);
  ASSERT_EQ(p["live"]["paused"], false) << p["live"].dump();
  p = a.wait_for([](const Json& q) { return robot_named(q, "blue:1")["health"] == 2; }, 10.0);
  ASSERT_EQ(robot_named(p, "blue:1")["health"], 2) << "blue 1 shown degraded: " << p.dump();
  const double degraded_shown_s = p["t"].get<double>();
  const double t_a = a.probe()["t"].get<double>();
  sleep_s(1.0);
  const double t_b = a.probe()["t"].get<double>();
  EXPECT_GT(t_b - t_a, 0.3) << "at 1× the page follows the match";

  // A second browser without the token watches the same match, and cannot steer.
  {
    test::HeadlessBrowser b(temp_path("browser_b"));
    ASSERT_TRUE(b.open(watching));
    Json q = b.wait_for([](const Json& r) { return r["live"]["frames_received"] >= 3; }, 30.0);
    ASSERT_GE(q["live"]["frames_received"].get<int>(), 3);
    EXPECT_EQ(q["live"]["steering"], false);
    EXPECT_TRUE(q["errors"].empty()) << q["errors"].dump();
    EXPECT_NEAR(q["t"].get<double>(), a.probe()["t"].get<double>(), 0.5) << "both pages show the same match";
    ASSERT_TRUE(b.click_element("pause"));
    q = b.wait_for([](const Json& r) { return r["live"]["answers"] >= 1; }, 10.0);
    EXPECT_EQ(q["live"]["last_answer"]["status"], 403) << q["live"].dump();
    const double bbx = q["ball"]["x_px"].get<double>(), bby = q["ball"]["y_px"].get<double>();
    b.drag(bbx, bby, bbx - 100, bby - 100);
    q = b.wait_for([](const Json& r) { return r["live"]["answers"] >= 2; }, 10.0);
    EXPECT_EQ(q["live"]["last_answer"]["status"], 403) << q["live"].dump();
    sleep_s(0.5);
    const Json still = a.probe();
    EXPECT_EQ(still["live"]["paused"], false) << "the watcher's pause was refused";
  }

  // Paused again from the page with the token: the clock stands.
  ASSERT_TRUE(a.click_element("pause"));
  p = a.wait_for([](const Json& q) { return q["live"]["paused"] == true; }, 10.0);
  ASSERT_EQ(p["live"]["paused"], true);
  sleep_s(0.3);
  const Json held = a.probe();
  sleep_s(1.0);
  EXPECT_EQ(a.probe()["tick"], held["tick"]);

  // As fast as possible to the end.
  ASSERT_TRUE(a.choose("live_speed", "max"));
  a.wait_for([](const Json& q) { return q["live"]["speed"] == "max"; }, 10.0);
  ASSERT_TRUE(a.click_element("pause"));
  p = a.wait_for([](const Json& q) { return q["live"]["ended"] == true; }, 90.0);
  EXPECT_EQ(p["live"]["ended"], true);
  EXPECT_TRUE(p["errors"].empty()) << p["errors"].dump();
  ASSERT_EQ(server.wait(60.0), 0) << server.errors();

  // The log: what the page drew, the steering, and a re-simulation that matches.
  Result<replay::Recording> read = replay::read_recording(log, {}, replay::KeepFrames::yes);
  ASSERT_TRUE(read.ok()) << read.error().message;
  const replay::Recording& rec = read.value();
  const double length = rec.header.field().length_m(), width = rec.header.field().width_m(), boundary = rec.header.field().boundary_m();
  const double margin = first["canvas"]["width"].get<double>() - (length + 2 * boundary) * ppm;  // both margins
  const auto x_px = [&](double x) { return margin / 2 + (x + length / 2 + boundary) * ppm; };
  const auto y_px = [&](double y) { return margin / 2 + (width / 2 + boundary - y) * ppm; };
  const auto frame_at = [&](std::uint64_t tick) -> const replay::WorldFrame* {
    for (const replay::WorldFrame& f : rec.frames) {
      if (f.tick == tick) return &f;
    }
    return nullptr;
  };
  const replay::WorldFrame* f0 = frame_at(tick0);
  ASSERT_NE(f0, nullptr) << tick0;
  for (int r = 0; r < rec.header.robots_size(); ++r) {
    const replay::RobotFrame& robot = f0->robots[static_cast<std::size_t>(r)];
    const Json& drawn = first["robots"][static_cast<std::size_t>(r)];
    EXPECT_NEAR(drawn["x_m"].get<double>(), robot.x_m, 1e-3) << drawn["name"];
    EXPECT_NEAR(drawn["y_m"].get<double>(), robot.y_m, 1e-3) << drawn["name"];
    EXPECT_NEAR(drawn["x_px"].get<double>(), x_px(robot.x_m), 0.6) << drawn["name"];
    EXPECT_NEAR(drawn["y_px"].get<double>(), y_px(robot.y_m), 0.6) << drawn["name"];
  }
  EXPECT_NEAR(first["ball"]["x_px"].get<double>(), x_px(f0->ball.x_m), 0.6);
  // The drag: where the mouse let go, in metres by the page's mapping worked out here.
  const double target_x = (bx + 120 - margin / 2) / ppm - length / 2 - boundary;
  const double target_y = width / 2 + boundary - (by + 60 - margin / 2) / ppm;
  const proto::log::Event* placed = nullptr;
  const proto::log::Event* fault = nullptr;
  int steering_events = 0;
  for (const proto::log::Event& e : rec.events) {
    if (e.kind() == "outside_placement" && e.detail() == "ball" && placed == nullptr) placed = &e;
    if (e.kind() == "outside_fault" && fault == nullptr) fault = &e;
    if (e.kind() == "steering") ++steering_events;
  }
  ASSERT_NE(placed, nullptr);
  ASSERT_GE(placed->values_size(), 2);
  EXPECT_NEAR(placed->values(0), target_x, 1.0 / ppm);
  EXPECT_NEAR(placed->values(1), target_y, 1.0 / ppm);
  const replay::WorldFrame* f1 = frame_at(stepped["tick"].get<std::uint64_t>());
  ASSERT_NE(f1, nullptr);
  EXPECT_NEAR(f1->ball.x_m, target_x, 0.02) << "the world has the ball where it was dropped";
  EXPECT_NEAR(f1->ball.y_m, target_y, 0.02);
  ASSERT_NE(fault, nullptr);
  EXPECT_EQ(fault->team(), "blue");
  EXPECT_EQ(fault->robot(), 1);
  EXPECT_EQ(fault->detail(), "wheel 1: motor_open");
  // Found within the firmware's detection time (100 ms at most) and a vision frame.
  double degraded_s = -1;
  for (const replay::WorldFrame& f : rec.frames) {
    if (f.time_s >= fault->time_s() && f.robots[1].health == 2) {
      degraded_s = f.time_s;
      break;
    }
  }
  ASSERT_GE(degraded_s, 0) << "blue 1 never degraded";
  EXPECT_LE(degraded_s - fault->time_s(), 0.1 + 1.0 / 60 + 1e-9);
  EXPECT_LE(degraded_shown_s - fault->time_s(), 0.1 + 1.0 / 60 + 0.2) << "the page showed it (frames 1/30 s apart at 1×)";
  EXPECT_GE(steering_events, 5) << "pause, step, speed, resume, … are logged";
  Result<replay::VerifyReport> verify = replay::verify_log(log);
  ASSERT_TRUE(verify.ok()) << verify.error().message;
  EXPECT_TRUE(verify.value().matches) << verify.value().divergence;
  std::filesystem::remove(log);
}

}  // namespace
}  // namespace omni
