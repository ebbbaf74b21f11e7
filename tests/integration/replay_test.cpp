// Match logs through the real programs: a server killed with SIGKILL, a log that hits a
// file-size limit mid-match, a process-agent match recorded, re-simulated and read back
// with omniteam replay, and the viewer page opened in headless Chromium.

#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cdp_browser.hpp"
#include "png_image.hpp"
#include "replay/format/log_reader.hpp"
#include "replay/tools/html_viewer.hpp"
#include "replay/tools/recording.hpp"
#include "replay/tools/verify.hpp"
#include "tools/child_process.hpp"
#include "temp_files.hpp"

namespace omni {
namespace {

using ::testing::HasSubstr;
using tools::ChildProcess;
using testing_support::temp_path;

std::uintmax_t size_of(const std::string& path) {
  std::error_code error;
  const auto size = std::filesystem::file_size(path, error);
  return error ? 0 : size;
}

TEST(MatchLogProcess, AServerKilledMidMatchLeavesALogThatReadsAndReSimulatesUpToItsLastRecord) {
  const std::string log = temp_path("killed.omlog");
  ChildProcess server({OMNITEAM_SERVER, "--match", "--agents", "inproc", "--robots-per-team", "3", "--half-s", "600",
                       "--log", log},
                      "killed_server");
  ASSERT_TRUE(server.started());
  // Bounded: wait for at least 3 s of play on disk (≈ 180 frames), then kill without warning.
  for (int i = 0; i < 400 && size_of(log) < 150'000; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_GE(size_of(log), 150'000u) << server.errors();
  server.signal(SIGKILL);
  EXPECT_EQ(server.wait(10.0), 128 + SIGKILL);
  Result<replay::Recording> recording = replay::read_recording(log, {}, replay::KeepFrames::yes);
  ASSERT_TRUE(recording.ok()) << recording.error().message;
  const replay::Recording& r = recording.value();
  EXPECT_FALSE(r.end.has_value());  // never closed
  EXPECT_GT(r.frames.size(), 150u);
  EXPECT_LE(r.stop.offset, size_of(log));
  // Either the last record was whole (the data simply ends) or it was cut: both are said.
  EXPECT_THAT(r.stop.reason, ::testing::AnyOf(HasSubstr("no index"), HasSubstr("cut short")));
  // The recorded part is a deterministic match: it re-simulates frame for frame.
  Result<replay::VerifyReport> verify = replay::verify_log(log);
  ASSERT_TRUE(verify.ok()) << verify.error().message;
  EXPECT_TRUE(verify.value().matches) << verify.value().divergence;
  EXPECT_GE(verify.value().frames_checked + 1, r.frames.size());
  // omniteam replay reads it and says where it stopped.
  ChildProcess replay({OMNITEAM, "replay", log}, "killed_replay");
  EXPECT_EQ(replay.wait(60.0), 0) << replay.errors();
  EXPECT_THAT(replay.output(), HasSubstr("Score: blue"));
  EXPECT_THAT(replay.output() + replay.errors(), ::testing::AnyOf(HasSubstr("no index"), HasSubstr("cut short")));
  std::remove(log.c_str());
}

TEST(MatchLogProcess, ALogThatCannotBeWrittenMidMatchStopsTheMatchWithAClearError) {
  const std::string log = temp_path("limited.omlog");
  // A 64 KiB file-size limit: the disk is "full" about a second into the match.
  ChildProcess server({"/bin/bash", "-c",
                       std::string("ulimit -f 64; exec ") + OMNITEAM_SERVER +
                           " --match --agents inproc --robots-per-team 3 --half-s 60 --log " + log},
                      "limited_server");
  ASSERT_EQ(server.wait(120.0), 1) << server.output();
  const std::string errors = server.errors();
  EXPECT_THAT(errors, HasSubstr(log));
  EXPECT_THAT(errors, HasSubstr("write failed at offset"));
  EXPECT_THAT(errors, HasSubstr("File too large"));
  EXPECT_THAT(errors, HasSubstr("the match was stopped at t ="));
  EXPECT_THAT(server.output(), ::testing::Not(HasSubstr("summary:")));
  EXPECT_LE(size_of(log), 64u * 1024u);
  // What was written reads.
  Result<replay::Recording> recording = replay::read_recording(log, {}, replay::KeepFrames::yes);
  ASSERT_TRUE(recording.ok()) << recording.error().message;
  EXPECT_GT(recording.value().frames.size(), 10u);
  std::remove(log.c_str());
}

TEST(MatchLogProcess, AProcessAgentMatchIsRecordedReSimulatedAndReadByOmniteamReplay) {
  const std::string log = temp_path("process.omlog");
  const std::string html = temp_path("process.html");
  ChildProcess match({OMNITEAM, "match", "--robots-per-team", "2", "--duration-s", "10", "--fault",
                      "yellow:1:motor3:open@4s", "--log", log, "--html", "--quiet"},
                     "process_match");
  ASSERT_EQ(match.wait(120.0), 0) << match.errors();
  EXPECT_THAT(match.output(), HasSubstr("Match log: " + log));
  EXPECT_THAT(match.output(), HasSubstr("Match viewer: " + html));
  EXPECT_GT(size_of(html), 10'000u);

  ChildProcess verify({OMNITEAM, "replay", log, "--verify"}, "process_verify");
  EXPECT_EQ(verify.wait(120.0), 0) << verify.output() << verify.errors();
  EXPECT_THAT(verify.output(), HasSubstr("verify: OK"));

  ChildProcess summary({OMNITEAM, "replay", log, "--summary-json", "-"}, "process_summary");
  ASSERT_EQ(summary.wait(60.0), 0) << summary.errors();
  const nlohmann::json j = nlohmann::json::parse(summary.output(), nullptr, false);
  ASSERT_TRUE(j.is_object()) << summary.output();
  for (const char* key : {"schema", "score", "sim_time_s", "frames", "events", "state_hash"}) EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["schema"], 1);
  EXPECT_TRUE(j["state_hash"].is_string()) << "hex, as in the match summary";
  EXPECT_NEAR(j["sim_time_s"].get<double>(), 10.0, 0.05);
  EXPECT_EQ(j["robots"].size(), 4u);

  ChildProcess at({OMNITEAM, "replay", log, "--at", "5s", "--csv"}, "process_at");
  ASSERT_EQ(at.wait(60.0), 0) << at.errors();
  std::istringstream lines(at.output());
  std::string line;
  int rows = 0;
  while (std::getline(lines, line)) ++rows;
  EXPECT_EQ(rows, 1 + 4 + 1);  // header, robots, ball
  EXPECT_THAT(at.output(), HasSubstr("yellow 1"));

  ChildProcess series({OMNITEAM, "replay", log, "--robot", "yellow:1", "--from", "3.9s", "--to", "4.3s"}, "process_series");
  ASSERT_EQ(series.wait(60.0), 0) << series.errors();
  EXPECT_THAT(series.output(), HasSubstr("FAIL"));  // the agent reports motor 3 failed
  EXPECT_THAT(series.output(), HasSubstr("cmd (R)"));

  // Issue #12: the series has position, velocity and the command, as the log holds them.
  ChildProcess csv({OMNITEAM, "replay", log, "--robot", "yellow:1", "--from", "4s", "--to", "4.05s", "--csv"}, "process_series_csv");
  ASSERT_EQ(csv.wait(60.0), 0) << csv.errors();
  std::istringstream csv_lines(csv.output());
  std::string head, row;
  ASSERT_TRUE(std::getline(csv_lines, head) && std::getline(csv_lines, row)) << csv.output();
  std::vector<std::string> names, values;
  for (std::istringstream in(head); std::getline(in, line, ',');) names.push_back(line);
  for (std::istringstream in(row); std::getline(in, line, ',');) values.push_back(line);
  ASSERT_EQ(names.size(), values.size());
  auto column = [&](const std::string& name) {
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (names[k] == name) return std::stod(values[k]);
    }
    ADD_FAILURE() << "no column " << name << " in " << head;
    return 0.0;
  };
  Result<replay::Recording> kept = replay::read_recording(log, {}, replay::KeepFrames::yes);
  ASSERT_TRUE(kept.ok());
  const replay::WorldFrame* at4 = nullptr;
  for (const replay::WorldFrame& f : kept.value().frames) {
    if (at4 == nullptr && f.time_s >= 4.0 - 1e-9) at4 = &f;
  }
  ASSERT_NE(at4, nullptr);
  const replay::RobotFrame& yellow1 = at4->robots[3];  // blue 0, blue 1, yellow 0, yellow 1
  EXPECT_NEAR(column("time_s"), at4->time_s, 1e-3);
  EXPECT_NEAR(column("x_m"), yellow1.x_m, 1e-3);
  EXPECT_NEAR(column("vx_mps"), yellow1.vx_mps, 1e-3);
  EXPECT_NEAR(column("cmd_vy_mps"), yellow1.cmd_vy_mps, 1e-3);
  EXPECT_NEAR(column("cmd_omega_radps"), yellow1.cmd_omega_radps, 1e-3);

