// Synchronous-mode throughput (issue #14): steps per second of wall time when an SSL
// simulation protocol client steps a whole match (omniteam, its server and one agent
// process per robot, lockstep) as fast as it can, measured by this program as that client.
// Each step asks for one vision period (1/60 s: 17 control ticks of 1 ms) and commands
// every robot of the external blue team; yellow plays omniteam's basic strategy.
//
//   build/release/bin/ssl_sync_bench --robots-per-team 6 --steps 600
//   build/release/bin/ssl_sync_bench --robots-per-team 11 --steps 600
//
// Prints steps/s, sim seconds per wall second, and the p50 / p99 / max round trip.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "tools/cli_checks.hpp"

#include "bench/loopback_udp.hpp"

#include "proto/ssl/ssl_simulation_synchronous.pb.h"
#include "tools/child_process.hpp"

namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

int main(int argc, char** argv) {
  omni::cli::App app{"ssl_sync_bench: synchronous-mode steps per second"};
  int per_team = 6;
  int steps = 600;
  std::string omniteam = OMNITEAM;
  app.add_option("--robots-per-team", per_team)->check(omni::cli::range(1, 11));
  app.add_option("--steps", steps, "steps to time (after 20 of warm-up)")->check(omni::cli::range(10, 100000));
  if (int code = 0; !app.parse(argc, argv, "ssl_sync_bench", &code)) return code;

  const omni::bench::LoopbackSocket client_socket = omni::bench::loopback_udp_socket();
  const omni::bench::LoopbackSocket sync_port_free = omni::bench::free_loopback_port();  // for the match to bind
  for (const omni::bench::LoopbackSocket* s : {&client_socket, &sync_port_free}) {
    if (!s->error.empty()) {
      std::fprintf(stderr, "ssl_sync_bench: a loopback UDP socket: %s\n", s->error.c_str());
      return 1;
    }
  }
  const int client = client_socket.fd;
  const std::uint16_t sync_port = sync_port_free.port;
  const double duration_s = 2 * (steps + 40) * 0.017 + 2;
  omni::tools::ChildProcess match({omniteam, "match", "--robots-per-team", std::to_string(per_team), "--blue", "external",
                                   "--yellow", "basic", "--duration-s", std::to_string(duration_s), "--quiet", "--synchronous",
                                   "127.0.0.1:" + std::to_string(sync_port)},
                                  "ssl_sync_bench_match");
  if (!match.started()) {
    std::fprintf(stderr, "cannot start %s: %s\n", omniteam.c_str(), match.start_error().c_str());
    return 1;
  }
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  to.sin_port = htons(sync_port);
  omni::proto::ssl::SimulationSyncRequest request;
  request.set_sim_step(1.0f / 60);
  for (int n = 0; n < per_team; ++n) {
    omni::proto::ssl::RobotCommand& c = *request.mutable_robot_control()->add_robot_commands();
    c.set_id(static_cast<std::uint32_t>(n));
    auto& v = *c.mutable_move_command()->mutable_local_velocity();
    v.set_forward(0.3f);
    v.set_left(0);
    v.set_angular(0.5f);
  }
  const std::string bytes = request.SerializeAsString();
  std::vector<char> buffer(65536);
  std::vector<double> round_trips;
  Clock::time_point timed_from{};
  const int warm_up = 20;
  for (int k = 0; k < warm_up + steps; ++k) {
    bool answered = false;
    const auto sent = Clock::now();
    // The first request may come before the match listens: sent again until answered.
    for (int attempt = 0; attempt < (k == 0 ? 200 : 1) && !answered; ++attempt) {
      (void)::sendto(client, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
      pollfd p{client, POLLIN, 0};
      if (::poll(&p, 1, k == 0 ? 100 : 5000) > 0) answered = ::recv(client, buffer.data(), buffer.size(), 0) > 0;
    }
    if (!answered) {
      std::fprintf(stderr, "step %d not answered (the match ended, or did not start: see ssl_sync_bench_match's output)\n", k);
      return 1;
    }
    if (k == warm_up) timed_from = sent;
    if (k >= warm_up) round_trips.push_back(std::chrono::duration<double>(Clock::now() - sent).count());
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - timed_from).count();
  std::sort(round_trips.begin(), round_trips.end());
  const auto at = [&](double q) { return round_trips[static_cast<std::size_t>(q * static_cast<double>(round_trips.size() - 1))]; };
  std::printf("%d v %d, %d steps of 17 ms: %.0f steps/s, %.1f sim s per wall s; round trip p50 %.2f ms, p99 %.2f ms, max %.2f ms\n",
              per_team, per_team, steps, steps / wall_s, steps * 0.017 / wall_s, at(0.5) * 1e3, at(0.99) * 1e3,
              round_trips.back() * 1e3);
  return 0;
}
