// The live SSL-Vision output's cost (issue #14): one capture instant — every camera's
// detection frame built, serialised and sent to a receiver on 127.0.0.1 — for 11 v 11 on
// a Division A field, with 1 and 8 cameras, with and without noise and drops. CPU per
// simulated second at 60 Hz is 60 × the time per capture (the geometry once a second
// adds one datagram).
//
//   build/release/bin/ssl_bench

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "server/match/match_setup.hpp"
#include "server/ssl/vision_publisher.hpp"

namespace {

using namespace omni;

// A receiver the benchmark drains outside the timed part (the team's side of the cost).
class Sink {
 public:
  Sink() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
    const int big = 16 << 20;
    (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    (void)::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t size = sizeof a;
    (void)::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &size);
    port_ = ntohs(a.sin_port);
  }
  ~Sink() { ::close(fd_); }
  std::uint16_t port() const { return port_; }
  void drain() {
    char buffer[65536];
    while (::recv(fd_, buffer, sizeof buffer, 0) > 0) {
    }
  }

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
};

void BM_VisionCapture(benchmark::State& state) {
  const int cameras = static_cast<int>(state.range(0));
  const bool realism = state.range(1) != 0;
  server::MatchRunOptions options;
  options.division_a = true;
  options.match.robots_per_team = 11;
  field::World world = field::World::create(server::match_world(options)).value();
  std::vector<server::ssl::VisionPublisher::Robot> robots;
  for (int i = 0; i < world.robot_count(); ++i) robots.push_back({i < 11, i % 11});
  Sink sink;
  server::ssl::VisionOutputOptions o;
  o.mode = server::ssl::OutputMode::unicast;
  o.address = {0x7f000001u, sink.port()};
  o.cameras = cameras;
  o.rate_hz = 1000;  // a capture at every 1 ms tick: each iteration is one capture
  o.drop_probability = realism ? 0.05 : 0.0;
  server::ssl::VisionRealism r;
  if (realism) {
    r.noise_m = 0.002;
    r.noise_rad = 0.01;
  }
  auto vision = server::ssl::VisionPublisher::create(o, r, world, robots, 1.7e9).value();
  const server::TickRecord record;
  std::int64_t n = 0;
  for (auto _ : state) {
    world.step();  // one physics step of a standing field, so each tick has its capture
    vision->after_tick(record, world);
    if (++n % 256 == 0) {
      state.PauseTiming();
      sink.drain();
      state.ResumeTiming();
    }
  }
  const server::ssl::VisionStats s = vision->stats();
  state.counters["datagrams_per_capture"] = static_cast<double>(s.detection_packets) / static_cast<double>(std::max<std::uint64_t>(1, s.frames));
  state.counters["send_failures"] = static_cast<double>(s.udp.failed);
  state.counters["bytes_per_capture"] = static_cast<double>(s.udp.bytes) / static_cast<double>(std::max<std::uint64_t>(1, s.frames));
}
BENCHMARK(BM_VisionCapture)->ArgNames({"cameras", "realism"})->Args({1, 0})->Args({1, 1})->Args({8, 0})->Args({8, 1});

// The same physics steps with no vision output: subtract to get the capture's own cost.
void BM_PhysicsStepOnly(benchmark::State& state) {
  server::MatchRunOptions options;
  options.division_a = true;
  options.match.robots_per_team = 11;
  field::World world = field::World::create(server::match_world(options)).value();
  for (auto _ : state) world.step();
}
BENCHMARK(BM_PhysicsStepOnly);

}  // namespace

BENCHMARK_MAIN();
