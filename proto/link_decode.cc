#include "proto/link_decode.hpp"

#include <cstdint>
#include <cstring>

namespace omni::proto {
namespace {

// The wire types of the encoding (protobuf's "Encoding" page).
constexpr std::uint32_t kVarint = 0;
constexpr std::uint32_t kFixed64 = 1;
constexpr std::uint32_t kLengthDelimited = 2;

class Reader {
 public:
  Reader() = default;
  Reader(const char* begin, std::size_t size)
      : p_(reinterpret_cast<const unsigned char*>(begin)), end_(p_ + size) {}

  bool done() const { return p_ == end_; }

  // A field's tag of one byte (fields 1 … 15); anything longer is not one of ours.
  bool tag(std::uint32_t* field, std::uint32_t* wire_type) {
    if (p_ == end_ || *p_ >= 0x80) return false;
    *field = *p_ >> 3;
    *wire_type = *p_ & 7u;
    ++p_;
    return *field != 0;
  }

  // A varint of at most ten bytes whose tenth holds only the 64th bit.
  bool varint(std::uint64_t* value) {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 70; shift += 7) {
      if (p_ == end_) return false;
      const unsigned char byte = *p_++;
      if (shift == 63 && byte > 1) return false;
      v |= static_cast<std::uint64_t>(byte & 0x7f) << shift;
      if (byte < 0x80) {
        *value = v;
        return true;
      }
    }
    return false;
  }

  bool fixed64(double* value) {
    if (end_ - p_ < 8) return false;
    std::memcpy(value, p_, 8);  // little-endian on the wire, as on x86-64
    p_ += 8;
    return true;
  }

  // A bool or a small enum value as encoders write them: one byte below `limit`.
  bool small(unsigned limit, int* value) {
    if (p_ == end_ || *p_ >= limit) return false;
    *value = *p_++;
    return true;
  }
  bool boolean(bool* value) {
    int v = 0;
    if (!small(2, &v)) return false;
    *value = v != 0;
    return true;
  }

  // A length-delimited field's length as the library reads one (a size, not a value): a
  // varint of at most five bytes — a longer one, even of a small number, the library
  // refuses, so this reader must too.
  bool length(Reader* inner) {
    std::uint64_t n = 0;
    for (int shift = 0;; shift += 7) {
      if (shift == 35 || p_ == end_) return false;
      const unsigned char byte = *p_++;
      n |= static_cast<std::uint64_t>(byte & 0x7f) << shift;
      if (byte < 0x80) break;
    }
    if (n > static_cast<std::uint64_t>(end_ - p_)) return false;
    *inner = Reader(reinterpret_cast<const char*>(p_), static_cast<std::size_t>(n));
    p_ += n;
    return true;
  }

  // A repeated field of fixed64 doubles, packed or one element.
  template <class Add>
  bool doubles(std::uint32_t wire_type, Add add) {
    double d = 0;
    if (wire_type == kFixed64) {
      if (!fixed64(&d)) return false;
      add(d);
      return true;
    }
    Reader inner;
    if (wire_type != kLengthDelimited || !length(&inner)) return false;
    while (!inner.done()) {
      if (!inner.fixed64(&d)) return false;
      add(d);
    }
    return true;
  }

 private:
  const unsigned char* p_ = nullptr;
  const unsigned char* end_ = nullptr;
};

// A singular message field filled in place. The library's parse clears the packet first,
// which frees each such part, then allocates it again when the datagram has it. Instead
// the part the packet held is kept aside (released from its owner before the owner is
// cleared), cleared, and put back when the datagram has the field; when it has not, it is
// freed, and the owner is left without it — as the library leaves it.
template <class Message>
class Kept {
 public:
  explicit Kept(Message* released) : message_(released) {
    if (message_ != nullptr) message_->Clear();
  }
  Kept(const Kept&) = delete;
  Kept& operator=(const Kept&) = delete;
  ~Kept() { delete message_; }

  // Gives the kept part to its owner (through its set_allocated_… setter), once.
  template <class SetAllocated>
  void restore(SetAllocated set_allocated) {
    if (message_ == nullptr) return;
    set_allocated(message_);
    message_ = nullptr;
  }

