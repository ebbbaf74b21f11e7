// proto/control_tick_decode: whatever it accepts it reads exactly as the protobuf library
// does (ServerPacket::ParseFromArray), bit for bit, into a packet reused from tick to tick;
// what it does not expect it declines, and the library then decides.

#include "proto/control_tick_decode.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace omni::proto {
namespace {

// ---- the wire format, written by hand (protobuf's "Encoding" page) --------------------

void put_varint(std::string* out, std::uint64_t v) {
  while (v >= 0x80) {
    out->push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out->push_back(static_cast<char>(v));
}
void put_tag(std::string* out, int field, int wire_type) {
  put_varint(out, static_cast<std::uint64_t>(field) << 3 | static_cast<std::uint64_t>(wire_type));
}
void put_double(std::string* out, int field, double d) {
  put_tag(out, field, 1);
  const auto bits = std::bit_cast<std::uint64_t>(d);
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>(bits >> (8 * i)));
}
void put_uint(std::string* out, int field, std::uint64_t v) {
  put_tag(out, field, 0);
  put_varint(out, v);
}
void put_bytes(std::string* out, int field, const std::string& bytes) {
  put_tag(out, field, 2);
  put_varint(out, bytes.size());
  out->append(bytes);
}
std::uint64_t zigzag(std::int64_t v) {
  return (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63);
}

// ---- comparison, bit for bit ---------------------------------------------------------

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

::testing::AssertionResult same(const ServerPacket& a, const ServerPacket& b) {
  if (a.body_case() != b.body_case()) return ::testing::AssertionFailure() << "body";
  if (!a.GetReflection()->GetUnknownFields(a).empty() || !b.GetReflection()->GetUnknownFields(b).empty()) {
    if (a.SerializeAsString() != b.SerializeAsString()) return ::testing::AssertionFailure() << "unknown fields";
  }
  if (!a.has_tick()) return ::testing::AssertionSuccess();
  const ControlTick& s = a.tick();
  const ControlTick& t = b.tick();
  if (s.tick() != t.tick()) return ::testing::AssertionFailure() << "tick";
  if (!same_bits(s.sim_time_s(), t.sim_time_s())) return ::testing::AssertionFailure() << "sim_time_s";
  if (s.has_command() != t.has_command()) return ::testing::AssertionFailure() << "has_command";
  if (s.has_command()) {
    const VelocityCommand& c = s.command();
    const VelocityCommand& d = t.command();
    if (!same_bits(c.vx_mps(), d.vx_mps()) || !same_bits(c.vy_mps(), d.vy_mps()) ||
        !same_bits(c.omega_radps(), d.omega_radps()) || !same_bits(c.kick_speed_mps(), d.kick_speed_mps()) ||
        c.dribbler_on() != d.dribbler_on() || c.issued_tick() != d.issued_tick()) {
      return ::testing::AssertionFailure() << "command";
    }
  }
  if (s.encoder_counts_size() != t.encoder_counts_size()) return ::testing::AssertionFailure() << "encoder count";
  for (int i = 0; i < s.encoder_counts_size(); ++i) {
    if (s.encoder_counts(i) != t.encoder_counts(i)) return ::testing::AssertionFailure() << "encoder " << i;
  }
  if (s.motor_current_a_size() != t.motor_current_a_size()) return ::testing::AssertionFailure() << "current count";
  for (int i = 0; i < s.motor_current_a_size(); ++i) {
    if (!same_bits(s.motor_current_a(i), t.motor_current_a(i))) return ::testing::AssertionFailure() << "current " << i;
  }
  if (!same_bits(s.gyro_radps(), t.gyro_radps()) || s.ball_in_dribbler() != t.ball_in_dribbler() ||
      s.applied_output_tick_plus_one() != t.applied_output_tick_plus_one() ||
      !same_bits(s.accelerometer_x_mps2(), t.accelerometer_x_mps2()) ||
      !same_bits(s.accelerometer_y_mps2(), t.accelerometer_y_mps2())) {
    return ::testing::AssertionFailure() << "sensors";
  }
  if (a.SerializeAsString() != b.SerializeAsString()) return ::testing::AssertionFailure() << "serialised";
  return ::testing::AssertionSuccess();
}

// ---- ticks with awkward values ---------------------------------------------------------

class RandomTicks {
 public:
  explicit RandomTicks(unsigned seed) : rng_(seed) {}

