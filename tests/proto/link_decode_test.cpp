// proto/link_decode: whatever each reader accepts it reads exactly as the protobuf library
// does (ParseFromArray), bit for bit, into a packet reused from datagram to datagram; what
// it does not expect it declines, and the library then decides.

#include "proto/link_decode.hpp"

#include <bit>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include <gtest/gtest.h>

namespace omni::proto {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;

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
// The body in its packet field, its length written over `bytes` bytes (over-long when the
// length needs fewer: continuation bits set on zero groups, as an encoder may pad them).
std::string in_body_length_over(int packet_field, const std::string& body, int bytes) {
  std::string p;
  put_tag(&p, packet_field, 2);
  std::uint64_t n = body.size();
  for (int i = 0; i < bytes; ++i) {
    const auto group = static_cast<char>(n & 0x7f);
    n >>= 7;
    p.push_back(i + 1 < bytes ? static_cast<char>(group | 0x80) : group);
  }
  p.append(body);
  return p;
}
std::uint64_t zigzag(std::int64_t v) {
  return (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63);
}

// ---- comparison, bit for bit, by the messages' descriptors -------------------------------

::testing::AssertionResult same(const Message& a, const Message& b, const std::string& path = "") {
  const auto* reflection = a.GetReflection();
  std::string unknown_a;
  std::string unknown_b;
  reflection->GetUnknownFields(a).SerializeToString(&unknown_a);
  b.GetReflection()->GetUnknownFields(b).SerializeToString(&unknown_b);
  if (unknown_a != unknown_b) return ::testing::AssertionFailure() << path << ": unknown fields";
  const auto* descriptor = a.GetDescriptor();
  for (int f = 0; f < descriptor->field_count(); ++f) {
    const FieldDescriptor* field = descriptor->field(f);
    const std::string where = path + "." + field->name();
    if (field->is_repeated()) {
      const int n = reflection->FieldSize(a, field);
      if (n != reflection->FieldSize(b, field)) return ::testing::AssertionFailure() << where << ": size";
      for (int i = 0; i < n; ++i) {
        bool equal = true;
        switch (field->cpp_type()) {
          case FieldDescriptor::CPPTYPE_DOUBLE:
            equal = std::bit_cast<std::uint64_t>(reflection->GetRepeatedDouble(a, field, i)) ==
                    std::bit_cast<std::uint64_t>(reflection->GetRepeatedDouble(b, field, i));
            break;
          case FieldDescriptor::CPPTYPE_INT64:
            equal = reflection->GetRepeatedInt64(a, field, i) == reflection->GetRepeatedInt64(b, field, i);
            break;
          case FieldDescriptor::CPPTYPE_ENUM:
            equal = reflection->GetRepeatedEnumValue(a, field, i) == reflection->GetRepeatedEnumValue(b, field, i);
            break;
          default:
            return ::testing::AssertionFailure() << where << ": a repeated type this test does not compare";
        }
        if (!equal) return ::testing::AssertionFailure() << where << "[" << i << "]";
      }
      continue;
    }
    if (field->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      if (reflection->HasField(a, field) != reflection->HasField(b, field)) {
        return ::testing::AssertionFailure() << where << ": present in one only";
      }
      if (!reflection->HasField(a, field)) continue;
      if (auto r = same(reflection->GetMessage(a, field), reflection->GetMessage(b, field), where); !r) return r;
      continue;
    }
    bool equal = true;
    switch (field->cpp_type()) {
      case FieldDescriptor::CPPTYPE_DOUBLE:
        equal = std::bit_cast<std::uint64_t>(reflection->GetDouble(a, field)) ==
                std::bit_cast<std::uint64_t>(reflection->GetDouble(b, field));
        break;
      case FieldDescriptor::CPPTYPE_UINT64: equal = reflection->GetUInt64(a, field) == reflection->GetUInt64(b, field); break;
      case FieldDescriptor::CPPTYPE_BOOL: equal = reflection->GetBool(a, field) == reflection->GetBool(b, field); break;
      case FieldDescriptor::CPPTYPE_UINT32: equal = reflection->GetUInt32(a, field) == reflection->GetUInt32(b, field); break;
      case FieldDescriptor::CPPTYPE_STRING: equal = reflection->GetString(a, field) == reflection->GetString(b, field); break;
      case FieldDescriptor::CPPTYPE_ENUM: equal = reflection->GetEnumValue(a, field) == reflection->GetEnumValue(b, field); break;
      default: return ::testing::AssertionFailure() << where << ": a type this test does not compare";
    }
    if (!equal) return ::testing::AssertionFailure() << where;
  }
  return ::testing::AssertionSuccess();
}

// ---- messages with awkward values ------------------------------------------------------

class Random {
 public:
  explicit Random(unsigned seed) : rng_(seed) {}

  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  bool coin() { return pick(2) == 0; }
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