 private:
  Message* message_;
};

// A loop over one message's fields: `field(number, wire_type)` reads each or declines.
template <class Field>
bool for_each_field(Reader r, Field field) {
  while (!r.done()) {
    std::uint32_t number = 0;
    std::uint32_t type = 0;
    if (!r.tag(&number, &type) || !field(r, number, type)) return false;
  }
  return true;
}

std::int64_t zigzag(std::uint64_t u) { return static_cast<std::int64_t>(u >> 1) ^ -static_cast<std::int64_t>(u & 1); }

// ---- ControlTick ------------------------------------------------------------------------

// Each field's case reads its value and sets it (`(set, true)`: the setter's call, then
// true), or returns false to decline the datagram.
bool decode_command(Reader body, VelocityCommand* c) {
  return for_each_field(body, [c](Reader& r, std::uint32_t number, std::uint32_t type) {
    double d = 0;
    std::uint64_t u = 0;
    bool b = false;
    switch (number) {
      case 1: return type == kFixed64 && r.fixed64(&d) && (c->set_vx_mps(d), true);
      case 2: return type == kFixed64 && r.fixed64(&d) && (c->set_vy_mps(d), true);
      case 3: return type == kFixed64 && r.fixed64(&d) && (c->set_omega_radps(d), true);
      case 4: return type == kFixed64 && r.fixed64(&d) && (c->set_kick_speed_mps(d), true);
      case 5: return type == kVarint && r.boolean(&b) && (c->set_dribbler_on(b), true);
      case 6: return type == kVarint && r.varint(&u) && (c->set_issued_tick(u), true);
      default: return false;
    }
  });
}

bool decode_tick(Reader body, ControlTick* t, Kept<VelocityCommand>* command) {
  return for_each_field(body, [t, command](Reader& r, std::uint32_t number, std::uint32_t type) {
    double d = 0;
    std::uint64_t u = 0;
    bool b = false;
    Reader inner;
    switch (number) {
      case 1: return type == kVarint && r.varint(&u) && (t->set_tick(u), true);
      case 2: return type == kFixed64 && r.fixed64(&d) && (t->set_sim_time_s(d), true);
      case 3:
        if (type != kLengthDelimited || !r.length(&inner)) return false;
        command->restore([t](VelocityCommand* c) { t->set_allocated_command(c); });
        return decode_command(inner, t->mutable_command());
      case 4:  // sint64, packed or one element
        if (type == kVarint) return r.varint(&u) && (t->add_encoder_counts(zigzag(u)), true);
        if (type != kLengthDelimited || !r.length(&inner)) return false;
        while (!inner.done()) {
          if (!inner.varint(&u)) return false;
          t->add_encoder_counts(zigzag(u));
        }
        return true;
      case 5: return r.doubles(type, [t](double a) { t->add_motor_current_a(a); });
      case 6: return type == kFixed64 && r.fixed64(&d) && (t->set_gyro_radps(d), true);
      case 7: return type == kVarint && r.boolean(&b) && (t->set_ball_in_dribbler(b), true);
      case 8: return type == kVarint && r.varint(&u) && (t->set_applied_output_tick_plus_one(u), true);
      case 9: return type == kFixed64 && r.fixed64(&d) && (t->set_accelerometer_x_mps2(d), true);
      case 10: return type == kFixed64 && r.fixed64(&d) && (t->set_accelerometer_y_mps2(d), true);
      default: return false;
    }
  });
}

// ---- WheelOutput ------------------------------------------------------------------------

bool decode_capability(Reader body, Capability* c) {
  return for_each_field(body, [c](Reader& r, std::uint32_t number, std::uint32_t type) {
    double d = 0;
    bool b = false;
    switch (number) {
      case 1: return type == kVarint && r.boolean(&b) && (c->set_omnidirectional(b), true);
      case 2: return type == kFixed64 && r.fixed64(&d) && (c->set_speed_scale(d), true);
      case 3: return r.doubles(type, [c](double m) { c->add_achievable_motions(m); });
      default: return false;
    }
  });
}

bool decode_status(Reader body, AgentStatus* s, Kept<Capability>* capability) {
  return for_each_field(body, [s, capability](Reader& r, std::uint32_t number, std::uint32_t type) {
    double d = 0;
    bool b = false;
    int e = 0;
    Reader inner;
    switch (number) {
      case 1:  // an enum, packed or one element; values of one byte (the schema's are 0 … 3)
        if (type == kVarint) return r.small(0x80, &e) && (s->add_wheel_health(static_cast<WheelHealth>(e)), true);
        if (type != kLengthDelimited || !r.length(&inner)) return false;
        while (!inner.done()) {
          if (!inner.small(0x80, &e)) return false;
          s->add_wheel_health(static_cast<WheelHealth>(e));
        }
        return true;
      case 2: return type == kFixed64 && r.fixed64(&d) && (s->set_slip_residual_mps(d), true);
      case 3: return type == kFixed64 && r.fixed64(&d) && (s->set_estimated_vx_mps(d), true);
      case 4: return type == kFixed64 && r.fixed64(&d) && (s->set_estimated_vy_mps(d), true);
      case 5: return type == kFixed64 && r.fixed64(&d) && (s->set_estimated_omega_radps(d), true);
      case 6:
        if (type != kLengthDelimited || !r.length(&inner)) return false;
        capability->restore([s](Capability* c) { s->set_allocated_capability(c); });
        return decode_capability(inner, s->mutable_capability());
      case 7: return type == kVarint && r.boolean(&b) && (s->set_watchdog_braking(b), true);
      default: return false;
    }
  });
}

bool decode_output(Reader body, WheelOutput* o, Kept<AgentStatus>* status, Kept<Capability>* capability) {
  return for_each_field(body, [o, status, capability](Reader& r, std::uint32_t number, std::uint32_t type) {
    double d = 0;
    std::uint64_t u = 0;
    bool b = false;
    Reader inner;
    switch (number) {
      case 1: return type == kVarint && r.varint(&u) && (o->set_tick(u), true);
      case 2: return r.doubles(type, [o](double v) { o->add_voltage_v(v); });
      case 3: return type == kFixed64 && r.fixed64(&d) && (o->set_kick_speed_mps(d), true);
      case 4: return type == kVarint && r.boolean(&b) && (o->set_dribbler_on(b), true);
      case 5:
        if (type != kLengthDelimited || !r.length(&inner)) return false;
        status->restore([o](AgentStatus* s) { o->set_allocated_status(s); });
        return decode_status(inner, o->mutable_status(), capability);
      default: return false;
    }
  });
}

// The packet's body: one or more length-delimited fields `number` (the library merges
// repeats), nothing else.
template <class Body>
bool decode_body(const char* data, std::size_t size, std::uint32_t body_number, Body body) {
  bool any = false;
  const bool ok = for_each_field(Reader(data, size), [&](Reader& r, std::uint32_t number, std::uint32_t type) {
    Reader inner;
    any = true;
    return number == body_number && type == kLengthDelimited && r.length(&inner) && body(inner);
  });
  return ok && any;
}

}  // namespace

