// Latency of an external team (issue #14): from the datagram of a RobotControl command to
// the first changed wheel voltage, and to the first SSL-Vision frame that shows the
// commanded motion, measured by this program as the team's software: it starts a realtime match (omniteam, server, agent processes) with
// blue external, and repeatedly lets blue 0 stand, sends one local-velocity command (1 m/s
// to the left or right in turn, along its goal line; held by re-sending it every 10 ms) and times the first vision frame in which the
// robot has moved more than the threshold from where it stood. grSim's figure in
// ANCHORS.md: 34 ms from command to motion.
//
//   build/release/bin/ssl_latency --trials 20
//
// The wheel voltages are read from the match's log afterwards: each trial's send time is
// put on the sim clock by the vision frames' arrival (sim time of a frame = its t_capture
// − the first frame's; the offset to the wall clock: the smallest arrival − sim time over
// the frames of the trial's standing phase), and the first control tick after it whose
// answer from blue 0 drives a wheel harder, by more than 1 % of full scale (41 of 4096 PWM
// steps), than any wheel was driven in the 0.3 s of standing before it (a standing robot's
// controller dithers by about ±1 %) is the first changed voltage.
//
// Prints p50 / p90 / max over the trials. What the vision figure is made of: a command is taken
// at the next 60 Hz strategy tick (0 … 16.7 ms), the agent's answer drives the wheels a
// control tick later, the health monitor's acceleration limit (3 m/s² for a healthy robot)
// takes 37 ms to move 2 mm, and the next 60 Hz vision frame shows it (0 … 16.7 ms).

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "tools/cli_checks.hpp"

#include "bench/loopback_udp.hpp"

#include "proto/ssl/ssl_referee.pb.h"
#include "proto/ssl/ssl_simulation_robot.pb.h"
#include "proto/ssl/ssl_vision.pb.h"
#include "replay/format/control_codec.hpp"
#include "replay/format/log_reader.hpp"
#include "replay/tools/recording.hpp"
#include "tools/child_process.hpp"

namespace {

using Clock = std::chrono::steady_clock;

std::string sideways(float speed) {
  omni::proto::ssl::RobotControl c;
  omni::proto::ssl::RobotCommand& r = *c.add_robot_commands();
  r.set_id(0);
  auto& v = *r.mutable_move_command()->mutable_local_velocity();
  v.set_forward(0);
  v.set_left(speed);
  v.set_angular(0);
  return c.SerializeAsString();
}

}  // namespace

