#include "proto/control_tick_decode.hpp"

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
  Reader(const char* begin, const char* end) : p_(reinterpret_cast<const unsigned char*>(begin)),
                                               end_(reinterpret_cast<const unsigned char*>(end)) {}

  bool done() const { return p_ == end_; }

  // A tag of one byte (fields 1 … 15); anything longer is not one of ours.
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

  // A bool as the encoder writes it: one byte, 0 or 1 (others go to the library).
  bool boolean(bool* value) {
    if (p_ == end_ || *p_ > 1) return false;
    *value = *p_++ != 0;
    return true;
  }

  bool length(Reader* inner) {
    std::uint64_t n = 0;
    if (!varint(&n) || n > static_cast<std::uint64_t>(end_ - p_)) return false;
    *inner = Reader(reinterpret_cast<const char*>(p_), reinterpret_cast<const char*>(p_ + n));
    p_ += n;
    return true;
  }

 private:
  const unsigned char* p_;
  const unsigned char* end_;
};

bool decode_command(Reader r, VelocityCommand* c) {
  while (!r.done()) {
    std::uint32_t field = 0;
    std::uint32_t type = 0;
    if (!r.tag(&field, &type)) return false;
    double d = 0;
    std::uint64_t u = 0;
    bool b = false;
    switch (field) {
      case 1: if (type != kFixed64 || !r.fixed64(&d)) return false; c->set_vx_mps(d); break;
      case 2: if (type != kFixed64 || !r.fixed64(&d)) return false; c->set_vy_mps(d); break;
      case 3: if (type != kFixed64 || !r.fixed64(&d)) return false; c->set_omega_radps(d); break;
      case 4: if (type != kFixed64 || !r.fixed64(&d)) return false; c->set_kick_speed_mps(d); break;
      case 5: if (type != kVarint || !r.boolean(&b)) return false; c->set_dribbler_on(b); break;
      case 6: if (type != kVarint || !r.varint(&u)) return false; c->set_issued_tick(u); break;
      default: return false;
    }
  }
  return true;
}

std::int64_t zigzag(std::uint64_t u) { return static_cast<std::int64_t>(u >> 1) ^ -static_cast<std::int64_t>(u & 1); }

bool decode_tick(Reader r, ControlTick* t, VelocityCommand** spare) {
  while (!r.done()) {
    std::uint32_t field = 0;
    std::uint32_t type = 0;
    if (!r.tag(&field, &type)) return false;
    double d = 0;
    std::uint64_t u = 0;
    bool b = false;
    switch (field) {
      case 1: if (type != kVarint || !r.varint(&u)) return false; t->set_tick(u); break;
      case 2: if (type != kFixed64 || !r.fixed64(&d)) return false; t->set_sim_time_s(d); break;
      case 3: {
        Reader inner(nullptr, nullptr);
        if (type != kLengthDelimited || !r.length(&inner)) return false;
        if (*spare != nullptr) {  // the cleared command of the last tick, instead of a new one
          t->set_allocated_command(*spare);
          *spare = nullptr;
        }
        if (!decode_command(inner, t->mutable_command())) return false;
        break;
      }
      case 4:
        if (type == kVarint) {
          if (!r.varint(&u)) return false;
          t->add_encoder_counts(zigzag(u));
        } else if (type == kLengthDelimited) {
          Reader inner(nullptr, nullptr);
          if (!r.length(&inner)) return false;
          while (!inner.done()) {
            if (!inner.varint(&u)) return false;
            t->add_encoder_counts(zigzag(u));
          }
        } else {
          return false;
        }
        break;
      case 5:
        if (type == kFixed64) {
          if (!r.fixed64(&d)) return false;
          t->add_motor_current_a(d);
        } else if (type == kLengthDelimited) {
          Reader inner(nullptr, nullptr);
          if (!r.length(&inner)) return false;
          while (!inner.done()) {
            if (!inner.fixed64(&d)) return false;
            t->add_motor_current_a(d);
          }
        } else {
          return false;
        }
        break;
      case 6: if (type != kFixed64 || !r.fixed64(&d)) return false; t->set_gyro_radps(d); break;
      case 7: if (type != kVarint || !r.boolean(&b)) return false; t->set_ball_in_dribbler(b); break;
      case 8: if (type != kVarint || !r.varint(&u)) return false; t->set_applied_output_tick_plus_one(u); break;
      case 9: if (type != kFixed64 || !r.fixed64(&d)) return false; t->set_accelerometer_x_mps2(d); break;
      case 10: if (type != kFixed64 || !r.fixed64(&d)) return false; t->set_accelerometer_y_mps2(d); break;
      default: return false;
    }
  }
  return true;
}

}  // namespace

bool decode_control_tick_packet(const char* data, std::size_t size, ServerPacket* packet) {
  // Fields the library kept from an earlier datagram it parsed, unknown to this schema.
  if (!packet->GetReflection()->GetUnknownFields(*packet).empty()) packet->Clear();
  ControlTick* t = packet->mutable_tick();
  // What ParseFromArray's Clear() would leave, without freeing the command: it is kept
  // aside, cleared, and put back when the datagram has one.
  VelocityCommand* spare = t->has_command() ? t->release_command() : nullptr;
  if (spare != nullptr) spare->Clear();
  t->Clear();
  Reader r(data, data + size);
  bool any = false;
  bool ok = true;
  while (ok && !r.done()) {
    std::uint32_t field = 0;
    std::uint32_t type = 0;
    Reader inner(nullptr, nullptr);
    ok = r.tag(&field, &type) && field == 2 && type == kLengthDelimited && r.length(&inner) &&
         decode_tick(inner, t, &spare);
    any = true;
  }
  delete spare;  // this datagram had no command: none, as the library leaves it
  return ok && any;
}

}  // namespace omni::proto
