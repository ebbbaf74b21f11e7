// libFuzzer target: an SSL log file (the RoboCup format omniteam replay also reads). The
// reader streams one message at a time, bounds every size before it allocates, and checks
// camera and robot ids; whatever the bytes, it returns a recording or an error.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "replay/tools/ssl_log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = ::memfd_create("ssl_log_fuzz", 0);
  if (fd < 0) return 0;
  if (::write(fd, data, size) == static_cast<ssize_t>(size)) {
    auto recording = omni::replay::read_ssl_log("/proc/self/fd/" + std::to_string(fd));
    if (recording) (void)recording.value().frame_count;
  }
  ::close(fd);
  return 0;
}
