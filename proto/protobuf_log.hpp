#pragma once
// libprotobuf prints an error line for some inputs it cannot decode (a string field with
// invalid UTF-8: 213 bytes per datagram). Input from the network must never reach a logger
// per datagram (issue #10, defect 10), so every omniteam executable routes libprotobuf's
// log to a counter at start-up; the decode failure itself is already counted and dropped
// where the datagram arrives.

#include <cstdint>

namespace omni::proto {

/// Routes libprotobuf's log messages to a counter instead of stderr. Call once in main,
/// before any message is parsed. (FATAL messages still end the process, as libprotobuf
/// requires.)
void count_protobuf_log_messages();

/// How many libprotobuf log messages were counted (not printed) so far. Thread-safe.
std::uint64_t protobuf_log_messages();

}  // namespace omni::proto
