// The agent's control tick for the default 4-wheel robot, everything included:
// measurement, failure and slip detection, estimation, both PI controllers, allocation,
// traction limit and voltages (BM_ControllerTick); and the same plus the protobuf
// conversion the agent process does per tick (BM_AgentSessionTick). Issue goal: under 1 µs.
//
//   build/release/bench/agent_bench

#include <cmath>

#include <benchmark/benchmark.h>

#include "field/robot_spec.hpp"
#include "proto/link_auth.hpp"
#include "robot_agent/agent_session.hpp"
#include "server/runtime/robot_description.hpp"

namespace {

using namespace omni;

// Inputs from a robot driving a circle: counts advance, currents and gyro vary.
agent::ControllerInput input_at(std::uint64_t tick) {
  agent::ControllerInput in;
  in.tick = tick;
  in.vx_mps = 0.5 * std::sin(0.001 * static_cast<double>(tick));
  in.vy_mps = 1.0;
  in.omega_radps = 0.8;
  in.command_issued_tick = tick - tick % 17;
  for (int i = 0; i < 4; ++i) {
    in.encoder_counts[static_cast<std::size_t>(i)] = static_cast<std::int64_t>(tick) * (80 + 7 * i) / 10;
    in.motor_current_a[static_cast<std::size_t>(i)] = 0.3 + 0.1 * i;
  }
  in.gyro_radps = 0.8;
  in.applied_output_tick_plus_one = tick;
  return in;
}

void BM_ControllerTick(benchmark::State& state) {
  const proto::Welcome welcome = server::make_welcome(field::RobotSpec{}, 0.001);
  agent::Controller controller =
      agent::Controller::create(agent::model_from_description(welcome.robot()).value(), 0.001).value();
  std::vector<agent::ControllerInput> inputs;
  for (std::uint64_t t = 1; t <= 1024; ++t) inputs.push_back(input_at(t));
  std::uint64_t k = 0;
  for (auto _ : state) {
    agent::ControllerInput in = inputs[k & 1023];
    in.tick += 1024 * (k >> 10);
    in.command_issued_tick += 1024 * (k >> 10);
    benchmark::DoNotOptimize(controller.tick(in).voltages_v[0]);
    ++k;
  }
}
BENCHMARK(BM_ControllerTick);

void BM_AgentSessionTick(benchmark::State& state) {
  const proto::Welcome welcome = server::make_welcome(field::RobotSpec{}, 0.001);
  agent::AgentSession session = agent::AgentSession::create(welcome).value();
  proto::ControlTick tick;
  proto::WheelOutput output;
  std::uint64_t k = 1;
  for (auto _ : state) {
    const agent::ControllerInput in = input_at(k);
    tick.set_tick(k);
    tick.mutable_command()->set_vx_mps(in.vx_mps);
    tick.mutable_command()->set_vy_mps(in.vy_mps);
    tick.mutable_command()->set_omega_radps(in.omega_radps);
    tick.mutable_command()->set_issued_tick(in.command_issued_tick);
    tick.mutable_encoder_counts()->Clear();
    tick.mutable_motor_current_a()->Clear();
    for (int i = 0; i < 4; ++i) {
      tick.add_encoder_counts(in.encoder_counts[static_cast<std::size_t>(i)]);
      tick.add_motor_current_a(in.motor_current_a[static_cast<std::size_t>(i)]);
    }
    tick.set_gyro_radps(in.gyro_radps);
    tick.set_applied_output_tick_plus_one(in.applied_output_tick_plus_one);
    benchmark::DoNotOptimize(session.handle(tick, &output).ok());
    ++k;
  }
}
BENCHMARK(BM_AgentSessionTick);

// Authentication cost per datagram (issue #10 budget: under 1 µs): sealing a WheelOutput
// of the 4-wheel robot with its full status, and opening (verifying) it, as the agent and
// the hub do once per control tick each way.
proto::AgentPacket typical_answer() {
  proto::AgentPacket packet;
  proto::WheelOutput* out = packet.mutable_output();
  out->set_tick(123456);
  for (int w = 0; w < 4; ++w) {
    out->add_voltage_v(3.21 + w);
    out->mutable_status()->add_wheel_health(proto::WHEEL_HEALTH_OK);
  }
  out->mutable_status()->set_slip_residual_mps(0.012);
  out->mutable_status()->set_estimated_vx_mps(0.4);
  out->mutable_status()->set_estimated_vy_mps(1.1);
  out->mutable_status()->set_estimated_omega_radps(0.7);
  out->mutable_status()->mutable_capability()->set_omnidirectional(true);
  out->mutable_status()->mutable_capability()->set_speed_scale(1.0);
  for (int i = 0; i < 9; ++i) out->mutable_status()->mutable_capability()->add_achievable_motions(i % 4 == 0 ? 1.0 : 0.0);
  return packet;
}

void BM_LinkAuthSeal(benchmark::State& state) {
  if (!proto::link_auth::initialise()) state.SkipWithError("libsodium");
  const proto::link_auth::Key key = proto::link_auth::master_key("bench");
  const std::string payload = typical_answer().SerializeAsString();
  std::string datagram;
  datagram.reserve(payload.size() + proto::link_auth::kTrailerBytes);
  std::uint64_t sequence = 0;
  for (auto _ : state) {
    datagram.assign(payload);
    proto::link_auth::seal(key, proto::link_auth::Direction::agent_to_server, 7, ++sequence, &datagram);
    benchmark::DoNotOptimize(datagram.data());
  }
  state.counters["bytes"] = static_cast<double>(datagram.size());
}
BENCHMARK(BM_LinkAuthSeal);

void BM_LinkAuthOpen(benchmark::State& state) {
  if (!proto::link_auth::initialise()) state.SkipWithError("libsodium");
  const proto::link_auth::Key key = proto::link_auth::master_key("bench");
  std::string datagram = typical_answer().SerializeAsString();
  proto::link_auth::seal(key, proto::link_auth::Direction::agent_to_server, 7, 1, &datagram);
  for (auto _ : state) {
    std::uint64_t sequence = 0;
    std::size_t payload = 0;
    benchmark::DoNotOptimize(proto::link_auth::open(key, proto::link_auth::Direction::agent_to_server, 7, datagram.data(),
                                                    datagram.size(), &sequence, &payload));
  }
}
BENCHMARK(BM_LinkAuthOpen);

}  // namespace

BENCHMARK_MAIN();
