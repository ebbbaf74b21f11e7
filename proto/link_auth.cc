#include "proto/link_auth.hpp"

#include <sodium.h>

#include <cstring>

namespace omni::proto::link_auth {
namespace {

constexpr char kHelloContext[crypto_kdf_CONTEXTBYTES + 1] = "omniHELO";
static_assert(crypto_kdf_CONTEXTBYTES == 8);
static_assert(crypto_shorthash_siphashx24_BYTES == kTagBytes);
static_assert(2 * crypto_shorthash_siphashx24_KEYBYTES == kKeyBytes);
static_assert(crypto_auth_KEYBYTES == kKeyBytes && crypto_kdf_KEYBYTES == kKeyBytes);

void put_u32(std::uint32_t value, unsigned char* out) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<unsigned char>(value >> (8 * i));
}
void put_u64(std::uint64_t value, unsigned char* out) {
  for (int i = 0; i < 8; ++i) out[i] = static_cast<unsigned char>(value >> (8 * i));
}
std::uint32_t get_u32(const unsigned char* in) {
  std::uint32_t value = 0;
  for (int i = 3; i >= 0; --i) value = (value << 8) | in[i];
  return value;
}
std::uint64_t get_u64(const unsigned char* in) {
  std::uint64_t value = 0;
  for (int i = 7; i >= 0; --i) value = (value << 8) | in[i];
  return value;
}

// The bytes a Hello's MAC covers: a fixed label, then each field with its length.
std::string hello_message(const Hello& hello) {
  std::string message = "omniteam hello 2";
  unsigned char number[4];
  put_u32(static_cast<std::uint32_t>(hello.team().size()), number);
  message.append(reinterpret_cast<const char*>(number), 4);
  message += hello.team();
  put_u32(hello.robot_number(), number);
  message.append(reinterpret_cast<const char*>(number), 4);
  put_u32(hello.protocol_version(), number);
  message.append(reinterpret_cast<const char*>(number), 4);
  message += hello.agent_nonce();
  return message;
}

Key hello_key(const Key& master) {
  Key key{};
  crypto_kdf_derive_from_key(key.data(), key.size(), 1, kHelloContext, master.data());
  return key;
}

// A direction's half of the session key: agent to server the first 16 bytes, server to
// agent the last 16 (BLAKE2b's output is uniform, so the halves are independent keys).
const unsigned char* direction_key(const Key& key, Direction direction) {
  return key.data() + (direction == Direction::agent_to_server ? 0 : crypto_shorthash_siphashx24_KEYBYTES);
}

// The tag over the payload and the trailer's session id and sequence (`covered` bytes).
void make_tag(const Key& key, Direction direction, const unsigned char* bytes, std::size_t covered, unsigned char* tag) {
  crypto_shorthash_siphashx24(tag, bytes, covered, direction_key(key, direction));
}

}  // namespace

bool initialise() {
  static const bool ok = sodium_init() >= 0;
  return ok;
}

Key master_key(std::string_view token) {
  Key key{};
  crypto_generichash(key.data(), key.size(), reinterpret_cast<const unsigned char*>(token.data()), token.size(), nullptr, 0);
  return key;
}

std::string random_nonce() {
  std::string nonce(kNonceBytes, '\0');
  randombytes_buf(nonce.data(), nonce.size());
  return nonce;
}

std::uint32_t random_session_id() {
  std::uint32_t id = 0;
  while (id == 0) id = randombytes_random();
  return id;
}

std::string random_token() {
  unsigned char bytes[16];
  randombytes_buf(bytes, sizeof bytes);
  char hex[2 * sizeof bytes + 1];
  sodium_bin2hex(hex, sizeof hex, bytes, sizeof bytes);
  return hex;
}

void sign_hello(const Key& master, Hello* hello) {
  const std::string message = hello_message(*hello);
  const Key key = hello_key(master);
  unsigned char mac[crypto_auth_BYTES];
  crypto_auth(mac, reinterpret_cast<const unsigned char*>(message.data()), message.size(), key.data());
  hello->set_mac(mac, sizeof mac);
}

bool hello_is_authentic(const Key& master, const Hello& hello) {
  if (hello.mac().size() != crypto_auth_BYTES || hello.agent_nonce().size() != kNonceBytes) return false;
  const std::string message = hello_message(hello);
  const Key key = hello_key(master);
  return crypto_auth_verify(reinterpret_cast<const unsigned char*>(hello.mac().data()),
                            reinterpret_cast<const unsigned char*>(message.data()), message.size(), key.data()) == 0;
}

Key session_key(const Key& master, const std::string& agent_nonce, const std::string& server_nonce,
                std::uint32_t session_id, const std::string& team, std::uint32_t robot_number) {
  std::string message = "omniteam session 3";
  message += agent_nonce;
  message += server_nonce;
  unsigned char number[4];
  put_u32(session_id, number);
  message.append(reinterpret_cast<const char*>(number), 4);
  put_u32(static_cast<std::uint32_t>(team.size()), number);
  message.append(reinterpret_cast<const char*>(number), 4);
  message += team;
  put_u32(robot_number, number);
  message.append(reinterpret_cast<const char*>(number), 4);
  Key key{};
  crypto_generichash(key.data(), key.size(), reinterpret_cast<const unsigned char*>(message.data()), message.size(),
                     master.data(), master.size());
  return key;
}

void seal(const Key& key, Direction direction, std::uint32_t session_id, std::uint64_t sequence, std::string* datagram) {
  const std::size_t payload = datagram->size();
  datagram->resize(payload + kTrailerBytes);
  auto* bytes = reinterpret_cast<unsigned char*>(datagram->data());
  put_u32(session_id, bytes + payload);
  put_u64(sequence, bytes + payload + 4);
  make_tag(key, direction, bytes, payload + 12, bytes + payload + 12);
}

std::uint32_t trailer_session_id(const char* data, std::size_t size) {
  if (size < kTrailerBytes) return 0;
  return get_u32(reinterpret_cast<const unsigned char*>(data) + size - kTrailerBytes);
}

std::uint64_t trailer_sequence(const char* data, std::size_t size) {
  if (size < kTrailerBytes) return 0;
  return get_u64(reinterpret_cast<const unsigned char*>(data) + size - kTrailerBytes + 4);
}

bool ReplayWindow::accept(std::uint64_t sequence) {
  if (sequence == 0) return false;
  if (sequence > newest_) {
    const std::uint64_t shift = sequence - newest_;
    seen_ = shift >= kSize ? 0 : seen_ << shift;
    seen_ |= 1;
    newest_ = sequence;
    return true;
  }
  const std::uint64_t age = newest_ - sequence;
  if (age >= kSize) return false;
  const std::uint64_t bit = std::uint64_t{1} << age;
  if ((seen_ & bit) != 0) return false;
  seen_ |= bit;
  return true;
}

bool open(const Key& key, Direction direction, std::uint32_t session_id, const char* data, std::size_t size,
          std::uint64_t* sequence, std::size_t* payload_size) {
  if (size < kTrailerBytes) return false;
  const auto* bytes = reinterpret_cast<const unsigned char*>(data);
  const std::size_t payload = size - kTrailerBytes;
  if (get_u32(bytes + payload) != session_id) return false;
  const std::uint64_t seq = get_u64(bytes + payload + 4);
  unsigned char tag[kTagBytes];
  make_tag(key, direction, bytes, payload + 12, tag);
  if (crypto_verify_16(tag, bytes + payload + 12) != 0) return false;
  *sequence = seq;
  *payload_size = payload;
  return true;
}

}  // namespace omni::proto::link_auth