  // An SSL log holds what vision saw: the series shows the position, and no health,
  // commands or wheels it does not have.
  const std::string ssl = temp_path("exported.log");
  ChildProcess exported({OMNITEAM, "replay", log, "--export-ssl", ssl}, "process_export_ssl");
  ASSERT_EQ(exported.wait(60.0), 0) << exported.errors();
  ChildProcess ssl_series({OMNITEAM, "replay", ssl, "--robot", "yellow:1", "--from", "4s", "--to", "4.1s", "--csv"},
                          "process_ssl_series");
  ASSERT_EQ(ssl_series.wait(60.0), 0) << ssl_series.errors();
  EXPECT_EQ(ssl_series.output().substr(0, ssl_series.output().find('\n')), "time_s,present,x_m,y_m,orientation_rad");
  std::remove(ssl.c_str());

  // Not a log: a clear error naming the offset, exit 2.
  ChildProcess bad({OMNITEAM, "replay", html}, "process_bad");
  EXPECT_EQ(bad.wait(30.0), 2);
  EXPECT_THAT(bad.errors(), HasSubstr("offset 0"));
  std::remove(log.c_str());
  std::remove(html.c_str());
}

TEST(MatchLogProcess, ARealtimeMatchReSimulatesFromItsRecordedOutputs) {
  // In realtime the server never waits: which answer drove which tick depends on the
  // machine. The log records exactly that, so the re-simulation still matches.
  const std::string log = temp_path("realtime.omlog");
  ChildProcess match({OMNITEAM, "match", "--clock", "realtime", "--robots-per-team", "2", "--duration-s", "4", "--log", log,
                      "--quiet"},
                     "realtime_match");
  ASSERT_EQ(match.wait(60.0), 0) << match.errors();
  Result<replay::VerifyReport> verify = replay::verify_log(log);
  ASSERT_TRUE(verify.ok()) << verify.error().message;
  EXPECT_TRUE(verify.value().matches) << verify.value().divergence;
  EXPECT_GT(verify.value().frames_checked, 200u);
  std::remove(log.c_str());
}

// ---- The viewer in a real browser -------------------------------------------------------

struct Browser {
  int exit_code = -1;
  std::string out;
  std::string err;
};

Browser chromium(const std::vector<std::string>& extra, const std::string& url, const std::string& name) {
  const std::string profile = temp_path("chromium_profile_" + name);
  std::filesystem::remove_all(profile);
  std::vector<std::string> args = test::chromium_arguments(profile, "1500,1000");
  args.insert(args.end(), {"--virtual-time-budget=3000", "--enable-logging=stderr", "--v=0"});
  args.insert(args.end(), extra.begin(), extra.end());
  args.push_back(url);
  ChildProcess browser(args, "chromium_" + name, {test::chromium_temp_environment(profile)});
  Browser result;
  result.exit_code = browser.wait(90.0);
  result.out = browser.output();
  result.err = browser.errors();
  std::filesystem::remove_all(profile);
  return result;
}

nlohmann::json probe_of(const std::string& dom) {
  const auto start = dom.find("<pre id=\"probe\">");
  if (start == std::string::npos) return {};
  const auto body = start + std::string("<pre id=\"probe\">").size();
  std::string text = dom.substr(body, dom.find("</pre>", body) - body);
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"&quot;", "\""}, {"&lt;", "<"}, {"&gt;", ">"}, {"&amp;", "&"}}) {
    for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at)) text.replace(at, from.size(), to);
  }
  return nlohmann::json::parse(text, nullptr, false);
}

