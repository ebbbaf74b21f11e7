#pragma once
// Authentication of the agent link (issue #10, defect 3): datagrams are authenticated, not
// endpoints. libsodium does the cryptography; nothing here is hand-written crypto.
//
//   master key   = BLAKE2b-256(match token)                       (crypto_generichash)
//   hello key    = crypto_kdf_derive_from_key(master, 1, "omniHELO")
//   Hello.mac    = HMAC-SHA-512-256(hello key, "omniteam hello 2" | team | robot | version | agent nonce)
//   session key  = BLAKE2b-256 keyed by master over
//                  "omniteam session 3" | agent nonce | server nonce | session id | team | robot
//   tag          = SipHash-2-4 with 128-bit output (crypto_shorthash_siphashx24), keyed by
//                  the session key's first 16 bytes agent → server, its last 16 server → agent,
//                  over payload | session id | sequence
//
// The token never travels. Every datagram after the Hello — the Welcome included — is
// `payload | trailer`, the trailer being session id (u32 LE), sequence (u64 LE) and the
// 16-byte tag. SipHash is a keyed pseudorandom function made for short inputs, so a MAC;
// protocol 2 used ChaCha20-Poly1305 with an empty message instead, which costs a ChaCha20
// block per datagram for its one-time Poly1305 key (0.29–0.30 µs a datagram against 0.07 µs warm;
// cold, in agents woken once a tick, the 22-agent link ran 7 % faster with SipHash, issue #16). Nothing
// is encrypted: the link carries commands and sensor readings, not secrets. Each side
// sends strictly increasing sequence numbers; the receiver takes each sequence number at
// most once, within a window of the newest 64 (ReplayWindow), so a datagram the network
// delayed past a newer one still counts while a replayed or duplicated one never does.
// MAC and tag comparisons are constant-time (libsodium's verify functions).

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "proto/agent_link.pb.h"

namespace omni::proto::link_auth {

inline constexpr std::size_t kKeyBytes = 32;
inline constexpr std::size_t kNonceBytes = 16;
inline constexpr std::size_t kTagBytes = 16;
inline constexpr std::size_t kTrailerBytes = 4 + 8 + kTagBytes;

using Key = std::array<unsigned char, kKeyBytes>;

enum class Direction : std::uint32_t { agent_to_server = 1, server_to_agent = 2 };

/// Initialises libsodium (once; thread-safe). False if it cannot (no entropy source).
bool initialise();

/// The master key of a match token.
Key master_key(std::string_view token);
/// kNonceBytes random bytes (libsodium's CSPRNG).
std::string random_nonce();
/// A random session id, never 0.
std::uint32_t random_session_id();
/// A random 128-bit token as 32 hex digits, for launchers.
std::string random_token();

/// Sets hello.mac for the other fields (team, robot number, version, agent nonce).
void sign_hello(const Key& master, Hello* hello);
/// True if hello.mac proves knowledge of the master key (constant-time).
bool hello_is_authentic(const Key& master, const Hello& hello);

/// The session key for one registration.
Key session_key(const Key& master, const std::string& agent_nonce, const std::string& server_nonce,
                std::uint32_t session_id, const std::string& team, std::uint32_t robot_number);

/// Appends the trailer for `session_id` and `sequence` to the payload already in *datagram.
/// Tick-safe: no allocation once *datagram has room for the trailer.
void seal(const Key& key, Direction direction, std::uint32_t session_id, std::uint64_t sequence, std::string* datagram);

/// The session id in a datagram's trailer (0 if it is too short to have one).
std::uint32_t trailer_session_id(const char* data, std::size_t size);

/// The sequence number in a datagram's trailer, unauthenticated (0 if too short).
std::uint64_t trailer_sequence(const char* data, std::size_t size);

/// Which sequence numbers a receiver has taken: any newer than the newest, or one of the
/// 64 before it not taken yet (like IPsec's and DTLS's anti-replay windows).
class ReplayWindow {
 public:
  static constexpr std::uint64_t kSize = 64;
  /// True, and marks it taken, if `sequence` (> 0) is new; false for a repeat or one too old.
  bool accept(std::uint64_t sequence);
  std::uint64_t newest() const { return newest_; }

 private:
  std::uint64_t newest_ = 0;
  std::uint64_t seen_ = 0;  // bit i: newest_ − i was taken
};

/// True if the datagram's trailer authenticates it for `key`, `direction` and
/// `session_id`; then *sequence is its sequence number and *payload_size the length of
/// the payload before the trailer. Constant-time in the tag. Tick-safe.
bool open(const Key& key, Direction direction, std::uint32_t session_id, const char* data, std::size_t size,
          std::uint64_t* sequence, std::size_t* payload_size);

}  // namespace omni::proto::link_auth
