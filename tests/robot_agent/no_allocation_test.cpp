// STYLE.md §12: after start-up, the control tick allocates nothing. This executable
// replaces the global operator new with a counting one and runs many ticks, through
// slip, failure and watchdog paths.

#include <atomic>
#include <cstdlib>
#include <new>
#include <string>

#include <gtest/gtest.h>

#include "field/robot_spec.hpp"
#include "proto/control_tick_decode.hpp"
#include "robot_agent/agent_session.hpp"
#include "server/runtime/robot_description.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
// The replacement operator new above takes its memory from malloc, so free() is the right
// release; GCC 12 at -O1 and above (the sanitizer build) still pairs the inlined
// `new TestClass` with this free() and warns of a mismatch.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace omni::agent {
namespace {

TEST(ControllerTick, AllocatesNothingAfterStartUp) {
  const proto::Welcome welcome = server::make_welcome(field::RobotSpec{}, 0.001);
  Controller controller = Controller::create(model_from_description(welcome.robot()).value(), 0.001).value();
  ControllerInput in;
  in.vy_mps = 1.0;
  in.omega_radps = 1.0;
  // Warm up one tick, then count.
  controller.tick(in);
  const long before = g_allocations.load();
  for (std::uint64_t t = 1; t < 5000; ++t) {
    in.tick = t;
    in.command_issued_tick = t < 3000 ? t : 3000;  // then the watchdog brakes
    for (int i = 0; i < 4; ++i) {
      // Wheel 1 spins away (slip), wheel 3 draws no current (a dead motor).
      in.encoder_counts[static_cast<std::size_t>(i)] = static_cast<std::int64_t>(t) * (i == 0 ? 40 : 9);
      in.motor_current_a[static_cast<std::size_t>(i)] = i == 2 ? 0.0 : 1.0;
    }
    in.gyro_radps = 0.5;
    in.applied_output_tick_plus_one = t;  // the previous tick's output drove the motors
    controller.tick(in);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(controller.failed().any() || controller.slipping_wheel() >= 0);  // the paths ran
}

// The agent process decodes each tick's datagram into the same packet: after the first,
// that allocates nothing either (the library's parse frees and allocates the tick and its
// command each time).
TEST(ControlTickDecode, AllocatesNothingAfterTheFirstTick) {
  proto::ServerPacket sent;
  proto::ControlTick* tick = sent.mutable_tick();
  tick->mutable_command()->set_vy_mps(1.0);
  for (int i = 0; i < 4; ++i) {
    tick->add_encoder_counts(0);
    tick->add_motor_current_a(0.0);
  }
  proto::ServerPacket received;
  std::string bytes = sent.SerializeAsString();
  ASSERT_TRUE(proto::decode_control_tick_packet(bytes.data(), bytes.size(), &received));
  bytes.reserve(bytes.size() + 64);
  const long before = g_allocations.load();
  for (std::uint64_t t = 1; t < 5000; ++t) {
    tick->set_tick(t);
    for (int i = 0; i < 4; ++i) tick->set_encoder_counts(i, static_cast<std::int64_t>(t) * (i + 1));
    bytes.clear();
    ASSERT_TRUE(sent.AppendToString(&bytes));
    ASSERT_TRUE(proto::decode_control_tick_packet(bytes.data(), bytes.size(), &received));
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(received.tick().tick(), 4999u);
  EXPECT_EQ(received.tick().encoder_counts(3), 4 * 4999);
}

TEST(ControllerTick, TheCounterReallyCountsAllocations) {
  const long before = g_allocations.load();
  std::string text(200, 'x');  // too long for the small-string buffer
  asm volatile("" : : "r"(text.data()) : "memory");
  EXPECT_EQ(g_allocations.load() - before, 1);
}

}  // namespace
}  // namespace omni::agent
