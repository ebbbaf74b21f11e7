// libFuzzer target: a datagram as the agent receives it. The agent authenticates every
// datagram of its session (proto/link_auth), then decodes a ServerPacket and hands ticks to
// its firmware session, which bounds every field (proto::control_tick_problem). Nothing
// here may crash, hang or read out of bounds, whatever the bytes. The agent's own tick
// decoder (proto/link_decode) comes first: whatever it accepts, the library must
// read, and the same (else the target traps).
#include <cstddef>
#include <cstdint>

#include "proto/agent_link_checks.hpp"
#include "proto/link_auth.hpp"
#include "proto/link_decode.hpp"
#include "robot_agent/agent_session.hpp"

namespace {

omni::proto::Welcome default_welcome() {
  omni::proto::Welcome welcome;
  welcome.set_accepted(true);
  welcome.set_control_period_s(0.001);
  omni::proto::RobotDescription* d = welcome.mutable_robot();
  for (double angle : {0.54, 2.60, 3.93, 5.50}) d->add_axis_angles_rad(angle);
  d->set_contact_radius_m(0.08);
  d->set_wheel_radius_m(0.025);
  d->set_mass_kg(2.5);
  d->set_inertia_factor(0.5);
  d->set_torque_constant_nm_per_a(0.0255);
  d->set_back_emf_constant_v_s_per_rad(0.0255);
  d->set_winding_resistance_ohm(1.2);
  d->set_supply_voltage_v(24);
  d->set_gear_ratio(3.6);
  d->set_current_limit_a(3);
  d->set_wheel_inertia_kg_m2(1e-5);
  d->set_encoder_counts_per_motor_rev(4096);
  d->set_encoder_noise_counts(0.5);
  d->set_gyro_noise_radps(0.01);
  d->set_current_noise_a(0.02);
  d->set_critical_force_n(4);
  d->set_max_kick_speed_mps(6.5);
  d->set_floor_friction(0.8);
  d->set_centre_of_mass_height_m(0.04);
  return welcome;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool initialised = omni::proto::link_auth::initialise();
  static const omni::proto::link_auth::Key key = omni::proto::link_auth::master_key("fuzz");
  static auto session = omni::agent::AgentSession::create(default_welcome());
  if (!initialised || !session) return 0;
  const char* bytes = reinterpret_cast<const char*>(data);
  std::uint64_t sequence = 0;
  std::size_t payload = size;
  // Both paths of the agent: a sealed datagram (rarely authentic here) and its payload.
  (void)omni::proto::link_auth::open(key, omni::proto::link_auth::Direction::server_to_agent,
                                     omni::proto::link_auth::trailer_session_id(bytes, size), bytes, size, &sequence,
                                     &payload);
  static omni::proto::ServerPacket reused;  // as the agent's, from datagram to datagram
  const bool decoded = omni::proto::decode_control_tick_packet(bytes, size, &reused);
  omni::proto::ServerPacket packet;
  const bool parsed = packet.ParseFromArray(bytes, static_cast<int>(size));
  if (decoded && (!parsed || packet.SerializeAsString() != reused.SerializeAsString())) __builtin_trap();
  if (!parsed || !packet.has_tick()) return 0;
  omni::proto::WheelOutput output;
  (void)session.value().handle(packet.tick(), &output);
  return 0;
}
