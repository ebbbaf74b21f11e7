#include "tools/replay_command.hpp"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include "replay/tools/html_viewer.hpp"
#include "replay/tools/seek.hpp"
#include "replay/tools/ssl_log.hpp"
#include "replay/tools/summary.hpp"
#include "replay/tools/verify.hpp"

namespace omni::tools {
namespace {

struct ReplayOptions {
  std::string log;
  std::string at;
  std::string robot;
  std::string from = "0";
  std::string to = "1e9";
  bool csv = false;
  bool verify = false;
  std::vector<std::string> plugins;  // --plugin team=PATH
  std::string html;
  std::string summary_json;
  std::string export_ssl;
};

int fail(const std::string& message) {
  std::cerr << "omniteam replay: " << message << "\n";
  return 2;
}

void print_world(const replay::SeekResult& s, bool csv) {
  const replay::WorldFrame& f = s.frame;
  if (csv) {
    std::printf("time_s,body,present,x_m,y_m,orientation_rad,vx_mps,vy_mps,omega_radps,health,slip_residual_mps\n");
    for (std::size_t r = 0; r < f.robots.size(); ++r) {
      const replay::RobotFrame& b = f.robots[r];
      std::printf("%.3f,%s,%d,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%s,%.3f\n", f.time_s, replay::robot_name(s.header, r).c_str(),
                  b.present ? 1 : 0, b.x_m, b.y_m, b.orientation_rad, b.vx_mps, b.vy_mps, b.omega_radps,
                  replay::health_name(b.health), b.slip_residual_mps);
    }
    std::printf("%.3f,ball,1,%.3f,%.3f,,%.3f,%.3f,,,\n", f.time_s, f.ball.x_m, f.ball.y_m, f.ball.vx_mps, f.ball.vy_mps);
    return;
  }
  std::printf("t = %.3f s (tick %llu): blue %d : %d yellow, %s\n", f.time_s, static_cast<unsigned long long>(f.tick),
              f.blue_goals, f.yellow_goals, replay::game_state_name(f.game_state));
  std::printf("(%s; %llu frame(s) decoded%s%s)\n", s.used_index ? "reached through the index" : "read from the start",
              static_cast<unsigned long long>(s.frames_decoded), s.note.empty() ? "" : "; ", s.note.c_str());
  std::printf("  %-10s %8s %8s %8s %7s %7s %7s  %-20s %s\n", "robot", "x [m]", "y [m]", "ψ [rad]", "vx", "vy", "ω", "health",
              "slip [m/s]");
  for (std::size_t r = 0; r < f.robots.size(); ++r) {
    const replay::RobotFrame& b = f.robots[r];
    if (!b.present) {
      std::printf("  %-10s off the field\n", replay::robot_name(s.header, r).c_str());
      continue;
    }
    std::printf("  %-10s %8.3f %8.3f %8.3f %7.3f %7.3f %7.3f  %-20s %.3f\n", replay::robot_name(s.header, r).c_str(), b.x_m,
                b.y_m, b.orientation_rad, b.vx_mps, b.vy_mps, b.omega_radps, replay::health_name(b.health), b.slip_residual_mps);
  }
  std::printf("  %-10s %8.3f %8.3f %8s %7.3f %7.3f\n", "ball", f.ball.x_m, f.ball.y_m, "", f.ball.vx_mps, f.ball.vy_mps);
}

// One robot over time. An omniteam log holds the whole state: position, velocity (field
// frame F), the command sent (robot frame R), health, slip and every wheel; an imported
// SSL log holds what vision saw, the position only, and only that is shown.
void print_series(const replay::RobotSeries& s, bool csv) {
  const bool ssl = s.header.source() != "omniteam";
  const int wheels = ssl || s.samples.empty() ? 0 : s.samples.front().robot.wheel_count;
  if (csv) {
    std::printf("time_s,present,x_m,y_m,orientation_rad");
    if (!ssl) {
      std::printf(",vx_mps,vy_mps,omega_radps,cmd_vx_mps,cmd_vy_mps,cmd_omega_radps,health,slip_residual_mps,watchdog");
    }
    for (int w = 1; w <= wheels; ++w) std::printf(",wheel%d_radps,wheel%d_v,wheel%d_a,wheel%d_health", w, w, w, w);
    std::printf("\n");
    for (const replay::RobotSample& sample : s.samples) {
      const replay::RobotFrame& r = sample.robot;
      std::printf("%.3f,%d,%.3f,%.3f,%.3f", sample.time_s, r.present ? 1 : 0, r.x_m, r.y_m, r.orientation_rad);
      if (!ssl) {
        std::printf(",%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%s,%.3f,%d", r.vx_mps, r.vy_mps, r.omega_radps, r.cmd_vx_mps,
                    r.cmd_vy_mps, r.cmd_omega_radps, replay::health_name(r.health), r.slip_residual_mps,
                    r.watchdog_braking ? 1 : 0);
      }
      for (int w = 0; w < wheels; ++w) {
        const auto k = static_cast<std::size_t>(w);
        std::printf(",%.2f,%.3f,%.3f,%d", r.wheel_speed_radps[k], r.voltage_v[k], r.current_a[k], r.wheel_health[k]);
      }
      std::printf("\n");
    }
    return;
  }
  std::printf("%s, %zu frames%s%s\n", replay::robot_name(s.header, s.robot).c_str(), s.samples.size(),
              s.note.empty() ? "" : "; ", s.note.c_str());
  std::printf("  %8s  %7s %7s %7s", "t [s]", "x [m]", "y [m]", "θ [rad]");
  if (!ssl) {
    std::printf("  | v (F): x,y [m/s] ω [rad/s]  | cmd (R): x,y [m/s] ω [rad/s]  | %-20s %10s", "health", "slip [m/s]");
  }
  for (int w = 1; w <= wheels; ++w) std::printf("  | wheel %d: rad/s      V      A", w);
  std::printf("\n");
  static const char* wheel_health[] = {"", " slip", " FAIL", " ENC"};
  for (const replay::RobotSample& sample : s.samples) {
    const replay::RobotFrame& r = sample.robot;
    std::printf("  %8.3f  %7.3f %7.3f %7.3f", sample.time_s, r.x_m, r.y_m, r.orientation_rad);
    if (!ssl) {
      std::printf("  | %7.3f %7.3f %8.3f  | %7.3f %7.3f %8.3f  | %-20s %10.3f", r.vx_mps, r.vy_mps, r.omega_radps,
                  r.cmd_vx_mps, r.cmd_vy_mps, r.cmd_omega_radps, replay::health_name(r.health), r.slip_residual_mps);
    }
    for (int w = 0; w < wheels; ++w) {
      const auto k = static_cast<std::size_t>(w);
      const int h = r.wheel_health[k];
      std::printf("  | %14.2f %6.2f %6.2f%s", r.wheel_speed_radps[k], r.voltage_v[k], r.current_a[k],
                  h >= 0 && h <= 3 ? wheel_health[h] : " ?");
    }
    std::printf("\n");
  }
}

int run_replay(const ReplayOptions& o) {
  if (!o.at.empty()) {
    Result<double> t = replay::parse_time(o.at);
    if (!t) return fail("--at: " + t.error().message);
    Result<replay::SeekResult> seek = replay::frame_at(o.log, t.value());
    if (!seek) return fail(seek.error().message);
    print_world(seek.value(), o.csv);
    return 0;
  }
  if (!o.robot.empty()) {
    Result<double> from = replay::parse_time(o.from);
    if (!from) return fail("--from: " + from.error().message);
    Result<double> to = replay::parse_time(o.to);
    if (!to) return fail("--to: " + to.error().message);
    Result<replay::RobotSeries> series = replay::robot_series(o.log, o.robot, from.value(), to.value());
    if (!series) return fail(series.error().message);
    print_series(series.value(), o.csv);
    return 0;
  }
  if (o.verify) {
    replay::VerifyPlugins plugins;
    for (const std::string& choice : o.plugins) {
      const auto equals = choice.find('=');
      const std::string team = choice.substr(0, equals);
      if (equals == std::string::npos || equals + 1 == choice.size() || (team != "blue" && team != "yellow")) {
        return fail("--plugin '" + choice + "': expected blue=PATH or yellow=PATH");
      }
      (team == "blue" ? plugins.blue : plugins.yellow) = choice.substr(equals + 1);
    }
    Result<replay::VerifyReport> report = replay::verify_log(o.log, plugins);
    if (!report) return fail(report.error().message);
    const replay::VerifyReport& r = report.value();
    if (!r.note.empty()) std::printf("note: %s\n", r.note.c_str());
    if (r.matches && !r.note.empty()) {
      // A damaged or cut log proves only what it still holds: say how far, and fail.
      std::printf("verify: INCOMPLETE — the %llu frames the log holds re-simulate with identical state hashes "
                  "(%.2f s of play), then the log is damaged or cut\n",
                  static_cast<unsigned long long>(r.frames_checked), r.sim_time_s);
      return 4;
    }
    if (r.matches) {
      std::printf("verify: OK — %llu of %llu recorded frames re-simulated with identical state hashes (%.2f s of play)\n",
                  static_cast<unsigned long long>(r.frames_checked), static_cast<unsigned long long>(r.frames_in_log),
                  r.sim_time_s);
      return 0;
    }
    std::printf("verify: DIVERGED after %llu matching frames — %s\n", static_cast<unsigned long long>(r.frames_checked),
                r.divergence.c_str());
    return 3;
  }
  // One streaming pass feeds every output asked for; nothing holds the frames.
  std::optional<replay::ViewerBuilder> viewer;
  if (!o.html.empty()) viewer.emplace();
  std::optional<replay::SslLogWriter> ssl;
  if (!o.export_ssl.empty()) {
    Result<replay::SslLogWriter> created = replay::SslLogWriter::create(o.export_ssl);
    if (!created) return fail(created.error().message);
    ssl.emplace(std::move(created).value());
  }
  Result<replay::Recording> recording =
      replay::read_recording(o.log, [&](const proto::log::LogHeader& header, const replay::WorldFrame& frame) {
        if (viewer) viewer->add(header, frame);
        if (ssl) ssl->add(header, frame);
      });
  if (!recording) return fail(recording.error().message);
  const replay::Recording& rec = recording.value();
  if (!rec.stop.clean) {
    std::cerr << "omniteam replay: warning: '" << o.log << "' read up to offset " << rec.stop.offset << ": " << rec.stop.reason
              << "\n";
  }
  bool wrote = false;
  if (viewer) {
    if (Status s = viewer->write(rec, o.html); !s) return fail(s.error().message);
    std::printf("Match viewer: %s%s\n", o.html.c_str(), viewer->truncated() ? " (the first part of the match: the rest is beyond its size)" : "");
    wrote = true;
  }
  if (ssl) {
    const std::uint64_t frames = ssl->frames();
    if (Status s = ssl->finish(rec.end.has_value()); !s) return fail(s.error().message);
    std::printf("SSL log: %s (%llu vision frames)\n", o.export_ssl.c_str(), static_cast<unsigned long long>(frames));
    wrote = true;
  }
  if (!o.summary_json.empty()) {
    const std::string text = replay::summary_json(rec).dump(2) + "\n";
    if (o.summary_json == "-") {
      std::fwrite(text.data(), 1, text.size(), stdout);
    } else {
      std::ofstream out(o.summary_json, std::ios::trunc);
      out << text;
      if (!out) return fail("'" + o.summary_json + "': cannot write");
    }
    wrote = true;
  }
  if (!wrote) std::fputs(replay::summary_text(rec).c_str(), stdout);
  return 0;
}

}  // namespace

void add_replay_command(omni::cli::App& app, int* exit_code) {
  auto o = std::make_shared<ReplayOptions>();
  omni::cli::App* command = app.add_subcommand("replay", "Read a match log (.omlog) or an SSL log file");
  command->add_option("log", o->log, "The log file")->required();
  command->add_option("--at", o->at, "Print the world at this moment (41.5s, 1:05)");
  command->add_option("--robot", o->robot, "Print one robot's wheels, residual and health over --from … --to (blue:3)");
  command->add_option("--from", o->from, "Start of the --robot interval")->capture_default_str();
  command->add_option("--to", o->to, "End of the --robot interval");
  command->add_flag("--csv", o->csv, "CSV instead of a table (--at, --robot)");
  command->add_flag("--verify", o->verify,
                    "Re-simulate from the header and the recorded agent outputs; exit 3 on a divergence, 4 on a damaged log");
  command->add_option("--plugin", o->plugins,
                      "With --verify: the plug-in library a team played, blue=PATH or yellow=PATH (a log's own path is never loaded)");
  command->add_option("--html", o->html, "Write the self-contained match viewer to this file");
  command->add_option("--summary-json", o->summary_json, "Write the summary as JSON to this file ('-': standard output)");
  command->add_option("--export-ssl", o->export_ssl, "Write the match as an SSL log file (vision and referee)");
  command->callback([o, exit_code] { *exit_code = run_replay(*o); });
}

}  // namespace omni::tools