  WheelOutput output() {
    WheelOutput o;
    if (coin()) o.set_tick(whole());
    for (int i = pick(9); i > 0; --i) o.add_voltage_v(number());
    if (coin()) o.set_kick_speed_mps(number());
    o.set_dribbler_on(coin());
    if (pick(5) != 0) {
      AgentStatus* s = o.mutable_status();
      for (int i = pick(9); i > 0; --i) s->add_wheel_health(static_cast<WheelHealth>(pick(10) == 0 ? 127 : pick(4)));
      if (coin()) s->set_slip_residual_mps(number());
      if (coin()) s->set_estimated_vx_mps(number());
      if (coin()) s->set_estimated_vy_mps(number());
      if (coin()) s->set_estimated_omega_radps(number());
      if (pick(4) != 0) {
        Capability* c = s->mutable_capability();
        c->set_omnidirectional(coin());
        if (coin()) c->set_speed_scale(number());
        for (int i = pick(13); i > 0; --i) c->add_achievable_motions(number());
      }
      s->set_watchdog_braking(coin());
    }
    return o;
  }

 private:
  std::mt19937_64 rng_;
};

std::string packet_bytes(const ControlTick& tick) {
  ServerPacket packet;
  *packet.mutable_tick() = tick;
  return packet.SerializeAsString();
}
std::string packet_bytes(const WheelOutput& output) {
  AgentPacket packet;
  *packet.mutable_output() = output;
  return packet.SerializeAsString();
}

// The same message written as a sender may write it and the library reads it: every
// field present (defaults too), the repeated ones unpacked, the fields in reverse order,
// scalars first written with another value, the inner messages in two pieces, and the body
// in two outer fields (the library merges repeated message fields).
std::string in_two_pieces(int field, const std::string& first, const std::string& second) {
  std::string out;
  put_bytes(&out, field, first);
  put_bytes(&out, field, second);
  return out;
}

std::string unusual_bytes(const ControlTick& t) {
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
    body += in_two_pieces(3, first, second);
  }
  put_double(&body, 2, t.sim_time_s());
  put_uint(&body, 1, t.tick());
  std::string tail;
  put_uint(&tail, 1, t.tick());
  return in_two_pieces(ServerPacket::kTickFieldNumber, body, tail);
}

std::string unusual_bytes(const WheelOutput& o) {
  std::string body;
  if (o.has_status()) {
    const AgentStatus& s = o.status();
    std::string first;
    put_uint(&first, 7, s.watchdog_braking() ? 1 : 0);
    if (s.has_capability()) {
      const Capability& c = s.capability();
      std::string cap_first;
      for (double m : c.achievable_motions()) put_double(&cap_first, 3, m);
      std::string cap_second;
      put_double(&cap_second, 2, 0.25);
      put_double(&cap_second, 2, c.speed_scale());
      put_uint(&cap_second, 1, c.omnidirectional() ? 1 : 0);
      first += in_two_pieces(6, cap_first, cap_second);
    }
    put_double(&first, 5, s.estimated_omega_radps());
    std::string second;
    put_double(&second, 4, s.estimated_vy_mps());
    put_double(&second, 3, s.estimated_vx_mps());
    put_double(&second, 2, s.slip_residual_mps());
    for (int h : s.wheel_health()) put_uint(&second, 1, static_cast<std::uint64_t>(h));
    body += in_two_pieces(5, first, second);
  }
  put_uint(&body, 4, o.dribbler_on() ? 1 : 0);
  put_double(&body, 3, o.kick_speed_mps());
  for (double v : o.voltage_v()) put_double(&body, 2, v);
  put_uint(&body, 1, 3);
  put_uint(&body, 1, o.tick());
  std::string tail;
  put_uint(&tail, 1, o.tick());
  return in_two_pieces(AgentPacket::kOutputFieldNumber, body, tail);
}