  double number() {
    switch (pick(8)) {
      case 0: return 0.0;
      case 1: return -0.0;
      case 2: return std::numeric_limits<double>::quiet_NaN();
      case 3: return -std::numeric_limits<double>::infinity();
      case 4: return std::numeric_limits<double>::denorm_min();
      case 5: return std::bit_cast<double>(rng_());  // any bits, signalling NaNs included
      default: return std::uniform_real_distribution<double>(-10, 10)(rng_);
    }
  }
  std::uint64_t whole() {
    switch (pick(6)) {
      case 0: return 0;
      case 1: return 127;
      case 2: return 128;
      case 3: return std::numeric_limits<std::uint64_t>::max();
      default: return rng_() >> pick(64);
    }
  }
  std::int64_t count() {
    switch (pick(5)) {
      case 0: return std::numeric_limits<std::int64_t>::min();
      case 1: return std::numeric_limits<std::int64_t>::max();
      case 2: return -1;
      default: return static_cast<std::int64_t>(rng_()) >> pick(64);
    }
  }
  bool coin() { return pick(2) == 0; }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }

  ControlTick tick() {
    ControlTick t;
    if (coin()) t.set_tick(whole());
    if (coin()) t.set_sim_time_s(number());
    if (pick(5) != 0) {
      VelocityCommand* c = t.mutable_command();
      if (coin()) c->set_vx_mps(number());
      if (coin()) c->set_vy_mps(number());
      if (coin()) c->set_omega_radps(number());
      if (coin()) c->set_kick_speed_mps(number());
      c->set_dribbler_on(coin());
      if (coin()) c->set_issued_tick(whole());
    }
    for (int i = pick(9); i > 0; --i) t.add_encoder_counts(count());
    for (int i = pick(9); i > 0; --i) t.add_motor_current_a(number());
    if (coin()) t.set_gyro_radps(number());
    t.set_ball_in_dribbler(coin());
    if (coin()) t.set_applied_output_tick_plus_one(whole());
    if (coin()) t.set_accelerometer_x_mps2(number());
    if (coin()) t.set_accelerometer_y_mps2(number());
    return t;
  }

 private:
  std::mt19937_64 rng_;
};

std::string packet_bytes(const ControlTick& tick) {
  ServerPacket packet;
  *packet.mutable_tick() = tick;
  return packet.SerializeAsString();
}

// The same tick written as a sender may write it and the library reads it: every field
// present (defaults too), the repeated ones unpacked, in reverse order of the fields, each
// scalar first written with another value, the command in two pieces.
std::string unusual_tick_bytes(const ControlTick& t) {
  std::string body;
  put_double(&body, 10, 1.5);
  put_double(&body, 10, t.accelerometer_y_mps2());
  put_double(&body, 9, t.accelerometer_x_mps2());
  put_uint(&body, 8, 7);
  put_uint(&body, 8, t.applied_output_tick_plus_one());
  put_uint(&body, 7, t.ball_in_dribbler() ? 1 : 0);
  put_double(&body, 6, t.gyro_radps());
  for (double a : t.motor_current_a()) put_double(&body, 5, a);
  for (std::int64_t c : t.encoder_counts()) put_uint(&body, 4, zigzag(c));
  if (t.has_command()) {
    const VelocityCommand& c = t.command();
    std::string first;
    put_uint(&first, 6, c.issued_tick());
    put_uint(&first, 5, c.dribbler_on() ? 1 : 0);
    put_double(&first, 4, c.kick_speed_mps());
    std::string second;
    put_double(&second, 3, c.omega_radps());
    put_double(&second, 2, c.vy_mps());
    put_double(&second, 1, c.vx_mps());
    put_bytes(&body, 3, first);
    put_bytes(&body, 3, second);
  }
  put_double(&body, 2, t.sim_time_s());
  put_uint(&body, 1, t.tick());
  // The tick in two outer fields, which the library merges: the second repeats one field.
  std::string tail;
  put_uint(&tail, 1, t.tick());
  std::string packet;
  put_bytes(&packet, 2, body);
  put_bytes(&packet, 2, tail);
  return packet;
}

