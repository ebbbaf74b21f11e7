// STYLE.md §12 for the link's per-tick packets: once the reused packet holds its parts,
// proto/link_decode frees and allocates nothing a datagram (libprotobuf's parse clears the
// packet's body, which frees it, and allocates it again). This executable replaces the
// global operator new with a counting one.

#include <string>

#include <gtest/gtest.h>

#include "proto/link_decode.hpp"
#include "tests/core/counting_operator_new.hpp"

namespace omni::proto {
namespace {

// `decode` reads `bytes` into `received`; `next` changes the sent message for tick t.
// Returns the allocations over 5000 datagrams after the first.
template <class Packet, class Decode, class Next>
long allocations_per_run(Packet& sent, Packet& received, Decode decode, Next next) {
  std::string bytes = sent.SerializeAsString();
  EXPECT_TRUE(decode(bytes, &received));
  bytes.reserve(bytes.size() + 64);
  const long before = omni::testing::allocations.load();
  for (std::uint64_t t = 1; t < 5000; ++t) {
    next(t);
    bytes.clear();
    EXPECT_TRUE(sent.AppendToString(&bytes));
    EXPECT_TRUE(decode(bytes, &received));
  }
  return omni::testing::allocations.load() - before;
}

ServerPacket a_tick() {
  ServerPacket sent;
  ControlTick* tick = sent.mutable_tick();
  tick->mutable_command()->set_vy_mps(1.0);
  for (int i = 0; i < 4; ++i) {
    tick->add_encoder_counts(0);
    tick->add_motor_current_a(0.0);
  }
  return sent;
}

AgentPacket an_output() {
  AgentPacket sent;
  WheelOutput* output = sent.mutable_output();
  AgentStatus* status = output->mutable_status();
  for (int i = 0; i < 4; ++i) {
    output->add_voltage_v(1.0);
    status->add_wheel_health(WHEEL_HEALTH_OK);
  }
  for (int i = 0; i < 9; ++i) status->mutable_capability()->add_achievable_motions(i == 0 || i == 4 || i == 8 ? 1 : 0);
  return sent;
}

TEST(LinkDecodeAllocation, AControlTickAllocatesNothingAfterTheFirst) {
  ServerPacket sent = a_tick();
  ServerPacket received;
  const long n = allocations_per_run(
      sent, received,
      [](const std::string& b, ServerPacket* p) { return decode_control_tick_packet(b.data(), b.size(), p); },
      [&](std::uint64_t t) {
        sent.mutable_tick()->set_tick(t);
        for (int i = 0; i < 4; ++i) sent.mutable_tick()->set_encoder_counts(i, static_cast<std::int64_t>(t) * (i + 1));
      });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(received.tick().tick(), 4999u);
  EXPECT_EQ(received.tick().encoder_counts(3), 4 * 4999);
}

TEST(LinkDecodeAllocation, AWheelOutputAllocatesNothingAfterTheFirst) {
  AgentPacket sent = an_output();
  AgentPacket received;
  const long n = allocations_per_run(
      sent, received,
      [](const std::string& b, AgentPacket* p) { return decode_wheel_output_packet(b.data(), b.size(), p); },
      [&](std::uint64_t t) {
        sent.mutable_output()->set_tick(t);
        sent.mutable_output()->set_voltage_v(2, static_cast<double>(t));
      });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(received.output().tick(), 4999u);
  EXPECT_EQ(received.output().voltage_v(2), 4999.0);
  EXPECT_EQ(received.output().status().capability().achievable_motions_size(), 9);
}

// The library's parse, for comparison: it does allocate, so the counter sees what the
// readers above would.
TEST(LinkDecodeAllocation, TheLibrarysParseAllocatesEachTime) {
  AgentPacket sent = an_output();
  AgentPacket received;
  const long n = allocations_per_run(
      sent, received, [](const std::string& b, AgentPacket* p) { return p->ParseFromString(b); },
      [&](std::uint64_t t) { sent.mutable_output()->set_tick(t); });
  EXPECT_GE(n, 4999);
}

}  // namespace
}  // namespace omni::proto