bool decode(const std::string& bytes, ServerPacket* packet) {
  return decode_control_tick_packet(bytes.data(), bytes.size(), packet);
}
bool decode(const std::string& bytes, AgentPacket* packet) {
  return decode_wheel_output_packet(bytes.data(), bytes.size(), packet);
}

template <class Packet>
Packet library_parse(const std::string& bytes, bool* ok) {
  Packet packet;
  *ok = packet.ParseFromString(bytes);
  return packet;
}

// Both readers, through the same checks.
template <class Packet>
class LinkDecode : public ::testing::Test {
 protected:
  static auto random_message(Random& random) {
    if constexpr (std::is_same_v<Packet, ServerPacket>) {
      return random.tick();
    } else {
      return random.output();
    }
  }
};
using Packets = ::testing::Types<ServerPacket, AgentPacket>;
TYPED_TEST_SUITE(LinkDecode, Packets);

TYPED_TEST(LinkDecode, ReadsTheLibrarysOwnEncodingAsTheLibraryDoes) {
  Random random(1);
  TypeParam reused;  // as the agent's and the server's, from datagram to datagram
  for (int i = 0; i < 20000; ++i) {
    const std::string bytes = packet_bytes(TestFixture::random_message(random));
    bool ok = false;
    const TypeParam expected = library_parse<TypeParam>(bytes, &ok);
    ASSERT_TRUE(ok);
    ASSERT_TRUE(decode(bytes, &reused)) << "message " << i;
    ASSERT_TRUE(same(reused, expected)) << "message " << i;
  }
}

TYPED_TEST(LinkDecode, ReadsUnpackedRepeatedFieldsRepeatsAndPiecesAsTheLibraryDoes) {
  Random random(2);
  TypeParam reused;
  for (int i = 0; i < 5000; ++i) {
    const std::string bytes = unusual_bytes(TestFixture::random_message(random));
    bool ok = false;
    const TypeParam expected = library_parse<TypeParam>(bytes, &ok);
    ASSERT_TRUE(ok);
    ASSERT_TRUE(decode(bytes, &reused)) << "message " << i;
    ASSERT_TRUE(same(reused, expected)) << "message " << i;
  }
}

// A length may be padded to five bytes (the most the library reads for a size): read as
// the library reads it. Six or more the library refuses, and so do the readers (the
// declining tests below; the server's fuzzer found a ten-byte one accepted).
TYPED_TEST(LinkDecode, ReadsALengthPaddedToFiveBytesAsTheLibraryDoes) {
  Random random(4);
  TypeParam reused;
  const int body_field = std::is_same_v<TypeParam, ServerPacket> ? static_cast<int>(ServerPacket::kTickFieldNumber)
                                                                  : static_cast<int>(AgentPacket::kOutputFieldNumber);
  for (int i = 0; i < 200; ++i) {
    const std::string body = TestFixture::random_message(random).SerializeAsString();
    for (int bytes = 1; bytes <= 5; ++bytes) {
      if (bytes == 1 && body.size() >= 0x80) continue;  // needs two
      const std::string packet = in_body_length_over(body_field, body, bytes);
      bool ok = false;
      const TypeParam expected = library_parse<TypeParam>(packet, &ok);
      ASSERT_TRUE(ok) << "message " << i << ", length in " << bytes << " bytes";
      ASSERT_TRUE(decode(packet, &reused)) << "message " << i << ", length in " << bytes << " bytes";
      ASSERT_TRUE(same(reused, expected)) << "message " << i << ", length in " << bytes << " bytes";
    }
  }
}

