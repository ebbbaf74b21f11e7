// libFuzzer target: an answer as the server receives it: the Hello's MAC check, then the
// WheelOutput bounds (proto::wheel_output_problem) and, for answers that pass, what the
// health monitor reads of them (the capability basis). Nothing may crash or overflow. The
// server's own answer reader (proto/link_decode) comes first: whatever it accepts, the
// library must read, and the same (else the target traps).
#include <cstddef>
#include <cstdint>

#include "proto/agent_link_checks.hpp"
#include "proto/link_auth.hpp"
#include "proto/link_decode.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool initialised = omni::proto::link_auth::initialise();
  static const omni::proto::link_auth::Key master = omni::proto::link_auth::master_key("fuzz");
  if (!initialised) return 0;
  static omni::proto::AgentPacket reused;  // as the server's, from datagram to datagram
  const bool decoded = omni::proto::decode_wheel_output_packet(reinterpret_cast<const char*>(data), size, &reused);
  omni::proto::AgentPacket packet;
  const bool parsed = packet.ParseFromArray(data, static_cast<int>(size));
  if (decoded && (!parsed || packet.SerializeAsString() != reused.SerializeAsString())) __builtin_trap();
  if (!parsed) return 0;
  if (packet.has_hello()) {
    (void)omni::proto::link_auth::hello_is_authentic(master, packet.hello());
    return 0;
  }
  if (!packet.has_output()) return 0;
  for (int wheels = 3; wheels <= omni::proto::kMaxWheels; ++wheels) {
    if (omni::proto::wheel_output_problem(packet.output(), wheels) != nullptr) continue;
    // What passed must be safe to read as the monitor does: whole 3-vectors, at most 3.
    const omni::proto::Capability& c = packet.output().status().capability();
    double sum = 0;
    for (int k = 0; k < c.achievable_motions_size() / 3 && k < omni::proto::kMaxAchievableMotions; ++k) {
      for (int r = 0; r < 3; ++r) sum += c.achievable_motions(3 * k + r);
    }
    if (c.achievable_motions_size() > 3 * omni::proto::kMaxAchievableMotions) __builtin_trap();
    (void)sum;
  }
  return 0;
}