bool near_colour(const testing::Image::Pixel& p, int r, int g, int b, int tolerance = 40) {
  return std::abs(p.r - r) <= tolerance && std::abs(p.g - g) <= tolerance && std::abs(p.b - b) <= tolerance;
}

TEST(Viewer, HeadlessChromiumDrawsRobotsAndBallWhereTheLogSaysAndTheSliderMovesThem) {
  ASSERT_EQ(::access("/usr/bin/chromium", X_OK), 0) << "chromium is missing: ./setup.sh installs it";
  const std::string log = temp_path("viewer.omlog");
  const std::string html = temp_path("viewer.html");
  ChildProcess server({OMNITEAM_SERVER, "--match", "--agents", "inproc", "--robots-per-team", "3", "--half-s", "10",
                       "--log", log},
                      "viewer_server");
  ASSERT_EQ(server.wait(120.0), 0) << server.errors();
  ASSERT_TRUE(replay::write_html_viewer(log, html).ok());
  Result<replay::Recording> recording = replay::read_recording(log, {}, replay::KeepFrames::yes);
  ASSERT_TRUE(recording.ok());
  const replay::Recording& rec = recording.value();
  const double length = rec.header.field().length_m(), width = rec.header.field().width_m();
  const double boundary = rec.header.field().boundary_m();
  // The page's own mapping, computed here independently: field frame F to canvas pixels.
  const auto to_px = [&](double x, double y) {
    return std::pair<double, double>{replay::kViewerMarginPx + (x + length / 2 + boundary) * replay::kViewerPixelsPerMetre,
                                     replay::kViewerMarginPx + (width / 2 + boundary - y) * replay::kViewerPixelsPerMetre};
  };
  std::vector<std::pair<double, double>> ball_px;
  for (const double t : {3.0, 15.0}) {
    const std::string url = "file://" + html + "#t=" + std::to_string(t) + "&robot=blue:1";
    const std::string name = std::to_string(static_cast<int>(t));
    // The page's account of itself: no errors, the frame it shows.
    const Browser dom = chromium({"--dump-dom"}, url, "dom" + name);
    ASSERT_EQ(dom.exit_code, 0) << dom.err;
    const nlohmann::json probe = probe_of(dom.out);
    ASSERT_TRUE(probe.is_object()) << dom.out.substr(0, 2000);
    EXPECT_TRUE(probe["errors"].empty()) << probe["errors"].dump();
    EXPECT_THAT(dom.err, ::testing::Not(HasSubstr("Uncaught")));
    const double shown = probe["t"].get<double>();
    EXPECT_NEAR(shown, t, 0.05);  // the slider went to the moment in the URL
    // The frame of the log at that moment (the page keeps frames 1/30 s apart).
    const replay::WorldFrame* frame = nullptr;
    for (const replay::WorldFrame& f : rec.frames) {
      if (std::abs(f.time_s - shown) < 0.0015) frame = &f;
    }
    ASSERT_NE(frame, nullptr) << shown;
    // The pixels.
    const std::string png = temp_path("viewer_" + name + ".png");
    const Browser shot = chromium({"--screenshot=" + png}, url, "shot" + name);
    ASSERT_EQ(shot.exit_code, 0) << shot.err;
    testing::Image image;
    ASSERT_EQ(testing::read_png(png, &image), "");
    ASSERT_GE(image.width, 1000);
    int robots_checked = 0;
    for (int r = 0; r < rec.header.robots_size(); ++r) {
      const replay::RobotFrame& robot = frame->robots[static_cast<std::size_t>(r)];
      if (!robot.present) continue;
      const auto [x, y] = to_px(robot.x_m, robot.y_m);
      // Half-way to the rim, opposite the heading line: the team's colour.
      const double back = robot.orientation_rad + 3.141592653589793;
      const int px = static_cast<int>(std::lround(x + 4.0 * std::cos(back)));
      const int py = static_cast<int>(std::lround(y - 4.0 * std::sin(back)));
      const testing::Image::Pixel p = image.at(px, py);
      const bool blue = rec.header.robots(r).team() == "blue";
      // Another robot may stand on top; a robot's centre is its own team colour or the other's.
      EXPECT_TRUE(blue ? near_colour(p, 0x1f, 0x5f, 0xff) || near_colour(p, 0xff, 0xd4, 0x00)
                       : near_colour(p, 0xff, 0xd4, 0x00) || near_colour(p, 0x1f, 0x5f, 0xff))
          << rec.header.robots(r).team() << " " << rec.header.robots(r).number() << " at (" << px << ", " << py
          << "): " << p.r << "," << p.g << "," << p.b;
      ++robots_checked;
      // The probe agrees with the log.
      EXPECT_NEAR(probe["robots"][static_cast<std::size_t>(r)]["x_px"].get<double>(), x, 0.6);
      EXPECT_NEAR(probe["robots"][static_cast<std::size_t>(r)]["y_px"].get<double>(), y, 0.6);
    }
    EXPECT_EQ(robots_checked, 6);
    const auto [bx, by] = to_px(frame->ball.x_m, frame->ball.y_m);
    const testing::Image::Pixel ball = image.at(static_cast<int>(std::lround(bx)), static_cast<int>(std::lround(by)));
    EXPECT_TRUE(near_colour(ball, 0xff, 0x8c, 0x00, 50)) << "ball at (" << bx << ", " << by << "): " << ball.r << "," << ball.g << "," << ball.b;
    // Far from every robot and the ball, the field is green.
    const testing::Image::Pixel grass = image.at(static_cast<int>(to_px(0, -2.2).first + 37), static_cast<int>(to_px(0, -2.2).second));
    EXPECT_TRUE(near_colour(grass, 0x0b, 0x6b, 0x2a, 30)) << grass.r << "," << grass.g << "," << grass.b;
    // The selected robot's plots are drawn: the health strip in health colours, the wheel
    // speeds with lines on the dark background.
    EXPECT_EQ(probe["selected"], "blue:1");
    const auto& strip = probe["plots"]["plot_health"];
    const testing::Image::Pixel health = image.at(static_cast<int>(strip["left"].get<double>() + 5),
                                                  static_cast<int>(strip["top"].get<double>() + strip["height"].get<double>() / 2));
    EXPECT_TRUE(near_colour(health, 0x2e, 0xcc, 0x40, 30) || near_colour(health, 0xff, 0x85, 0x1b, 30) ||
                near_colour(health, 0xff, 0x41, 0x36, 30))
        << health.r << "," << health.g << "," << health.b;
    // The wheel speeds, motor voltages and currents: lines on the dark background.
    for (const char* id : {"plot_wheels", "plot_volts", "plot_amps"}) {
      const auto& plot = probe["plots"][id];
      int lit = 0;
      for (int x = 0; x < static_cast<int>(plot["width"].get<double>()); x += 2) {
        for (int y = 0; y < static_cast<int>(plot["height"].get<double>()); y += 2) {
          const testing::Image::Pixel p = image.at(static_cast<int>(plot["left"].get<double>()) + x,
                                                   static_cast<int>(plot["top"].get<double>()) + y);
          lit += p.r + p.g + p.b > 200;
        }
      }
      EXPECT_GT(lit, 60) << id << ": lines, not an empty plot";
    }
    ball_px.push_back({bx, by});
    std::remove(png.c_str());
  }
  // The slider moved the world: the ball is somewhere else 12 s later.
  ASSERT_EQ(ball_px.size(), 2u);
  EXPECT_GT(std::hypot(ball_px[0].first - ball_px[1].first, ball_px[0].second - ball_px[1].second), 5.0);
  std::remove(log.c_str());
  std::remove(html.c_str());
}

