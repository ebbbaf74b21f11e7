#pragma once
// The byte encoding of snapshots and commands between the server and a plug-in's host
// process (strategy/process_strategy.hpp). Little-endian, fixed layout, every count
// bounded on decode: the other end is a process running code we do not trust.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "strategy/strategy.hpp"

namespace omni::strategy::wire {

inline constexpr std::size_t kMaxRobotsPerSide = 32;
inline constexpr std::size_t kMaxFrameBytes = 1 << 16;

enum class Kind : std::uint8_t {
  configure = 'C',  ///< server → host: TeamInfo
  tick = 'T',       ///< server → host: WorldSnapshot
  ready = 'R',      ///< host → server: loaded / configured
  error = 'E',      ///< host → server: could not load or configure (message)
  commands = 'K',   ///< host → server: one Command per own robot
  exception = 'X',  ///< host → server: tick threw (message)
};

void encode_team_info(const TeamInfo& info, std::string* out);
bool decode_team_info(std::string_view bytes, TeamInfo* info);
void encode_snapshot(const WorldSnapshot& snapshot, std::string* out);
bool decode_snapshot(std::string_view bytes, WorldSnapshot* snapshot);
void encode_commands(std::span<const Command> commands, std::string* out);
/// True if `bytes` holds exactly commands.size() commands.
bool decode_commands(std::string_view bytes, std::span<Command> commands);

/// A frame: kind (1 byte), payload length (u32), payload.
void append_frame(Kind kind, std::string_view payload, std::string* out);

}  // namespace omni::strategy::wire
