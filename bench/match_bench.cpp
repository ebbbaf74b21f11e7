// A full lockstep match through `omniteam match`: real-time factor and CPU seconds (of
// every process: server, agents, launcher) per simulated second.
//
//   build/release/bin/match_bench --robots-per-team 6 --duration-s 120 --agents process
//   build/release/bin/match_bench --robots-per-team 11 --duration-s 120 --agents inproc
//
// Issue goals (1 ms control period): processes ≥ 6× real time for 6 v 6 and ≥ 3.5× for
// 11 v 11; inproc ≥ 30× for 11 v 11 and under 0.05 CPU-s per simulated second (issue #16:
// ≥ 60× for 11 v 11, ≥ 90× for 6 v 6).
//
// With agent processes each match is followed by the bare exchange probe
// (bench/exchange_probe.hpp: as many agents, as many ticks, nothing but one datagram each
// way per tick), and the match's real-time factor is given as a fraction of the probe's —
// this machine's limit, measured in the same invocation. --clock realtime gives the share
// of robot ticks with a fresh answer and the CPU instead. --repeat K alternates K matches
// and K probes and reports the medians; --control-period-ms 2 runs both at 2 ms:
//   build/release/bin/match_bench --robots-per-team 11 --duration-s 60 --agents process --repeat 3
//
// Agent scheduling (issue #16): --scheduling-compare K alternates K rounds of a match with
// SCHED_OTHER agents, one with SCHED_BATCH agents (omniteam match's default) and the bare
// probe both ways, and reports the medians:
//   build/release/bin/match_bench --robots-per-team 11 --duration-s 30 --agents process --scheduling-compare 3
//
// Logging overhead (goal < 5 % of wall time on lockstep 11 v 11) and log size:
//   build/release/bin/match_bench --robots-per-team 11 --duration-s 120 --agents process --log-compare 3
// runs the match 3 times without and 3 times with a match log, alternating, and reports
// both medians, the overhead and the log's bytes per minute of play.
//
// In-process agents on two threads (--inproc-threads 2; issue #16, goal ≥ 60× for 11 v 11):
//   build/release/bin/match_bench --robots-per-team 11 --duration-s 30 --agents inproc --threads-compare 5
// alternates matches on 1 thread and on 2 and reports both medians, the CPU and the
// helper's hand-over measured before each pair.
//
// The live view's cost (issue #15, goal ≤ 5 % at 11 v 11):
//   build/release/bin/match_bench --robots-per-team 11 --duration-s 60 --agents inproc --view-compare 3
// alternates matches without the view and with it served and one viewer reading its
// stream as a browser's EventSource does, and reports both medians and the slowdown.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <regex>
#include <thread>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>
#include <sstream>
#include <string>

#include "tools/cli_checks.hpp"
#include <nlohmann/json.hpp>

#include "bench/exchange_probe.hpp"
#include "core/helper_thread.hpp"
#include "tools/child_process.hpp"

namespace {

struct Run {
  double sim_s = 0, wall_s = 0, cpu_s = 0, log_bytes = 0, tick_thread_s = 0, writer_cpu_s = 0;
  double user_s = 0, system_s = 0;  // cpu_s's user and system (kernel) parts
  int blue = 0, yellow = 0;
  std::uint64_t answered = 0, missing = 0;  // control ticks with and without a fresh answer, all robots
};

// One viewer: reads the live view's stream (GET /stream) until the server closes it.
struct StreamReader {
  std::uint64_t bytes = 0, frames = 0;
  void read(std::uint16_t port) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(port);
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&to), sizeof to) == 0) {
      const std::string request = "GET /stream HTTP/1.1\r\nHost: 127.0.0.1\r\nAccept: text/event-stream\r\n\r\n";
      (void)::send(fd, request.data(), request.size(), MSG_NOSIGNAL);
      timeval timeout{600, 0};
      ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
      char chunk[65536];
      std::string tail;
      for (;;) {
        const ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
        if (n <= 0) break;
        bytes += static_cast<std::uint64_t>(n);
        tail.append(chunk, static_cast<std::size_t>(n));
        for (auto at = tail.find("event: frame\n"); at != std::string::npos; at = tail.find("event: frame\n", at + 1)) ++frames;
        if (tail.size() > 16) tail.erase(0, tail.size() - 16);
      }
    }
    ::close(fd);
  }
};