int main(int argc, char** argv) {
  omni::cli::App app{"ssl_latency: external command → first vision frame showing the motion"};
  int trials = 20;
  double threshold_mm = 2.0;
  std::string omniteam = OMNITEAM;
  app.add_option("--trials", trials)->check(omni::cli::range(1, 200));
  app.add_option("--threshold-mm", threshold_mm, "moved this far from where it stood: the motion is seen")->check(omni::cli::range(0.5, 50.0));
  if (int code = 0; !app.parse(argc, argv, "ssl_latency", &code)) return code;

  const omni::bench::LoopbackOptions receiving{.nonblocking = true, .receive_buffer_bytes = 4 << 20};
  const omni::bench::LoopbackSocket vision_socket = omni::bench::loopback_udp_socket(receiving);
  // Play stopped by the referee (restarts, half time): the trial is not counted.
  const omni::bench::LoopbackSocket referee_socket = omni::bench::loopback_udp_socket(receiving);
  const omni::bench::LoopbackSocket client_socket = omni::bench::loopback_udp_socket(receiving);
  const omni::bench::LoopbackSocket control_port_free = omni::bench::free_loopback_port();  // for the match to bind
  for (const omni::bench::LoopbackSocket* s : {&vision_socket, &referee_socket, &client_socket, &control_port_free}) {
    if (!s->error.empty()) {
      std::fprintf(stderr, "ssl_latency: a loopback UDP socket: %s\n", s->error.c_str());
      return 1;
    }
  }
  const int vision = vision_socket.fd, referee = referee_socket.fd, client = client_socket.fd;
  const std::uint16_t vision_port = vision_socket.port, referee_port = referee_socket.port, control_port = control_port_free.port;
  const double duration_s = 4.0 + trials * 2.4;  // room for trials the referee's stops spoil
  const std::string log_path =
      (std::filesystem::temp_directory_path() / ("ssl_latency_" + std::to_string(::getpid()) + ".omlog")).string();
  omni::tools::ChildProcess match({omniteam, "match", "--robots-per-team", "1", "--blue", "external", "--yellow", "idle", "--clock",
                                   "realtime", "--duration-s", std::to_string(duration_s), "--quiet", "--vision", "unicast",
                                   "--vision-address", "127.0.0.1:" + std::to_string(vision_port), "--blue-control",
                                   "127.0.0.1:" + std::to_string(control_port), "--referee-output", "unicast", "--referee-address",
                                   "127.0.0.1:" + std::to_string(referee_port), "--log", log_path},
                                  "ssl_latency_match");
  if (!match.started()) {
    std::fprintf(stderr, "cannot start %s: %s\n", omniteam.c_str(), match.start_error().c_str());
    return 1;
  }
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  to.sin_port = htons(control_port);
  const auto send = [&](const std::string& bytes) {
    (void)::sendto(client, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  };
  struct Seen {
    double x = 0, y = 0;
    bool valid = false;
  } seen;
  double sim_s = 0;
  std::optional<double> first_capture;
  const auto origin = Clock::now();
  const auto wall_s = [&] { return std::chrono::duration<double>(Clock::now() - origin).count(); };
  double offset_s = std::numeric_limits<double>::infinity();  // wall − sim, smallest seen since reset
  bool stopped = true;          // the referee's latest command stops play
  bool stopped_in_trial = false;
  const auto listen_referee = [&] {
    char buffer[65536];
    for (;;) {
      const ssize_t n = ::recv(referee, buffer, sizeof buffer, 0);
      if (n < 0) break;
      omni::proto::ssl::Referee m;
      if (!m.ParseFromArray(buffer, static_cast<int>(n))) continue;
      stopped = m.command() == omni::proto::ssl::Referee::STOP || m.command() == omni::proto::ssl::Referee::HALT;
      stopped_in_trial = stopped_in_trial || stopped;
    }
  };
  const auto look = [&] {
    listen_referee();
    char buffer[65536];
    bool fresh = false;
    for (;;) {
      const ssize_t n = ::recv(vision, buffer, sizeof buffer, 0);
      if (n < 0) break;
      omni::proto::ssl::SSL_WrapperPacket p;
      if (!p.ParseFromArray(buffer, static_cast<int>(n)) || !p.has_detection()) continue;
      if (!first_capture) first_capture = p.detection().t_capture();
      sim_s = p.detection().t_capture() - *first_capture;
      offset_s = std::min(offset_s, wall_s() - sim_s);
      for (const auto& r : p.detection().robots_blue()) {
        if (r.robot_id() == 0) seen = {r.x(), r.y(), true};
      }
      fresh = true;
    }
    return fresh;
  };
  // Past the kick-off's pause (the referee stops every robot for 0.5 s first).
  const auto give_up = Clock::now() + std::chrono::seconds(30);
  while (sim_s < 1.0 && Clock::now() < give_up) {
    look();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (sim_s < 1.0) {
    std::fprintf(stderr, "no vision from the match\n");
    return 1;
  }
  std::vector<double> latencies_ms;
  struct Sent {
    double sim_s;  // the command's send time on the sim clock
  };
  std::vector<Sent> sends;
  int skipped = 0;
  for (int t = 0; t < trials + skipped && skipped < trials; ++t) {
    // Stand; trials alternate forward and backward, so the robot stays near its spot.
    const auto stand_until = Clock::now() + std::chrono::milliseconds(600);
    offset_s = std::numeric_limits<double>::infinity();
    auto next_stand = Clock::now();
    while (Clock::now() < stand_until) {
      if (Clock::now() >= next_stand) {
        send(sideways(0));
        next_stand += std::chrono::milliseconds(10);
      }
      look();
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    look();
    const Seen rest = seen;
    stopped_in_trial = stopped;
    const auto sent = Clock::now();
    const double sent_sim_s = wall_s() - offset_s;
    std::optional<double> latency;
    auto next_send = sent;
    while (Clock::now() - sent < std::chrono::milliseconds(400)) {
      if (Clock::now() >= next_send) {
        send(sideways(t % 2 == 0 ? 1.0f : -1.0f));
        next_send += std::chrono::milliseconds(10);
      }
      if (look() && std::hypot(seen.x - rest.x, seen.y - rest.y) > threshold_mm) {
        latency = std::chrono::duration<double, std::milli>(Clock::now() - sent).count();
        break;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    if (stopped_in_trial) {
      ++skipped;  // the referee stood every robot during the trial
      continue;
    }
    if (latency) latencies_ms.push_back(*latency);
    if (latency) sends.push_back({sent_sim_s});
    if (std::getenv("SSL_LATENCY_TRACE")) std::fprintf(stderr, "trial %d at %.2f s: %.1f ms\n", t, sim_s, latency ? *latency : -1.0);
  }
  for (int k = 0; k < 10; ++k) send(sideways(0));
  match.wait(duration_s + 30);
  if (latencies_ms.empty()) {
    std::fprintf(stderr, "no motion seen in any trial\n");
    return 1;
  }
  // The first changed wheel voltage after each send, from the log.
  std::vector<double> voltage_ms;
  {
    omni::Result<omni::replay::LogReader> reader = omni::replay::LogReader::open(log_path);
    if (!reader) {
      std::fprintf(stderr, "the match's log: %s\n", reader.error().message.c_str());
      return 1;
    }
    const double period_s = reader.value().header().settings().control_period_s();
    omni::replay::ControlBlockDecoder control(omni::replay::wheel_counts(reader.value().header()));
    omni::replay::LogRecord record;
    std::size_t trial = 0;
    std::vector<std::int32_t> duty;
    std::int32_t rest_max = 0;  // the largest |duty| while standing (its controller dithers ±1 %)
    while (trial < sends.size() && reader.value().next(&record)) {
      if (record.type != omni::replay::RecordType::control) continue;
      omni::proto::log::ControlBlock block;
      if (!block.ParseFromString(record.payload) || !control.load(block)) break;
      while (control.has_tick() && trial < sends.size()) {
        const double t_s = static_cast<double>(control.tick()) * period_s;
        control.advance();
        if (!control.received(0)) continue;
        const auto& d = control.answer(0).duty;
        duty.assign(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(omni::replay::wheel_counts(reader.value().header())[0]));
        std::int32_t largest = 0;
        for (const std::int32_t v : duty) largest = std::max(largest, std::abs(v));
        if (t_s < sends[trial].sim_s) {
          if (sends[trial].sim_s - t_s < 0.3) rest_max = std::max(rest_max, largest);  // standing, before the command
          continue;
        }
        if (largest > rest_max + 41) {
          if (std::getenv("SSL_LATENCY_TRACE")) {
            std::fprintf(stderr, "trial %zu: sent at %.4f s, first changed at %.4f s: largest duty %d (standing: %d)\n", trial,
                         sends[trial].sim_s, t_s, largest, rest_max);
          }
          voltage_ms.push_back((t_s - sends[trial].sim_s) * 1000);
          ++trial;
          rest_max = 0;
        } else if (t_s - sends[trial].sim_s > 0.4) {
          ++trial;  // no change within the trial
          rest_max = 0;
        }
      }
    }
  }
  std::filesystem::remove(log_path);
  std::sort(latencies_ms.begin(), latencies_ms.end());
  std::sort(voltage_ms.begin(), voltage_ms.end());
  const auto at = [&](double q) { return latencies_ms[std::min(latencies_ms.size() - 1, static_cast<std::size_t>(q * static_cast<double>(latencies_ms.size())))]; };
  const auto vat = [&](double q) { return voltage_ms[std::min(voltage_ms.size() - 1, static_cast<std::size_t>(q * static_cast<double>(voltage_ms.size())))]; };
  std::printf("(%d trials during a referee's stop not counted)\n", skipped);
  if (!voltage_ms.empty()) {
    std::printf("command → first changed wheel voltage, %zu of %zu trials: p50 %.1f ms, p90 %.1f ms, max %.1f ms, min %.1f ms\n",
                voltage_ms.size(), sends.size(), vat(0.5), vat(0.9), voltage_ms.back(), voltage_ms.front());
  }
  std::printf("command → first vision frame showing motion (> %.1f mm), %zu of %d trials: p50 %.1f ms, p90 %.1f ms, max %.1f ms, min %.1f ms\n",
              threshold_mm, latencies_ms.size(), trials, at(0.5), at(0.9), latencies_ms.back(), latencies_ms.front());
  std::printf("(vision every 16.7 ms of sim time; a command is taken at the next 60 Hz strategy tick; grSim: 34 ms)\n");
  return 0;
}