// Issue #12: each robot drawn with its own wheels, and the floor patches of the
// configuration drawn on the carpet.
TEST(Viewer, EachRobotIsDrawnWithItsOwnWheelsAndTheFloorPatchesAreDrawn) {
  ASSERT_EQ(::access("/usr/bin/chromium", X_OK), 0) << "chromium is missing: ./setup.sh installs it";
  const std::string config = temp_path("viewer_mixed.txtpb");
  {
    std::ofstream file(config);
    // The patch in a corner behind blue's goal line, where nobody goes in 4 s of play.
    file << "robots_per_team: 3\n"
            "blue { robots { wheel_angles_deg: [30, 150, 270] } robots { wheel_angles_deg: [18, 90, 162, 234, 306] } }\n"
            "physics { floor_patches { min_x_m: -4.7 max_x_m: -4.55 min_y_m: 2.4 max_y_m: 3.2 friction_scale: 0.3 } }\n";
  }
  const std::string log = temp_path("viewer_mixed.omlog");
  const std::string html = temp_path("viewer_mixed.html");
  ChildProcess server({OMNITEAM_SERVER, "--match", "--agents", "inproc", "--config", config, "--half-s", "2", "--log", log},
                      "viewer_mixed_server");
  ASSERT_EQ(server.wait(120.0), 0) << server.errors();
  ASSERT_TRUE(replay::write_html_viewer(log, html).ok());
  Result<replay::Recording> recording = replay::read_recording(log);
  ASSERT_TRUE(recording.ok());
  const proto::log::LogHeader& header = recording.value().header;
  const std::string url = "file://" + html + "#t=1&robot=blue:1";
  const Browser dom = chromium({"--dump-dom"}, url, "dom_mixed");
  ASSERT_EQ(dom.exit_code, 0) << dom.err;
  const nlohmann::json probe = probe_of(dom.out);
  ASSERT_TRUE(probe.is_object());
  EXPECT_TRUE(probe["errors"].empty()) << probe["errors"].dump();
  EXPECT_EQ(probe["patches"], 1);
  ASSERT_EQ(probe["robots"].size(), static_cast<std::size_t>(header.robots_size()));
  for (int r = 0; r < header.robots_size(); ++r) {
    const auto& drawn = probe["robots"][static_cast<std::size_t>(r)];
    if (!drawn["present"].get<bool>()) continue;
    EXPECT_EQ(drawn["wheels"].get<int>(), header.robots(r).description().axis_angles_rad_size())
        << drawn["name"] << ": as many wheels drawn as the log's robot has";
  }
  EXPECT_EQ(probe["robots"][0]["wheels"], 3);
  EXPECT_EQ(probe["robots"][1]["wheels"], 5);
  EXPECT_EQ(probe["robots"][2]["wheels"], 4);
  EXPECT_EQ(probe["selected"], "blue:1");
  EXPECT_EQ(probe["legend"], 5) << "the wheel plot's legend names the selected robot's five wheels";
  // The event list follows the playhead: the latest event at or before it is marked.
  ASSERT_TRUE(probe["event_now_s"].is_number()) << probe.dump();
  EXPECT_LE(probe["event_now_s"].get<double>(), probe["t"].get<double>() + 1e-9);
  if (probe["event_next_s"].is_number()) {
    EXPECT_GT(probe["event_next_s"].get<double>(), probe["t"].get<double>());
  }
  // The page fits the window it is opened in (issue #12: 1280 × 720 cut Division B off).
  for (const auto& [window, division] : {std::pair<std::string, std::string>{"1280,720", "b"}, {"1400,900", "a"}}) {
    std::string page = html;
    if (division == "a") {
      const std::string log_a = temp_path("viewer_division_a.omlog");
      page = temp_path("viewer_division_a.html");
      ChildProcess server_a({OMNITEAM_SERVER, "--match", "--agents", "inproc", "--division", "a", "--robots-per-team", "2",
                             "--half-s", "1", "--log", log_a},
                            "viewer_division_a_server");
      ASSERT_EQ(server_a.wait(120.0), 0) << server_a.errors();
      ASSERT_TRUE(replay::write_html_viewer(log_a, page).ok());
      std::remove(log_a.c_str());
    }
    const Browser fitted = chromium({"--dump-dom", "--window-size=" + window}, "file://" + page + "#t=1", "dom_fit_" + division);
    ASSERT_EQ(fitted.exit_code, 0) << fitted.err;
    const nlohmann::json fit = probe_of(fitted.out);
    ASSERT_TRUE(fit.is_object());
    const int width = fit["window"]["width"].get<int>(), height = fit["window"]["height"].get<int>();
    EXPECT_EQ(std::to_string(width), window.substr(0, window.find(','))) << "the window the page was opened in";
    EXPECT_LE(height, std::stoi(window.substr(window.find(',') + 1))) << "its inner height, within the window";
    EXPECT_LT(fit["pixels_per_metre"].get<double>(), replay::kViewerPixelsPerMetre) << "scaled down to fit";
    EXPECT_LE(fit["canvas"]["width"].get<int>() + 420, width) << "the field and the side panel fit across";
    EXPECT_LE(fit["canvas"]["height"].get<int>() + 40, height) << "the field and the controls fit down";
    if (division == "a") std::remove(page.c_str());
  }
  // The patch's pixels: the carpet's green under the patch's pale blue.
  const std::string png = temp_path("viewer_mixed.png");
  const Browser shot = chromium({"--screenshot=" + png}, url, "shot_mixed");
  ASSERT_EQ(shot.exit_code, 0) << shot.err;
  testing::Image image;
  ASSERT_EQ(testing::read_png(png, &image), "");
  const double length = header.field().length_m(), width = header.field().width_m(), boundary = header.field().boundary_m();
  const int x = static_cast<int>(std::lround(replay::kViewerMarginPx + (-4.625 + length / 2 + boundary) * replay::kViewerPixelsPerMetre));
  const int y = static_cast<int>(std::lround(replay::kViewerMarginPx + (width / 2 + boundary - 2.8) * replay::kViewerPixelsPerMetre));
  const testing::Image::Pixel p = image.at(x, y);
  // 0.35 of (140, 200, 255) over the carpet's (0x0b, 0x6b, 0x2a).
  EXPECT_TRUE(near_colour(p, 56, 140, 117, 20)) << p.r << "," << p.g << "," << p.b;
  std::remove(png.c_str());
  std::remove(log.c_str());
  std::remove(html.c_str());
  std::remove(config.c_str());
}