// --agent-scheduling: how `omniteam match` has the kernel schedule its agent processes.
std::string g_agent_scheduling = "batch";
// --inproc-threads: in-process agents on the tick loop's thread alone (1) or with a helper (2).
int g_inproc_threads = 1;

// What the helper thread's hand-over costs on this machine now: an empty piece posted and
// its end seen (HelperThread::run), the median of 5 × 20 000 [µs]. It moves with the
// virtual machine's placement of its two cores (about 0.2 µs, or 0.7–1.0 µs, on 2026-12-24).
double handover_us() {
  omni::HelperThread helper;
  int sink = 0;
  std::vector<double> rounds;
  for (int round = 0; round < 5; ++round) {
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < 20000; ++i) helper.run([&] { ++sink; }, [] {});
    rounds.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count() / 20000);
  }
  std::sort(rounds.begin(), rounds.end());
  return sink > 0 ? rounds[2] : 0.0;
}

bool run_once(int per_team, double duration_s, const std::string& agents, const std::string& log, Run* run,
              int period_ms = 1, const std::string& clock = "lockstep", StreamReader* viewer = nullptr) {
  const std::string summary_path = "/tmp/omniteam_match_bench_" + std::to_string(::getpid()) + ".json";
  std::vector<std::string> args = {OMNITEAM, "match", "--robots-per-team", std::to_string(per_team), "--duration-s",
                                   std::to_string(duration_s), "--agents", agents, "--blue", "basic", "--yellow",
                                   "formation", "--summary-json", summary_path, "--quiet", "--control-period-ms",
                                   std::to_string(period_ms), "--clock", clock};
  if (agents == "process") {
    args.push_back("--agent-scheduling");
    args.push_back(g_agent_scheduling);
  } else {
    args.push_back("--inproc-threads");
    args.push_back(std::to_string(g_inproc_threads));
  }
  if (!log.empty()) {
    args.push_back("--log");
    args.push_back(log);
  }
  if (viewer != nullptr) {
    args.push_back("--view");
    args.push_back("0");
  }
  const omni::bench::CpuTimes cpu_before = omni::bench::cpu_times(RUSAGE_CHILDREN);
  omni::tools::ChildProcess match(args, "match_bench");
  std::thread reading;
  if (viewer != nullptr) {
    // The viewer connects as soon as the view's link is printed (before the agents connect).
    std::smatch m;
    for (int k = 0; k < 6000; ++k) {
      const std::string said = match.errors();
      if (std::regex_search(said, m, std::regex("live view: http://127\\.0\\.0\\.1:([0-9]+)/"))) break;
      int code = 0;
      if (match.poll(&code)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (m.empty()) {
      std::fprintf(stderr, "match_bench: the live view's link never came: %s\n", match.errors().c_str());
      return false;
    }
    const auto port = static_cast<std::uint16_t>(std::stoi(m[1].str()));
    reading = std::thread([viewer, port] { viewer->read(port); });
  }
  const int code = match.wait(duration_s * 2 + 120);
  if (reading.joinable()) reading.join();
  if (code != 0) {
    std::fprintf(stderr, "match failed: %s\n", match.errors().c_str());
    return false;
  }
  const omni::bench::CpuTimes cpu_after = omni::bench::cpu_times(RUSAGE_CHILDREN);
  run->user_s = cpu_after.user_s - cpu_before.user_s;
  run->system_s = cpu_after.system_s - cpu_before.system_s;
  run->cpu_s = run->user_s + run->system_s;
  std::ifstream file(summary_path);
  std::stringstream content;
  content << file.rdbuf();
  const nlohmann::json s = nlohmann::json::parse(content.str());
  std::remove(summary_path.c_str());
  run->sim_s = s["sim_time_s"].get<double>();
  run->wall_s = s["wall_time_s"].get<double>();
  run->blue = s["score"]["blue"].get<int>();
  run->yellow = s["score"]["yellow"].get<int>();
  for (const auto& robot : s["robots"]) {
    run->answered += robot["answered"].get<std::uint64_t>();
    run->missing += robot["missing"].get<std::uint64_t>();
  }
  if (!log.empty()) {
    run->log_bytes = static_cast<double>(std::filesystem::file_size(log));
    run->tick_thread_s = s["log"]["tick_thread_s"].get<double>();
    run->writer_cpu_s = s["log"]["writer_cpu_s"].get<double>();
  }
  return true;
}

// The bare exchange probe beside a match: as many agents, as many ticks of the same period.
omni::bench::ExchangeProbeOptions probe_beside(int per_team, int period_ms, double sim_s, bool batch_agents) {
  omni::bench::ExchangeProbeOptions probe;
  probe.agents = 2 * per_team;
  probe.control_period_s = 1e-3 * period_ms;
  probe.ticks = static_cast<std::uint64_t>(sim_s / probe.control_period_s + 0.5);
  probe.batch_agents = batch_agents;
  return probe;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  omni::cli::App app{"match_bench: a whole match, timed"};
  int per_team = 6;
  double duration_s = 120.0;
  std::string agents = "process";
  int log_compare = 0;
  int repeat = 1;
  int period_ms = 1;
  std::string clock = "lockstep";
  app.add_option("--clock", clock, "lockstep (as fast as it goes) or realtime (fresh-answer rate and CPU)")
      ->check(omni::cli::is_member({"lockstep", "realtime"}));
  app.add_option("--robots-per-team", per_team)->check(omni::cli::range(1, 16));
  app.add_option("--repeat", repeat, "Matches (each followed by the bare probe with agent processes); medians reported")
      ->check(omni::cli::range(1, 50));
  app.add_option("--control-period-ms", period_ms, "Control period of the match and the probe [ms]")
      ->check(omni::cli::range(1, 20));
  app.add_option("--duration-s", duration_s);
  app.add_option("--agents", agents)->check(omni::cli::is_member({"process", "inproc"}));
  app.add_option("--log-compare", log_compare, "Pairs of runs without and with a match log (0: one run, no log)");
  int view_compare = 0;
  app.add_option("--view-compare", view_compare,
                 "Pairs of runs without the live view and with it and one viewer reading its stream (0: none)");
  app.add_option("--agent-scheduling", g_agent_scheduling,
                 "normal or batch (SCHED_BATCH, omniteam match's default) for the agent processes and the probe's")
      ->check(omni::cli::is_member({"normal", "batch"}));
  int scheduling_compare = 0;
  app.add_option("--scheduling-compare", scheduling_compare,
                 "Rounds of a match with normal agents, one with SCHED_BATCH agents and the bare probe (0: none)")
      ->check(omni::cli::range(0, 50));
  app.add_option("--inproc-threads", g_inproc_threads, "In-process agents: 1 thread, or 2 (a helper thread beside the tick loop)")
      ->check(omni::cli::range(1, 2));
  int threads_compare = 0;
  app.add_option("--threads-compare", threads_compare,
                 "Pairs of in-process matches on 1 thread and on 2, alternating; medians (0: none)")
      ->check(omni::cli::range(0, 50));
  if (int code = 0; !app.parse(argc, argv, "match_bench", &code)) return code;
  if (threads_compare > 0) {
    if (agents != "inproc") {
      std::fprintf(stderr, "match_bench: --threads-compare needs --agents inproc\n");
      return 1;
    }
    std::vector<double> one, two, cpu_one, cpu_two, handovers;
    for (int k = 0; k < threads_compare; ++k) {
      handovers.push_back(handover_us());
      Run a, b;
      g_inproc_threads = 1;
      if (!run_once(per_team, duration_s, agents, "", &a, period_ms, clock)) return 1;
      g_inproc_threads = 2;
      if (!run_once(per_team, duration_s, agents, "", &b, period_ms, clock)) return 1;
      one.push_back(a.sim_s / a.wall_s);
      two.push_back(b.sim_s / b.wall_s);
      cpu_one.push_back(a.cpu_s / a.sim_s);
      cpu_two.push_back(b.cpu_s / b.sim_s);
      std::printf("pair %d: real-time factor %.2f on 1 thread, %.2f on 2 (a piece handed to the helper and back: %.2f µs)\n",
                  k + 1, one.back(), two.back(), handovers.back());
    }
    const double o = median(one), t = median(two);
    std::printf("%d v %d, inproc agents, %d ms: median real-time factor %.2f on 1 thread (%.4f CPU-s per sim-s), "
                "%.2f on 2 threads (%.4f CPU-s per sim-s): %+.1f %%; hand-over %.2f µs\n",
                per_team, per_team, period_ms, o, median(cpu_one), t, median(cpu_two), 100.0 * (t - o) / o, median(handovers));
    return 0;
  }
  if (scheduling_compare > 0) {
    if (agents != "process" || clock != "lockstep") {
      std::fprintf(stderr, "match_bench: --scheduling-compare needs --agents process and --clock lockstep\n");
      return 1;
    }
    std::vector<double> normal, batch, cpu_normal, cpu_batch, limit_normal, limit_batch;
    for (int k = 0; k < scheduling_compare; ++k) {
      Run a, b;
      g_agent_scheduling = "normal";
      if (!run_once(per_team, duration_s, agents, "", &a, period_ms, clock)) return 1;
      g_agent_scheduling = "batch";
      if (!run_once(per_team, duration_s, agents, "", &b, period_ms, clock)) return 1;
      double limits[2] = {0.0, 0.0};
      for (int with_batch = 0; with_batch < 2; ++with_batch) {
        const auto limit = omni::bench::run_exchange_probe(probe_beside(per_team, period_ms, a.sim_s, with_batch == 1));
        if (!limit) {
          std::fprintf(stderr, "%s\n", limit.error().message.c_str());
          return 1;
        }
        limits[with_batch] = limit.value().real_time_factor();
      }
      normal.push_back(a.sim_s / a.wall_s);
      batch.push_back(b.sim_s / b.wall_s);
      cpu_normal.push_back(a.cpu_s / a.sim_s);
      cpu_batch.push_back(b.cpu_s / b.sim_s);
      limit_normal.push_back(limits[0]);
      limit_batch.push_back(limits[1]);
      std::printf("round %d: real-time factor %.2f normal, %.2f SCHED_BATCH; bare probe %.2f normal, %.2f SCHED_BATCH\n", k + 1,
                  normal.back(), batch.back(), limits[0], limits[1]);
    }
    const double n = median(normal), b = median(batch), ln = median(limit_normal), lb = median(limit_batch);
    std::printf("%d v %d, %d ms: median real-time factor %.2f with normal agents (%.0f %% of the probe's %.2f, %.3f CPU-s per sim-s), "
                "%.2f with SCHED_BATCH agents (%.0f %% of the probe's %.2f, %.3f CPU-s per sim-s): %+.1f %%\n",
                per_team, per_team, period_ms, n, 100.0 * n / ln, ln, median(cpu_normal), b, 100.0 * b / lb, lb,
                median(cpu_batch), 100.0 * (b - n) / n);
    return 0;
  }
  if (view_compare > 0) {
    std::vector<double> plain, viewed, cpu_plain, cpu_viewed;
    for (int k = 0; k < view_compare; ++k) {
      Run a, b;
      StreamReader viewer;
      if (!run_once(per_team, duration_s, agents, "", &a, period_ms, clock) ||
          !run_once(per_team, duration_s, agents, "", &b, period_ms, clock, &viewer)) {
        return 1;
      }
      plain.push_back(a.sim_s / a.wall_s);
      viewed.push_back(b.sim_s / b.wall_s);
      cpu_plain.push_back(a.cpu_s / a.sim_s);
      cpu_viewed.push_back(b.cpu_s / b.sim_s);
      std::printf("pair %d: real-time factor %.2f without the view, %.2f with one viewer (%llu frames, %.1f MB read)\n", k + 1,
                  plain.back(), viewed.back(), static_cast<unsigned long long>(viewer.frames), static_cast<double>(viewer.bytes) / 1e6);
    }
    const double p = median(plain), v = median(viewed);
    std::printf("%d v %d, %s agents, %s: median real-time factor %.2f without the live view, %.2f with one viewer: "
                "slowdown %.1f %%; CPU-s per sim-s %.4f and %.4f\n",
                per_team, per_team, agents.c_str(), clock.c_str(), p, v, 100.0 * (p - v) / p, median(cpu_plain),
                median(cpu_viewed));
    return 0;
  }
  if (log_compare > 0) {
    const std::string log = "/tmp/omniteam_match_bench_" + std::to_string(::getpid()) + ".omlog";
    std::vector<double> plain, logged, bytes, share, writer;
    for (int k = 0; k < log_compare; ++k) {
      Run a, b;
      if (!run_once(per_team, duration_s, agents, "", &a) || !run_once(per_team, duration_s, agents, log, &b)) return 1;
      plain.push_back(a.wall_s);
      logged.push_back(b.wall_s);
      bytes.push_back(b.log_bytes / (b.sim_s / 60.0));
      share.push_back(b.tick_thread_s / b.wall_s);
      writer.push_back(b.writer_cpu_s / (b.sim_s / 60.0));
      std::printf("pair %d: without log %.2f s wall, with log %.2f s wall (%.2f MB log; the tick thread recorded for "
                  "%.3f s, the writer thread used %.3f s CPU)\n",
                  k + 1, a.wall_s, b.wall_s, b.log_bytes / 1e6, b.tick_thread_s, b.writer_cpu_s);
    }
    std::remove(log.c_str());
    const double p = median(plain), l = median(logged);
    std::printf("%d v %d, %s agents, %.0f s of play: median wall %.2f s without a log, %.2f s with one: overhead %+.1f %%; "
                "log %.2f MB per minute of play\n",
                per_team, per_team, agents.c_str(), duration_s, p, l, 100.0 * (l - p) / p, median(bytes) / 1e6);
    std::printf("recording on the tick thread: %.2f %% of wall time (median); writer thread: %.3f CPU-s per minute of play\n",
                100.0 * median(share), median(writer));
    return 0;
  }
  std::vector<double> factors, cpus, limits, limit_cpus, fractions;
  for (int k = 0; k < repeat; ++k) {
    Run run;
    if (!run_once(per_team, duration_s, agents, "", &run, period_ms, clock)) return 1;
    factors.push_back(run.sim_s / run.wall_s);
    cpus.push_back(run.cpu_s / run.sim_s);
    const double fresh = run.answered + run.missing > 0
                             ? 100.0 * static_cast<double>(run.answered) / static_cast<double>(run.answered + run.missing)
                             : 0.0;
    std::printf("%d v %d, %s agents, %s, %d ms control period: %.1f s of play in %.2f s wall, real-time factor %.2f, "
                "%.4f CPU-s per sim-s (user %.4f, system %.4f), fresh answers on %.2f %% of robot ticks, score %d : %d\n",
                per_team, per_team, agents.c_str(), clock.c_str(), period_ms, run.sim_s, run.wall_s, factors.back(),
                cpus.back(), run.user_s / run.sim_s, run.system_s / run.sim_s, fresh, run.blue, run.yellow);
    if (agents != "process" || clock != "lockstep") continue;  // the probe is the lockstep limit
    const omni::bench::ExchangeProbeOptions probe = probe_beside(per_team, period_ms, run.sim_s, g_agent_scheduling == "batch");
    const auto limit = omni::bench::run_exchange_probe(probe);
    if (!limit) {
      std::fprintf(stderr, "%s\n", limit.error().message.c_str());
      return 1;
    }
    limits.push_back(limit.value().real_time_factor());
    limit_cpus.push_back(limit.value().cpu_per_sim_s());
    fractions.push_back(factors.back() / limits.back());
    const omni::bench::ExchangeProbeResult& bare = limit.value();
    std::printf("%s: the match at %.0f %% of it, its CPU beyond the probe's: user %+.3f, system %+.3f CPU-s per sim-s\n",
                omni::bench::describe(bare, probe.agents).c_str(), 100.0 * fractions.back(),
                run.user_s / run.sim_s - bare.per_sim_s(bare.user_s), run.system_s / run.sim_s - bare.per_sim_s(bare.system_s));
  }
  if (repeat > 1) {
    std::printf("median of %d: real-time factor %.2f, %.4f CPU-s per sim-s", repeat, median(factors), median(cpus));
    if (!limits.empty()) {
      std::printf("; bare probe %.2f (%.3f CPU-s per sim-s); the match at %.0f %% of the probe", median(limits),
                  median(limit_cpus), 100.0 * median(fractions));
    }
    std::printf("\n");
  }
  return 0;
}