bool decode_control_tick_packet(const char* data, std::size_t size, ServerPacket* packet) {
  // Fields the library kept from an earlier datagram it parsed, unknown to this schema.
  // (The reflection looked up once: asking the message each tick goes through the
  // descriptor table's call_once.)
  static const google::protobuf::Reflection* const reflection = ServerPacket::GetReflection();
  if (!reflection->GetUnknownFields(*packet).empty()) packet->Clear();
  ControlTick* t = packet->mutable_tick();
  Kept<VelocityCommand> command(t->has_command() ? t->release_command() : nullptr);
  t->Clear();
  return decode_body(data, size, ServerPacket::kTickFieldNumber,
                     [&](Reader body) { return decode_tick(body, t, &command); });
}

bool decode_wheel_output_packet(const char* data, std::size_t size, AgentPacket* packet) {
  static const google::protobuf::Reflection* const reflection = AgentPacket::GetReflection();
  if (!reflection->GetUnknownFields(*packet).empty()) packet->Clear();
  WheelOutput* o = packet->mutable_output();
  AgentStatus* held_status = o->has_status() ? o->release_status() : nullptr;
  // The capability leaves the status before the status is cleared (which would free it).
  Kept<Capability> capability(held_status != nullptr && held_status->has_capability()
                                  ? held_status->release_capability()
                                  : nullptr);
  Kept<AgentStatus> status(held_status);
  o->Clear();
  return decode_body(data, size, AgentPacket::kOutputFieldNumber,
                     [&](Reader body) { return decode_output(body, o, &status, &capability); });
}

}  // namespace omni::proto
