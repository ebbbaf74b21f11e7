// libFuzzer target: the command-line values parsed by hand — `--fault` specifications and
// replay times — and the number validators every executable uses. The first byte picks the
// parser; the rest is the text. Each must accept or refuse with a reason, never crash, and
// never accept a value outside its range.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "replay/tools/seek.hpp"
#include "server/match/match_setup.hpp"
#include "tools/cli_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 4) {
    case 0: {
      const int robots_per_team = 1 + data[0] / 4 % 11;
      auto fault = omni::server::parse_fault(text, robots_per_team);
      if (fault) {
        const auto& f = fault.value();
        if (!std::isfinite(f.time_s) || f.time_s < 0) std::abort();
        if (f.fault.robot < 0 || f.fault.robot >= 2 * robots_per_team) std::abort();
        if (f.fault.wheel < 0 || !(f.fault.torque_scale >= 0.0 && f.fault.torque_scale <= 1.0)) std::abort();
      } else if (fault.error().message.empty()) {
        std::abort();
      }
      break;
    }
    case 1: {
      auto time = omni::replay::parse_time(text);
      if (time && !std::isfinite(time.value())) std::abort();
      if (!time && time.error().message.empty()) std::abort();
      break;
    }
    case 2: {
      std::string input = text;
      if (omni::tools::finite_number(0.0, 1e7, true).operator()(input).empty()) {
        const double value = std::strtod(text.c_str(), nullptr);
        if (!(value > 0.0 && value <= 1e7)) std::abort();
      }
      break;
    }
    default: {
      std::string input = text;
      if (omni::tools::whole_u64().operator()(input).empty() &&
          text.find_first_not_of("0123456789") != std::string::npos) {
        std::abort();
      }
      break;
    }
  }
  return 0;
}
