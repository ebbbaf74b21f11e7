// libFuzzer target: a .omlog file. The reader checks every length before it allocates and
// every checksum; the frame and control-block decoders check every count against the
// header. Nothing may crash, hang or allocate beyond the format's limits.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "replay/format/control_codec.hpp"
#include "replay/format/frame_codec.hpp"
#include "replay/format/log_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = ::memfd_create("omlog_fuzz", 0);
  if (fd < 0) return 0;
  if (::write(fd, data, size) != static_cast<ssize_t>(size)) {
    ::close(fd);
    return 0;
  }
  const std::string path = "/proc/self/fd/" + std::to_string(fd);
  auto reader = omni::replay::LogReader::open(path);
  if (reader) {
    std::vector<int> wheels;
    for (const auto& robot : reader.value().header().robots()) wheels.push_back(robot.description().axis_angles_rad_size());
    omni::replay::FrameDecoder frames(wheels, 0.001);
    omni::replay::ControlBlockDecoder control(wheels);
    omni::replay::LogRecord record;
    int records = 0;
    while (reader.value().next(&record) && ++records < 10000) {
      if (record.type == omni::replay::RecordType::frame) {
        omni::proto::log::Frame frame;
        omni::replay::WorldFrame decoded;
        if (frame.ParseFromString(record.payload)) (void)frames.decode(frame, &decoded);
      } else if (record.type == omni::replay::RecordType::control) {
        omni::proto::log::ControlBlock block;
        if (block.ParseFromString(record.payload) && control.load(block).ok()) {
          while (control.has_tick()) control.advance();
        }
      }
    }
  }
  ::close(fd);
  return 0;
}