// Damaged datagrams: whenever a reader accepts one, the library reads it, and the same.
TYPED_TEST(LinkDecode, AcceptsADamagedDatagramOnlyAsTheLibraryReadsIt) {
  Random random(3);
  TypeParam reused;
  int accepted = 0;
  int declined = 0;
  for (int i = 0; i < 30000; ++i) {
    const auto message = TestFixture::random_message(random);
    std::string bytes = random.coin() ? packet_bytes(message) : unusual_bytes(message);
    for (int k = 1 + random.pick(3); k > 0 && !bytes.empty(); --k) {
      const auto at = static_cast<std::size_t>(random.pick(static_cast<int>(bytes.size())));
      switch (random.pick(3)) {
        case 0: bytes[at] = static_cast<char>(random.pick(256)); break;
        case 1: bytes.resize(at); break;
        default: bytes.insert(at, 1, static_cast<char>(random.pick(256))); break;
      }
    }
    if (!decode(bytes, &reused)) {
      ++declined;
      continue;
    }
    ++accepted;
    bool ok = false;
    const TypeParam expected = library_parse<TypeParam>(bytes, &ok);
    ASSERT_TRUE(ok) << "datagram " << i << " accepted, which the library rejects";
    ASSERT_TRUE(same(reused, expected)) << "datagram " << i;
  }
  // Both ways were taken (damage in a double's bytes leaves a valid message).
  EXPECT_GT(accepted, 1000);
  EXPECT_GT(declined, 1000);
}

TEST(LinkDecodeTick, ATickWithoutACommandLeavesNoneFromTheTickBefore) {
  ServerPacket reused;
  ControlTick with;
  with.mutable_command()->set_vx_mps(1.0);
  with.add_encoder_counts(5);
  ASSERT_TRUE(decode(packet_bytes(with), &reused));
  ASSERT_TRUE(reused.tick().has_command());
  ControlTick without;
  without.set_tick(2);
  ASSERT_TRUE(decode(packet_bytes(without), &reused));
  EXPECT_FALSE(reused.tick().has_command());
  EXPECT_EQ(reused.tick().encoder_counts_size(), 0);
  EXPECT_EQ(reused.tick().tick(), 2u);
}

TEST(LinkDecodeOutput, AnOutputWithoutAStatusOrCapabilityLeavesNoneFromTheOneBefore) {
  AgentPacket reused;
  WheelOutput full;
  full.add_voltage_v(3.0);
  full.mutable_status()->add_wheel_health(WHEEL_HEALTH_FAILED);
  full.mutable_status()->mutable_capability()->add_achievable_motions(1.0);
  ASSERT_TRUE(decode(packet_bytes(full), &reused));
  ASSERT_TRUE(reused.output().status().has_capability());
  WheelOutput no_capability;
  no_capability.mutable_status()->set_slip_residual_mps(0.5);
  ASSERT_TRUE(decode(packet_bytes(no_capability), &reused));
  ASSERT_TRUE(reused.output().has_status());
  EXPECT_FALSE(reused.output().status().has_capability());
  EXPECT_EQ(reused.output().status().wheel_health_size(), 0);
  EXPECT_EQ(reused.output().voltage_v_size(), 0);
  ASSERT_TRUE(decode(packet_bytes(full), &reused));
  WheelOutput no_status;
  no_status.set_tick(4);
  ASSERT_TRUE(decode(packet_bytes(no_status), &reused));
  EXPECT_FALSE(reused.output().has_status());
  EXPECT_EQ(reused.output().tick(), 4u);
}

struct Declined {
  const char* what;
  std::string bytes;
  bool library_reads_it;
};

std::string in_body(int packet_field, const std::string& body) {
  std::string p;
  put_bytes(&p, packet_field, body);
  return p;
}

std::string overlong_varint(int field) {  // an eleven-byte varint
  std::string s;
  put_tag(&s, field, 0);
  s.append(10, static_cast<char>(0x80));
  s.push_back(0);
  return s;
}

template <class Packet>
void expect_declined(const std::vector<Declined>& cases) {
  for (const Declined& c : cases) {
    Packet reused;
    EXPECT_FALSE(decode(c.bytes, &reused)) << c.what;
    bool ok = false;
    (void)library_parse<Packet>(c.bytes, &ok);
    EXPECT_EQ(ok, c.library_reads_it) << c.what;
  }
}

TEST(LinkDecodeTick, DeclinesWhatItDoesNotExpectAndTheLibraryStillDecides) {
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
  const std::string long_tag{static_cast<char>(0x88), 0, 1};  // field 1 in a two-byte tag
  ServerPacket welcome;
  welcome.mutable_welcome()->set_accepted(true);
  const int body = ServerPacket::kTickFieldNumber;
  expect_declined<ServerPacket>({
      {"an unknown field", in_body(body, unknown_field), true},
      {"a known field with another wire type", in_body(body, wrong_wire_type), true},
      {"a bool written as 2", in_body(body, bool_two), true},
      {"a tag of two bytes", in_body(body, long_tag), true},
      {"a varint of eleven bytes", in_body(body, overlong_varint(1)), false},
      {"the body's length in six bytes", in_body_length_over(body, tick.SerializeAsString(), 6), false},
      {"an empty body's length in ten bytes", in_body_length_over(body, std::string(), 10), false},
      {"a welcome", welcome.SerializeAsString(), true},
      {"no body", std::string(), true},
      {"a truncated tick", good.substr(0, good.size() - 1), false},
  });
}

