// The agent's control tick for the default 4-wheel robot, everything included:
// measurement, failure and slip detection, estimation, both PI controllers, allocation,
// traction limit and voltages (BM_ControllerTick); and the same plus the protobuf
// conversion the agent process does per tick (BM_AgentSessionTick). Issue goal: under 1 µs.
// BM_AgentSessionTickAfterSyscall: the same after a system call, which may empty the TLB.
//
//   build/release/bench/agent_bench

#include <sys/syscall.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <numbers>

#include <benchmark/benchmark.h>

#include "field/robot_spec.hpp"
#include "proto/link_auth.hpp"
#include "robot_agent/agent_session.hpp"
#include "server/runtime/robot_description.hpp"

namespace {

using namespace omni;

// The default robot circling (vy 1 m/s with ω 0.8 rad/s, held in R) with sensors that
// agree with it: each wheel turns at the speed that motion gives it and its encoder counts
// that, its current follows the voltage the firmware applied through the motor equation
// I = (V − k_e ω) / R, the gyro reads ω and the accelerometer the centripetal ω × v. So no
// fault or slip is found and every tick takes a healthy robot's path — as in a match.
// (The inputs once cycled through 1024 made-up ticks whose counts jumped back and whose
// currents ignored the voltages: the firmware found all four motors failed, and timed a
// degraded robot's tick.)
class CirclingRobot {
 public:
  static constexpr double kVy = 1.0;
  static constexpr double kOmega = 0.8;

  explicit CirclingRobot(const field::RobotSpec& spec) : spec_(spec) {
    const kinematics::WheelLayout& layout = spec.layout;
    for (int i = 0; i < layout.wheel_count(); ++i) {
      const double theta = layout.axis_angles_rad[static_cast<std::size_t>(i)];
      // Rim speed of wheel i: its drive direction (−sin θ, cos θ) against v, plus R ω.
      wheel_radps_[static_cast<std::size_t>(i)] =
          (std::cos(theta) * kVy + layout.contact_radius_m * kOmega) / layout.wheel_radius_m;
    }
    counts_per_wheel_rad_ = spec.encoder.counts_per_motor_rev * spec.motor.gear_ratio / (2.0 * std::numbers::pi);
    back_emf_ = spec.motor.back_emf_constant_v_s_per_rad * spec.motor.gear_ratio;
  }

  /// The sensors at `tick`, after the motors ran on `applied` (the last output's voltages).
  agent::ControllerInput input(std::uint64_t tick, const std::array<double, kinematics::kMaxWheels>& applied) const {
    agent::ControllerInput in;
    in.tick = tick;
    in.vx_mps = 0.0;
    in.vy_mps = kVy;
    in.omega_radps = kOmega;
    in.command_issued_tick = tick - tick % 17;  // a new command each 17 ticks, as at 60 Hz
    for (int i = 0; i < spec_.layout.wheel_count(); ++i) {
      const auto w = static_cast<std::size_t>(i);
      in.encoder_counts[w] =
          static_cast<std::int64_t>(std::llround(wheel_radps_[w] * 0.001 * static_cast<double>(tick) * counts_per_wheel_rad_));
      in.motor_current_a[w] = (applied[w] - back_emf_ * wheel_radps_[w]) / spec_.motor.winding_resistance_ohm;
    }
    in.gyro_radps = kOmega;
    in.accelerometer_mps2 = Eigen::Vector2d(-kOmega * kVy, 0.0);  // ω × v with v = (0, vy)
    in.applied_output_tick_plus_one = tick > 1 ? tick : 0;  // the output of tick − 1, + 1
    return in;
  }

