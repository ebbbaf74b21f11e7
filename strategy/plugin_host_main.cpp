// omniteam-strategy-host PLUGIN: runs one external strategy plug-in in its own process for
// the server (strategy/process_strategy.hpp). Requests come and answers go on fd 3; the
// plug-in's own prints go to stderr. Ends when fd 3 closes.
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "strategy/detail/wire.hpp"
#include "strategy/plugin_loader.hpp"

namespace {

constexpr int kLink = 3;

bool read_exactly(char* out, std::size_t size) {
  std::size_t got = 0;
  while (got < size) {
    const ssize_t n = ::read(kLink, out + got, size - got);
    if (n <= 0) return false;
    got += static_cast<std::size_t>(n);
  }
  return true;
}

bool send(omni::strategy::wire::Kind kind, const std::string& payload) {
  std::string frame;
  omni::strategy::wire::append_frame(kind, payload, &frame);
  std::size_t sent = 0;
  while (sent < frame.size()) {
    const ssize_t n = ::write(kLink, frame.data() + sent, frame.size() - sent);
    if (n <= 0) return false;
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using omni::strategy::wire::Kind;
  if (argc != 2) {
    std::fprintf(stderr, "usage: omniteam-strategy-host PLUGIN.so (started by omniteam-server)\n");
    return 2;
  }
  auto loaded = omni::strategy::load_plugin(argv[1]);
  if (!loaded) {
    send(Kind::error, loaded.error().message);
    return 2;
  }
  std::unique_ptr<omni::strategy::Strategy> strategy = std::move(loaded).value();
  if (!send(Kind::ready, {})) return 1;
  omni::strategy::WorldSnapshot snapshot;
  std::vector<omni::strategy::Command> commands;
  std::string payload, answer;
  for (;;) {
    char head[5];
    if (!read_exactly(head, sizeof head)) return 0;  // the server is done
    std::uint32_t size = 0;
    std::memcpy(&size, head + 1, sizeof size);
    if (size > omni::strategy::wire::kMaxFrameBytes) return 1;
    payload.resize(size);
    if (size > 0 && !read_exactly(payload.data(), size)) return 0;
    const auto kind = static_cast<Kind>(head[0]);
    try {
      if (kind == Kind::configure) {
        omni::strategy::TeamInfo info;
        if (!omni::strategy::wire::decode_team_info(payload, &info)) return 1;
        strategy->configure(info);
        if (!send(Kind::ready, {})) return 1;
      } else if (kind == Kind::tick) {
        if (!omni::strategy::wire::decode_snapshot(payload, &snapshot)) return 1;
        commands.assign(snapshot.ours.size(), omni::strategy::Command::stop());
        strategy->tick(snapshot, commands);
        omni::strategy::wire::encode_commands(commands, &answer);
        if (!send(Kind::commands, answer)) return 1;
      } else {
        return 1;
      }
    } catch (const std::exception& error) {
      if (!send(kind == Kind::configure ? Kind::error : Kind::exception, error.what())) return 1;
    } catch (...) {
      if (!send(kind == Kind::configure ? Kind::error : Kind::exception, "the plug-in threw something that is not an exception")) return 1;
    }
  }
}