ServerPacket library_parse(const std::string& bytes, bool* ok) {
  ServerPacket packet;
  *ok = packet.ParseFromString(bytes);
  return packet;
}

TEST(ControlTickDecode, ReadsTheLibrarysOwnEncodingAsTheLibraryDoes) {
  RandomTicks random(1);
  ServerPacket reused;  // as the agent's, from tick to tick
  for (int i = 0; i < 20000; ++i) {
    const std::string bytes = packet_bytes(random.tick());
    bool ok = false;
    const ServerPacket expected = library_parse(bytes, &ok);
    ASSERT_TRUE(ok);
    ASSERT_TRUE(decode_control_tick_packet(bytes.data(), bytes.size(), &reused)) << "tick " << i;
    ASSERT_TRUE(same(reused, expected)) << "tick " << i;
  }
}

TEST(ControlTickDecode, ReadsUnpackedRepeatedFieldsRepeatsAndPiecesAsTheLibraryDoes) {
  RandomTicks random(2);
  ServerPacket reused;
  for (int i = 0; i < 5000; ++i) {
    const std::string bytes = unusual_tick_bytes(random.tick());
    bool ok = false;
    const ServerPacket expected = library_parse(bytes, &ok);
    ASSERT_TRUE(ok);
    ASSERT_TRUE(decode_control_tick_packet(bytes.data(), bytes.size(), &reused)) << "tick " << i;
    ASSERT_TRUE(same(reused, expected)) << "tick " << i;
  }
}

TEST(ControlTickDecode, ATickWithoutACommandLeavesNoneFromTheTickBefore) {
  ServerPacket reused;
  ControlTick with;
  with.mutable_command()->set_vx_mps(1.0);
  with.add_encoder_counts(5);
  std::string bytes = packet_bytes(with);
  ASSERT_TRUE(decode_control_tick_packet(bytes.data(), bytes.size(), &reused));
  ASSERT_TRUE(reused.tick().has_command());
  ControlTick without;
  without.set_tick(2);
  bytes = packet_bytes(without);
  ASSERT_TRUE(decode_control_tick_packet(bytes.data(), bytes.size(), &reused));
  EXPECT_FALSE(reused.tick().has_command());
  EXPECT_EQ(reused.tick().encoder_counts_size(), 0);
  EXPECT_EQ(reused.tick().tick(), 2u);
}

