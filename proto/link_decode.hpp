#pragma once
// The agent link's two per-tick packets decoded by hand (issue #16): the ServerPacket with a
// ControlTick that each agent receives a thousand times a second, and the AgentPacket with
// a WheelOutput the server receives from every agent as often. Each reader knows the wire
// format of proto/agent_link.proto (field numbers and wire types as protoc defines them)
// and leaves the packet exactly as the library's ParseFromArray would — into the packet
// the caller reuses, freeing and allocating nothing once its parts exist — or declines,
// leaving the packet unspecified, for anything it does not expect: another body, an
// unknown field, a field of another wire type, a bool not written as 0 or 1, an enum value
// beyond one byte, a malformed varint, a length past the end. The caller then parses with
// the library, so every valid encoding is read either way and only the speed differs.
// The readers take tags of one byte, fields 1 … 15, as protoc writes them for this schema: a
// field numbered 16 or above, added later, would send every packet that carries it to the
// library (still read right, only slower) until a reader learns it.
// tests/proto/link_decode_test.cpp checks both readers against the library.

#include <cstddef>

#include "proto/agent_link.pb.h"

namespace omni::proto {

/// Decodes `size` bytes into `packet` when they are a ServerPacket whose body is a
/// ControlTick this reader reads; returns false (packet unspecified) otherwise.
bool decode_control_tick_packet(const char* data, std::size_t size, ServerPacket* packet);

/// Decodes `size` bytes into `packet` when they are an AgentPacket whose body is a
/// WheelOutput this reader reads; returns false (packet unspecified) otherwise.
bool decode_wheel_output_packet(const char* data, std::size_t size, AgentPacket* packet);

}  // namespace omni::proto