 private:
  field::RobotSpec spec_;
  std::array<double, kinematics::kMaxWheels> wheel_radps_{};
  double counts_per_wheel_rad_ = 0.0;
  double back_emf_ = 0.0;
};

constexpr std::uint64_t kWarmUpTicks = 2000;  // the reference ramps up, the estimators settle

void BM_ControllerTick(benchmark::State& state) {
  const field::RobotSpec spec;
  const proto::Welcome welcome = server::make_welcome(spec, 0.001);
  agent::Controller controller =
      agent::Controller::create(agent::model_from_description(welcome.robot()).value(), 0.001).value();
  const CirclingRobot robot(spec);
  std::array<double, kinematics::kMaxWheels> applied{};
  const agent::ControllerOutput* out = nullptr;
  std::uint64_t tick = 1;
  for (; tick <= kWarmUpTicks; ++tick) applied = (out = &controller.tick(robot.input(tick, applied)))->voltages_v;
  for (auto _ : state) {
    const agent::ControllerInput in = robot.input(tick++, applied);
    out = &controller.tick(in);
    applied = out->voltages_v;
    benchmark::DoNotOptimize(applied[0]);
  }
  for (std::size_t w = 0; w < 4; ++w) {
    if (out->wheel_health[w] != agent::WheelHealth::ok) state.SkipWithError("a wheel is not healthy: not a healthy tick");
  }
  state.counters["vy"] = out->estimated_vy_mps;
}
BENCHMARK(BM_ControllerTick);

// The agent process's tick without the socket: a ControlTick of the circling robot
// handed to the session, its WheelOutput's voltages fed back as the applied ones.
class SessionExchange {
 public:
  SessionExchange()
      : session_(agent::AgentSession::create(server::make_welcome(spec_, 0.001)).value()), robot_(spec_) {
    while (tick_ <= kWarmUpTicks) next();
  }
  bool next() {
    const agent::ControllerInput in = robot_.input(tick_, applied_);
    message_.set_tick(tick_++);
    message_.mutable_command()->set_vx_mps(in.vx_mps);
    message_.mutable_command()->set_vy_mps(in.vy_mps);
    message_.mutable_command()->set_omega_radps(in.omega_radps);
    message_.mutable_command()->set_issued_tick(in.command_issued_tick);
    message_.mutable_encoder_counts()->Clear();
    message_.mutable_motor_current_a()->Clear();
    for (int i = 0; i < 4; ++i) {
      message_.add_encoder_counts(in.encoder_counts[static_cast<std::size_t>(i)]);
      message_.add_motor_current_a(in.motor_current_a[static_cast<std::size_t>(i)]);
    }
    message_.set_gyro_radps(in.gyro_radps);
    message_.set_accelerometer_x_mps2(in.accelerometer_mps2.x());
    message_.set_accelerometer_y_mps2(in.accelerometer_mps2.y());
    message_.set_applied_output_tick_plus_one(in.applied_output_tick_plus_one);
    const bool ok = session_.handle(message_, &output_).ok();
    for (int i = 0; i < output_.voltage_v_size() && i < kinematics::kMaxWheels; ++i) {
      applied_[static_cast<std::size_t>(i)] = output_.voltage_v(i);
    }
    return ok;
  }

 private:
  const field::RobotSpec spec_{};
  agent::AgentSession session_;
  const CirclingRobot robot_;
  proto::ControlTick message_;
  proto::WheelOutput output_;
  std::array<double, kinematics::kMaxWheels> applied_{};
  std::uint64_t tick_ = 1;
};

void BM_AgentSessionTick(benchmark::State& state) {
  SessionExchange exchange;
  for (auto _ : state) benchmark::DoNotOptimize(exchange.next());
}
BENCHMARK(BM_AgentSessionTick);

// What waking up costs the firmware's code and data apart from the caches: a system call
// (getppid, the cheapest) before each tick. On a machine whose kernel isolates its page
// tables without PCID every system call empties the TLB, as the agent process's receive
// does before each tick; arg 0 is the call alone, arg 1 the call and the tick.
void BM_AgentSessionTickAfterSyscall(benchmark::State& state) {
  SessionExchange exchange;
  const bool tick = state.range(0) != 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(::syscall(SYS_getppid));
    if (tick) benchmark::DoNotOptimize(exchange.next());
  }
}
BENCHMARK(BM_AgentSessionTickAfterSyscall)->Arg(0)->Arg(1);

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
