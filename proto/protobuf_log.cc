#include "proto/protobuf_log.hpp"

#include <atomic>
#include <string>

#include <google/protobuf/stubs/logging.h>

namespace omni::proto {
namespace {

std::atomic<std::uint64_t> g_messages{0};

void count(google::protobuf::LogLevel, const char*, int, const std::string&) {
  g_messages.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

void count_protobuf_log_messages() { google::protobuf::SetLogHandler(&count); }

std::uint64_t protobuf_log_messages() { return g_messages.load(std::memory_order_relaxed); }

}  // namespace omni::proto