TEST(LinkDecodeOutput, DeclinesWhatItDoesNotExpectAndTheLibraryStillDecides) {
  WheelOutput output;
  output.set_tick(9);
  output.add_voltage_v(1.0);
  output.mutable_status()->mutable_capability()->set_speed_scale(0.5);
  const std::string good = packet_bytes(output);
  std::string unknown_field = output.SerializeAsString();
  put_uint(&unknown_field, 6, 3);
  std::string enum_128;  // a wheel health of two bytes (an open enum keeps any value)
  put_uint(&enum_128, 1, 128);
  std::string negative_enum;
  put_uint(&negative_enum, 1, static_cast<std::uint64_t>(-1));
  std::string bool_two;
  put_uint(&bool_two, 4, 2);
  AgentPacket hello;
  hello.mutable_hello()->set_team("blue");
  const int body = AgentPacket::kOutputFieldNumber;
  expect_declined<AgentPacket>({
      {"an unknown field", in_body(body, unknown_field), true},
      {"a wheel health of two bytes", in_body(body, in_body(5, enum_128)), true},
      {"a negative wheel health", in_body(body, in_body(5, negative_enum)), true},
      {"a bool written as 2", in_body(body, bool_two), true},
      {"a varint of eleven bytes", in_body(body, overlong_varint(1)), false},
      {"the body's length in six bytes", in_body_length_over(body, output.SerializeAsString(), 6), false},
      {"an empty body's length in ten bytes", in_body_length_over(body, std::string(), 10), false},
      {"a hello", hello.SerializeAsString(), true},
      {"no body", std::string(), true},
      {"a truncated output", good.substr(0, good.size() - 1), false},
  });
}

TEST(LinkDecodeTick, AfterALibraryParseWithUnknownFieldsTheNextDecodeKeepsNone) {
  ControlTick tick;
  tick.set_tick(1);
  tick.mutable_command()->set_vx_mps(2.0);
  std::string command_with_unknown = tick.command().SerializeAsString();
  put_uint(&command_with_unknown, 9, 1);
  std::string with_unknown;
  put_uint(&with_unknown, 1, 1);
  put_bytes(&with_unknown, 3, command_with_unknown);
  put_uint(&with_unknown, 12, 4);
  std::string outer = in_body(ServerPacket::kTickFieldNumber, with_unknown);
  put_uint(&outer, 9, 1);  // and one in the packet itself
  ServerPacket reused;
  ASSERT_TRUE(reused.ParseFromString(outer));  // the caller's fallback
  ASSERT_FALSE(reused.GetReflection()->GetUnknownFields(reused).empty());
  const std::string plain = packet_bytes(tick);
  ASSERT_TRUE(decode(plain, &reused));
  bool ok = false;
  EXPECT_TRUE(same(reused, library_parse<ServerPacket>(plain, &ok)));
}

TEST(LinkDecodeOutput, AfterALibraryParseWithUnknownFieldsTheNextDecodeKeepsNone) {
  WheelOutput output;
  output.mutable_status()->mutable_capability()->set_speed_scale(1.0);
  std::string capability_with_unknown = output.status().capability().SerializeAsString();
  put_uint(&capability_with_unknown, 9, 1);
  std::string status_with_unknown;
  put_bytes(&status_with_unknown, 6, capability_with_unknown);
  put_uint(&status_with_unknown, 12, 1);
  AgentPacket reused;
  ASSERT_TRUE(reused.ParseFromString(in_body(AgentPacket::kOutputFieldNumber, in_body(5, status_with_unknown))));
  const std::string plain = packet_bytes(output);
  ASSERT_TRUE(decode(plain, &reused));
  bool ok = false;
  EXPECT_TRUE(same(reused, library_parse<AgentPacket>(plain, &ok)));
}

}  // namespace
}  // namespace omni::proto
