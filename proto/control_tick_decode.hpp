#pragma once
// The agent's per-tick decode of a ServerPacket that carries a ControlTick, written out for
// the one message that arrives a thousand times a second (issue #16). It reads the wire
// format of proto/agent_link.proto (field numbers and wire types as protoc defines them) and
// leaves the packet exactly as ServerPacket::ParseFromArray would — or declines, leaving
// the packet unspecified, for anything it does not expect: another body, an unknown field,
// a field of the wrong wire type, a malformed varint, a length past the end. The caller
// then parses with the library, so every valid encoding is read either way and only the
// speed differs. tests/proto/control_tick_decode_test.cpp checks both against each other.

#include <cstddef>

#include "proto/agent_link.pb.h"

namespace omni::proto {

/// Decodes `size` bytes into `packet` when they are a ServerPacket whose one field is a
/// ControlTick this decoder reads; returns false (packet unspecified) otherwise.
bool decode_control_tick_packet(const char* data, std::size_t size, ServerPacket* packet);

}  // namespace omni::proto