TEST(ControlTickDecode, DeclinesWhatItDoesNotExpectAndTheLibraryStillDecides) {
  ControlTick tick;
  tick.set_tick(9);
  tick.mutable_command()->set_vy_mps(0.5);
  const std::string good = packet_bytes(tick);
  std::string unknown_field = tick.SerializeAsString();
  put_uint(&unknown_field, 11, 3);
  std::string wrong_wire_type;
  put_double(&wrong_wire_type, 1, 2.0);  // field 1, tick, is a varint
  std::string bool_two;
  put_uint(&bool_two, 7, 2);
  std::string long_tag;  // field 1 as a two-byte tag
  long_tag.push_back(static_cast<char>(0x88));
  long_tag.push_back(0);
  long_tag.push_back(1);
  std::string overlong(1, 0x08);  // field 1, an eleven-byte varint
  overlong.append(10, static_cast<char>(0x80));
  overlong.push_back(0);
  ServerPacket welcome;
  welcome.mutable_welcome()->set_accepted(true);

  struct Case {
    const char* what;
    std::string bytes;
    bool library_reads_it;
  };
  const auto in_packet = [](const std::string& tick_bytes) {
    std::string p;
    put_bytes(&p, 2, tick_bytes);
    return p;
  };
  const std::vector<Case> cases = {
      {"an unknown field", in_packet(unknown_field), true},
      {"a known field with another wire type", in_packet(wrong_wire_type), true},
      {"a bool written as 2", in_packet(bool_two), true},
      {"a tag of two bytes", in_packet(long_tag), true},
      {"a varint of eleven bytes", in_packet(overlong), false},
      {"a welcome", welcome.SerializeAsString(), true},
      {"no body", std::string(), true},
      {"a truncated tick", good.substr(0, good.size() - 1), false},
  };
  for (const Case& c : cases) {
    ServerPacket reused;
    EXPECT_FALSE(decode_control_tick_packet(c.bytes.data(), c.bytes.size(), &reused)) << c.what;
    bool ok = false;
    (void)library_parse(c.bytes, &ok);
    EXPECT_EQ(ok, c.library_reads_it) << c.what;
  }
}

TEST(ControlTickDecode, AfterALibraryParseWithUnknownFieldsTheNextDecodeKeepsNone) {
  ControlTick tick;
  tick.set_tick(1);
  std::string with_unknown = tick.SerializeAsString();
  put_uint(&with_unknown, 12, 4);
  std::string outer;
  put_bytes(&outer, 2, with_unknown);
  put_uint(&outer, 9, 1);  // and one in the packet itself
  ServerPacket reused;
  ASSERT_TRUE(reused.ParseFromString(outer));  // the agent's fallback
  ASSERT_FALSE(reused.GetReflection()->GetUnknownFields(reused).empty());
  const std::string plain = packet_bytes(tick);
  ASSERT_TRUE(decode_control_tick_packet(plain.data(), plain.size(), &reused));
  bool ok = false;
  EXPECT_TRUE(same(reused, library_parse(plain, &ok)));
  EXPECT_TRUE(reused.GetReflection()->GetUnknownFields(reused).empty());
  EXPECT_TRUE(reused.tick().GetReflection()->GetUnknownFields(reused.tick()).empty());
}

// Damaged datagrams: whenever the decoder accepts one, the library reads it, and the same.
TEST(ControlTickDecode, AcceptsADamagedDatagramOnlyAsTheLibraryReadsIt) {
  RandomTicks random(3);
  ServerPacket reused;
  int accepted = 0;
  int declined = 0;
  for (int i = 0; i < 30000; ++i) {
    std::string bytes = random.coin() ? packet_bytes(random.tick()) : unusual_tick_bytes(random.tick());
    for (int k = 1 + random.pick(3); k > 0 && !bytes.empty(); --k) {
      const auto at = static_cast<std::size_t>(random.pick(static_cast<int>(bytes.size())));
      switch (random.pick(3)) {
        case 0: bytes[at] = static_cast<char>(random.pick(256)); break;
        case 1: bytes.resize(at); break;
        default: bytes.insert(at, 1, static_cast<char>(random.pick(256))); break;
      }
    }
    if (!decode_control_tick_packet(bytes.data(), bytes.size(), &reused)) {
      ++declined;
      continue;
    }
    ++accepted;
    bool ok = false;
    const ServerPacket expected = library_parse(bytes, &ok);
    ASSERT_TRUE(ok) << "datagram " << i << " accepted, which the library rejects";
    ASSERT_TRUE(same(reused, expected)) << "datagram " << i;
  }
  // Both ways were taken (damage in a double's bytes leaves a valid tick).
  EXPECT_GT(accepted, 1000);
  EXPECT_GT(declined, 1000);
}

}  // namespace
}  // namespace omni::proto
