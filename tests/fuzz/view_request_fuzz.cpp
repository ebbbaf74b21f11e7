// libFuzzer target: what a browser sends the live view (issue #15) — the HTTP request head
// and the steering request's JSON body. The first byte picks which; the rest is the text.
// Each must accept or refuse with a reason, never crash, and never accept what the match
// cannot take (a robot it has not, a wheel beyond the robot's, a speed or a position out
// of range).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "server/view/http_server.hpp"
#include "server/view/steering.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  using namespace omni::server;
  if (data[0] % 2 == 0) {
    auto request = view::parse_request_head(text);
    if (request) {
      if (request.value().path.empty() || request.value().path[0] != '/') std::abort();
      if (request.value().headers.size() > 64) std::abort();
    } else if (request.error().message.empty()) {
      std::abort();
    }
    return 0;
  }
  static const ssl::RobotIdentity robots[] = {{true, 0}, {true, 1}, {false, 0}, {false, 3}};
  static const int wheels[] = {4, 3, 5, 4};
  const view::SteerContext context{robots, wheels, omni::field::FieldSpec::division_b(),
                                   data[0] % 4 == 1 ? Clock::lockstep : Clock::realtime};
  auto action = view::parse_steering(text, context);
  if (!action) {
    if (action.error().message.empty()) std::abort();
    return 0;
  }
  const view::SteerAction& a = action.value();
  if (a.kind == view::SteerAction::Kind::place_robot || a.kind == view::SteerAction::Kind::fault) {
    if (a.robot < 0 || a.robot >= 4) std::abort();
  }
  if (a.kind == view::SteerAction::Kind::fault) {
    if (a.fault.robot != a.robot || a.fault.wheel < 0 || a.fault.wheel >= wheels[a.robot]) std::abort();
    if (!(a.fault.torque_scale >= 0.0 && a.fault.torque_scale <= 1.0)) std::abort();
  }
  if (a.changes_world() && a.kind != view::SteerAction::Kind::fault) {
    if (!std::isfinite(a.x_m) || !std::isfinite(a.y_m) || std::abs(a.x_m) > 5 || std::abs(a.y_m) > 3.5) std::abort();
    if (!std::isfinite(a.orientation_rad)) std::abort();
  }
  if (a.kind == view::SteerAction::Kind::speed && !a.flat_out && !(a.speed >= 0.05 && a.speed <= 10.0)) std::abort();
  if (a.kind == view::SteerAction::Kind::speed && a.flat_out && context.clock != Clock::lockstep) std::abort();
  if (a.kind == view::SteerAction::Kind::step && (a.frames < 1 || a.frames > 600)) std::abort();
  return 0;
}
