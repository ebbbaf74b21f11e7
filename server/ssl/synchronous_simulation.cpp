#include "server/ssl/synchronous_simulation.hpp"

#include <cmath>

#include "server/ssl/simulation_control_port.hpp"
#include "server/ssl/simulator_error.hpp"

namespace omni::server::ssl {
namespace {

using SteadyClock = std::chrono::steady_clock;
constexpr double kMaxStepS = 10.0;
constexpr std::size_t kMaxPending = 64;        // simulator commands waiting for a command phase
constexpr double kPollS = 0.02;                // between keep-alives while waiting for a request

double seconds_since(SteadyClock::time_point t) { return std::chrono::duration<double>(SteadyClock::now() - t).count(); }

}  // namespace

Status SynchronousOptions::check() const {
  if (!(idle_limit_s >= 1.0 && idle_limit_s <= 86400.0)) {
    return Error{"synchronous idle limit: " + std::to_string(idle_limit_s) + " s is not 1 … 86400 s"};
  }
  return Status::success();
}

Result<std::unique_ptr<SynchronousSimulation>> SynchronousSimulation::open(const SynchronousOptions& options,
                                                                           std::vector<RobotIdentity> robots,
                                                                           VisionCapture capture, ExternalTeam* team,
                                                                           VisionPublisher* vision) {
  if (Status s = options.check(); !s) return s.error();
  Result<UdpListener> listener = UdpListener::open(options.listen, "synchronous simulation port");
  if (!listener) return listener.error();
  return std::unique_ptr<SynchronousSimulation>(
      new SynchronousSimulation(options, std::move(listener).value(), std::move(robots), std::move(capture), team, vision));
}

void SynchronousSimulation::drain(const field::World& world, Requests& requests) {
  for (const proto::ssl::SimulatorCommand& command : pending_) {
    stats_.teleports += static_cast<std::uint64_t>(
        apply_simulator_command(command, world, robots_, requests, *errors_.mutable_errors(),
                                {nullptr, "in synchronous mode the client's steps are the pace", vision_}));
  }
  pending_.clear();
}

double SynchronousSimulation::serve(TickLoop& loop, const field::World& world, double max_sim_s, const volatile bool* stop) {
  const auto start = SteadyClock::now();
  const std::uint64_t last_tick = loop.config().control_period.ticks_in(max_sim_s);
  auto heard = SteadyClock::now();
  while (loop.control_tick() < last_tick && !loop.finished() && !(stop != nullptr && *stop)) {
    const std::optional<Datagram> d = listener_.receive();
    if (!d) {
      if (seconds_since(heard) > options_.idle_limit_s) {
        stats_.went_quiet = true;
        break;
      }
      const auto waited = SteadyClock::now();
      loop.link().keep_alive();
      (void)listener_.wait(kPollS);
      stats_.waiting_s += seconds_since(waited);
      continue;
    }
    if (!controller_.admits(d->from)) {
      ++stats_.refused_peers;
      continue;
    }
    proto::ssl::SimulationSyncRequest request;
    if (d->truncated || !request.ParseFromArray(d->bytes.data(), static_cast<int>(d->bytes.size())) ||
        request.simulator_command().control().teleport_robot_size() > kMaxTeleportsPerMessage) {
      ++stats_.malformed;
      continue;
    }
    controller_.claim(d->from);
    heard = SteadyClock::now();
    step(request, d->from, loop, world, last_tick, stop);
  }
  return seconds_since(start);
}

void SynchronousSimulation::step(const proto::ssl::SimulationSyncRequest& request, const UdpAddress& from, TickLoop& loop,
                                 const field::World& world, std::uint64_t last_tick, const volatile bool* stop) {
  ++stats_.requests;
  const double period_s = loop.config().control_period.seconds();
  std::uint64_t ticks = 0;
  const float step_s = request.sim_step();
  if (!std::isfinite(step_s) || step_s < 0 || step_s > kMaxStepS) {
    add_simulator_error(errors_, "BAD_SIM_STEP",
              "sim_step " + std::to_string(step_s) + " s is not a finite 0 … 10 s: nothing run, nothing applied");
  } else {
    ticks = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(step_s / period_s)));
    if (request.has_simulator_command()) {
      if (pending_.size() < kMaxPending) {
        pending_.push_back(request.simulator_command());
      } else {
        add_simulator_error(errors_, "BAD_VALUE", "more than 64 simulator commands wait for a command phase: take longer steps");
      }
    }
    if (request.has_robot_control()) {
      if (team_ == nullptr) {
        add_simulator_error(errors_, "NO_EXTERNAL_TEAM", "no team of this match is external: robot_control ignored");
      } else {
        team_->apply(request.robot_control(), world.time_s(), static_cast<double>(ticks) * period_s, errors_);
      }
    }
  }
  for (std::uint64_t k = 0; k < ticks && loop.control_tick() < last_tick && !loop.finished() && !(stop != nullptr && *stop); ++k) {
    loop.tick();
  }
  stats_.ticks += ticks;
  response_.Clear();
  capture_.capture(world, *response_.mutable_detection());
  proto::ssl::RobotControlResponse& answer = *response_.mutable_robot_control_response();
  answer.Swap(&errors_);
  errors_.Clear();
  stats_.errors += static_cast<std::uint64_t>(answer.errors_size());
  if (team_ != nullptr) team_->add_feedback(answer);
  if (listener_.send_to(from, response_.SerializeAsString())) ++stats_.responses;
}

}  // namespace omni::server::ssl