TEST(MatchLogProcess, AVerifyLoadsAPlugInOnlyWhenTheUserNamesIt) {
  // A log is data (issue #10, defect 5): the plug-in path in its header is shown, never
  // loaded. The match is played with a copy of the example plug-in, which is then removed
  // and replaced by a file that is no library: had verify opened the log's path, it would
  // report dlopen's error instead of asking for --plugin.
  const std::string plugin = temp_path("libplayed_strategy.so");
  std::filesystem::copy_file(EXAMPLE_STRATEGY, plugin, std::filesystem::copy_options::overwrite_existing);
  const std::string log = temp_path("plugin.omlog");
  ChildProcess match({OMNITEAM, "match", "--agents", "inproc", "--robots-per-team", "2", "--duration-s", "4", "--blue",
                      plugin, "--log", log, "--quiet"},
                     "plugin_match");
  ASSERT_EQ(match.wait(120.0), 0) << match.errors();
  { std::ofstream(plugin, std::ios::trunc) << "not a library: must never be opened\n"; }

  ChildProcess refused({OMNITEAM, "replay", log, "--verify"}, "plugin_verify_refused");
  EXPECT_EQ(refused.wait(60.0), 2) << refused.output();
  EXPECT_THAT(refused.errors(), HasSubstr("the blue team played the plug-in strategy '" + plugin + "'"));
  EXPECT_THAT(refused.errors(), HasSubstr("--plugin blue=PATH"));
  EXPECT_THAT(refused.errors(), ::testing::Not(HasSubstr("not a library")));

  ChildProcess wrong_team({OMNITEAM, "replay", log, "--verify", "--plugin", std::string("blue=") + EXAMPLE_STRATEGY,
                           "--plugin", std::string("yellow=") + EXAMPLE_STRATEGY},
                          "plugin_verify_wrong_team");
  EXPECT_EQ(wrong_team.wait(60.0), 2);
  EXPECT_THAT(wrong_team.errors(), HasSubstr("played the built-in strategy 'formation'"));

  ChildProcess named({OMNITEAM, "replay", log, "--verify", "--plugin", std::string("blue=") + EXAMPLE_STRATEGY},
                     "plugin_verify_named");
  EXPECT_EQ(named.wait(120.0), 0) << named.output() << named.errors();
  EXPECT_THAT(named.output(), HasSubstr("verify: OK"));
  std::remove(log.c_str());
  std::remove(plugin.c_str());
}

