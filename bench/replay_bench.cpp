// Match logs: what recording costs the tick thread, and how fast a 10-minute log opens
// at any moment.
//
//   build/release/bin/replay_bench
//
// Recording: the recorder's work per control tick (22 robots' outputs into the control
// block) and per vision frame (capture, encode, hand-over), on a real 11 v 11 world and
// a real writer thread. Seeking: frame_at() at random moments of a 10-minute 11 v 11 log
// (recorded at start-up with in-process agents, ~20 s; or --log PATH to reuse one).
// Goal: seek < 50 ms. The log's size per minute of play is printed at start-up.

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include <benchmark/benchmark.h>

#include "replay/tools/seek.hpp"
#include "server/record/match_recorder.hpp"
#include "server/harness/inproc_link.hpp"
#include "server/run/match_runner.hpp"
#include "server/runtime/robot_description.hpp"

namespace {

std::string g_log;

struct RecorderRig {
  omni::server::MatchSetup setup;
  std::unique_ptr<omni::replay::LogWriter> writer;
  std::unique_ptr<omni::server::MatchRecorder> recorder;
  std::vector<omni::proto::WheelOutput> outputs;
  std::vector<omni::server::HighLevelCommand> commands;
  std::vector<omni::server::OutputFate> fates;
  std::string path;

  RecorderRig() {
    omni::server::MatchRunOptions options;
    options.match.robots_per_team = 11;
    options.inproc_agents = true;
    setup = std::move(omni::server::setup_match(options)).value();
    path = "/tmp/omniteam_replay_bench_" + std::to_string(::getpid()) + ".omlog";
    writer = std::move(omni::replay::LogWriter::open(path, omni::server::make_log_header(options, setup, 1.0 / 60))).value();
    recorder =
        std::move(omni::server::MatchRecorder::create(*writer, *setup.world, *setup.match, {}, options.control_period)).value();
    const int robots = setup.world->robot_count();
    outputs.resize(static_cast<std::size_t>(robots));
    commands.resize(static_cast<std::size_t>(robots));
    fates.assign(static_cast<std::size_t>(robots), omni::server::OutputFate::answered);
    std::mt19937 random(1);
    std::uniform_real_distribution<double> volts(-6.0, 6.0);
    for (int r = 0; r < robots; ++r) {
      omni::proto::WheelOutput& out = outputs[static_cast<std::size_t>(r)];
      for (int w = 0; w < 4; ++w) out.add_voltage_v(volts(random));
      for (int w = 0; w < 4; ++w) out.mutable_status()->add_wheel_health(omni::proto::WHEEL_HEALTH_OK);
      out.mutable_status()->mutable_capability()->set_speed_scale(1.0);
      out.mutable_status()->set_slip_residual_mps(0.01);
    }
  }
  // The loop's record of a tick at which every robot answered.
  omni::server::TickRecord record(std::uint64_t tick, std::span<const omni::proto::WheelOutput> answers) const {
    omni::server::TickRecord r;
    r.tick = tick;
    r.commands = commands;
    r.outputs = answers;
    r.fates = fates;
    return r;
  }
  ~RecorderRig() {
    (void)recorder->finish("benchmark");
    std::remove(path.c_str());
  }
};

void BM_RecordControlTick(benchmark::State& state) {
  RecorderRig rig;
  const auto robots = static_cast<std::size_t>(rig.setup.world->robot_count());
  // Voltages change every tick, as a real controller's do: 64 prepared sets, in turn.
  std::vector<std::vector<omni::proto::WheelOutput>> sets(64, rig.outputs);
  std::mt19937 random(2);
  std::normal_distribution<double> jitter(0.0, 0.02);
  for (std::size_t k = 1; k < sets.size(); ++k) {
    for (std::size_t r = 0; r < robots; ++r) {
      for (int w = 0; w < 4; ++w) sets[k][r].set_voltage_v(w, sets[k - 1][r].voltage_v(w) + jitter(random));
    }
  }
  std::uint64_t tick = 0;
  for (auto _ : state) {
    std::vector<omni::proto::WheelOutput>& outputs = sets[tick % sets.size()];
    for (omni::proto::WheelOutput& out : outputs) out.set_tick(tick);  // answers to this tick (lockstep)
    rig.recorder->after_tick(rig.record(tick, outputs), *rig.setup.world);
    ++tick;
    if (tick % 17 == 0) {
      state.PauseTiming();
      rig.recorder->at_vision(rig.record(tick, rig.outputs), *rig.setup.world);
      state.ResumeTiming();
    }
  }
  state.SetLabel("22 robots' outputs, one control tick");
}
BENCHMARK(BM_RecordControlTick);

void BM_RecordVisionFrame(benchmark::State& state) {
  RecorderRig rig;
  std::uint64_t tick = 0;
  for (auto _ : state) {
    rig.recorder->at_vision(rig.record(tick, rig.outputs), *rig.setup.world);
    tick += 17;
  }
  state.SetLabel("22 robots, ball, events: capture + encode + hand-over");
}
BENCHMARK(BM_RecordVisionFrame);

void BM_SeekTenMinuteLog(benchmark::State& state) {
  std::mt19937 random(3);
  std::uniform_real_distribution<double> moment(0.0, 600.0);
  std::uint64_t decoded = 0;
  for (auto _ : state) {
    auto result = omni::replay::frame_at(g_log, moment(random));
    if (!result.ok()) {
      state.SkipWithError(result.error().message.c_str());
      return;
    }
    decoded += result.value().frames_decoded;
    benchmark::DoNotOptimize(result.value().frame.ball.x_m);
  }
  state.counters["frames_decoded"] = benchmark::Counter(static_cast<double>(decoded), benchmark::Counter::kAvgIterations);
  state.SetLabel("open + index + decode from the keyframe, random moment");
}
BENCHMARK(BM_SeekTenMinuteLog)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]).rfind("--log=", 0) == 0) g_log = argv[i] + 6;
  }
  bool made = false;
  if (g_log.empty()) {
    g_log = "/tmp/omniteam_replay_bench_10min_" + std::to_string(::getpid()) + ".omlog";
    omni::server::MatchRunOptions options;
    options.match.robots_per_team = 11;
    options.match.referee.half_s = 300.0;
    options.inproc_agents = true;
    options.progress_interval_s = 0;
    options.log_path = g_log;
    std::fprintf(stderr, "recording a 10-minute 11 v 11 match (in-process agents) ...\n");
    auto summary = omni::server::run_match(options, omni::server::MatchRunHooks::in_process(omni::server::inproc_agents()));
    if (!summary.ok()) {
      std::fprintf(stderr, "%s\n", summary.error().message.c_str());
      return 1;
    }
    made = true;
    const double bytes = static_cast<double>(std::filesystem::file_size(g_log));
    std::printf("10-minute 11 v 11 log: %.2f MB, %.2f MB per minute of play (%.1f s wall to play and record)\n", bytes / 1e6,
                bytes / 1e6 / (summary.value()["sim_time_s"].get<double>() / 60.0), summary.value()["wall_time_s"].get<double>());
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (made) std::remove(g_log.c_str());
  return 0;
}