TEST(MatchLogProcess, AVerifyOfALogCutExactlyAtARecordBoundaryIsIncompleteToo) {
  // Cut where a record ends, the log reads cleanly up to there, but its end (the index)
  // is missing: the match is not proven, so verify must not say OK.
  const std::string log = temp_path("boundary_verify.omlog");
  ChildProcess match({OMNITEAM, "match", "--agents", "inproc", "--robots-per-team", "2", "--duration-s", "6", "--log",
                      log, "--quiet"},
                     "boundary_verify_match");
  ASSERT_EQ(match.wait(120.0), 0) << match.errors();
  std::uint64_t boundary = 0;
  {
    Result<replay::LogReader> reader = replay::LogReader::open(log);
    ASSERT_TRUE(reader.ok()) << reader.error().message;
    replay::LogRecord record;
    for (int k = 0; k < 100 && reader.value().next(&record); ++k) boundary = record.offset;
  }
  ASSERT_GT(boundary, 0u);
  std::filesystem::resize_file(log, boundary);
  ChildProcess verify({OMNITEAM, "replay", log, "--verify"}, "boundary_verify");
  EXPECT_EQ(verify.wait(120.0), 4) << verify.output() << verify.errors();
  EXPECT_THAT(verify.output(), HasSubstr("verify: INCOMPLETE"));
  EXPECT_THAT(verify.output(), HasSubstr("never closed"));
  std::remove(log.c_str());
}

TEST(MatchLogProcess, AVerifyOfACutLogSaysHowFarItGotAndFails) {
  const std::string log = temp_path("cut_verify.omlog");
  ChildProcess match({OMNITEAM, "match", "--agents", "inproc", "--robots-per-team", "2", "--duration-s", "6", "--log",
                      log, "--quiet"},
                     "cut_verify_match");
  ASSERT_EQ(match.wait(120.0), 0) << match.errors();
  const std::uintmax_t size = size_of(log);
  std::filesystem::resize_file(log, size / 2);
  ChildProcess verify({OMNITEAM, "replay", log, "--verify"}, "cut_verify");
  EXPECT_EQ(verify.wait(120.0), 4) << verify.output() << verify.errors();
  EXPECT_THAT(verify.output(), HasSubstr("verify: INCOMPLETE"));
  EXPECT_THAT(verify.output(), HasSubstr("the log ends early"));
  EXPECT_THAT(verify.output(), ::testing::Not(HasSubstr("verify: OK")));
  std::remove(log.c_str());
}

}  // namespace
}  // namespace omni
