#pragma once
// The server's end of the agent link over UDP: registration, one ControlTick out and one
// WheelOutput back per robot per control period, in either clock:
//   lockstep: send tick k to all, wait for every answer to k (up to a deadline), then step;
//   realtime: take in the answers that came since tick k − 1, apply each robot's newest,
//   send tick k to all, never wait (the answer to tick k drives the robot from tick k + 1).
// Nothing a peer sends can crash or stall it: every datagram is bounded, parsed and
// checked; bad ones are counted and dropped. Datagrams are authenticated, not endpoints
// (proto/link_auth.hpp): a Hello proves the match token with a MAC, registration gives
// the agent a session key, and every later datagram carries its session id, a sequence
// number and a tag; anything else is dropped and counted.
//
// Sends and receives are batched with sendmmsg/recvmmsg on the socket's descriptor (Asio
// has no batched calls): with many agents, system calls are the cost.

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include <netinet/in.h>

#include "proto/link_auth.hpp"
#include "server/runtime/agent_link.hpp"
#include "server/runtime/clock_driver.hpp"

namespace omni::server {

/// Faults injected on the tick traffic (ticks out, answers in) by the hub itself, seeded:
/// for tests and robustness studies of a lossy radio. Off by default. Registration and
/// the match-over message are not touched.
struct LinkChaos {
  double loss = 0.0;         ///< probability a datagram is dropped, each direction
  double duplicate = 0.0;    ///< probability a datagram is delivered twice
  double delay_max_s = 0.0;  ///< answers are held a uniform 0 … this long (so they reorder)
  std::uint64_t seed = 1;
  bool enabled() const { return loss > 0.0 || duplicate > 0.0 || delay_max_s > 0.0; }
};

/// "loss=0.1,duplicate=0.05,delay-ms=3,seed=7" (any subset, any order). Errors name the
/// part that is wrong: probabilities in [0, 0.9], a delay of at most 100 ms.
Result<LinkChaos> parse_link_chaos(const std::string& text);

struct HubConfig {
  std::string bind_address = "127.0.0.1";
  std::uint16_t port = 0;  ///< 0: any free port (see AgentHub::port())
  std::string token;       ///< agents must present it in their Hello
  /// The clock and how a lockstep tick waits for its answers (deadline, missed-in-a-row,
  /// slow answers, retransmission, spinning): server/runtime/clock_driver.hpp.
  ClockPolicy clock;
  LinkChaos chaos;
  bool record_latency = false;  ///< keep every answer's round-trip time (benchmarks)
};

/// One robot of the match, as agents name it.
struct RobotSlot {
  std::string team;  ///< "blue" / "yellow"
  int number = 0;
  proto::Welcome welcome;  ///< what an accepted agent gets
};

/// Per-robot link counters. Every dropped datagram is counted exactly once. The agent
/// numbers its datagrams 1, 2, 3, …, so what it sent is accounted for:
///   sequence_high = authentic + chaos_dropped_in + lost on the way
///   replayed      = chaos_duplicated_in + repeats by anyone else
struct RobotLinkCounters {
  std::uint64_t registrations = 0;   ///< agents accepted for this robot (a second one after a release: a rejoin)
  std::uint64_t sent = 0;            ///< ticks sent to the agent (retransmissions included)
  std::uint64_t retransmitted = 0;   ///< of them, repeats of a tick not answered yet
  std::uint64_t authentic = 0;       ///< datagrams its session key authenticated, each sequence number once
  std::uint64_t sequence_high = 0;   ///< the newest sequence number seen from the agent
  std::uint64_t chaos_dropped_out = 0;     ///< LinkChaos: ticks not sent
  std::uint64_t chaos_duplicated_out = 0;  ///< LinkChaos: ticks sent twice
  std::uint64_t chaos_dropped_in = 0;      ///< LinkChaos: answers dropped on arrival
  std::uint64_t chaos_duplicated_in = 0;   ///< LinkChaos: answers handled twice
  std::uint64_t chaos_delayed_in = 0;      ///< LinkChaos: answers held back
  std::uint64_t answered = 0;   ///< answers used
  std::uint64_t missing = 0;    ///< lockstep: no answer by the deadline
  std::uint64_t late = 0;       ///< an answer to an earlier tick (lockstep: after its deadline)
  std::uint64_t duplicate = 0;  ///< a second answer to the same tick
  std::uint64_t stale = 0;      ///< realtime: older than an answer already used; or from the future
  std::uint64_t malformed = 0;  ///< authentic, but not a valid answer
  std::uint64_t replayed = 0;   ///< authentic, but its sequence number is not newer than the last
  std::uint64_t held = 0;       ///< lockstep held from outside: the last tick sent again to keep the agent alive
};

/// Counters of datagrams that belong to no robot.
struct HubCounters {
  std::uint64_t unregistered = 0;  ///< an answer outside any authenticated session
  std::uint64_t forged = 0;        ///< names a live session, but its tag does not authenticate it
  std::uint64_t malformed = 0;     ///< unparseable, outside any session
  std::uint64_t oversized = 0;     ///< larger than kMaxDatagramBytes
  std::uint64_t refused = 0;       ///< Hellos refused (token, version, unknown or taken robot)
};

inline constexpr std::size_t kMaxDatagramBytes = 1400;

class AgentHub final : public AgentLink {
 public:
  /// Binds the socket. Errors: bad address, port in use, no token.
  static Result<AgentHub> create(const HubConfig& config, std::vector<RobotSlot> robots);
  AgentHub(AgentHub&& other) noexcept;
  AgentHub& operator=(AgentHub&&) = delete;
  ~AgentHub() override;

  std::uint16_t port() const { return port_; }
  /// Answers Hellos until every robot has an agent, or timeout_s passes (error naming the
  /// robots still without one), or stop is set. `registered` (if set) hears of each robot
  /// with an agent once per call, as its agent registers (first those that had one already).
  Status wait_for_agents(double timeout_s, const volatile bool* stop = nullptr, const RegisteredNotice& registered = {});
  void exchange(std::span<const proto::ControlTick> ticks, std::span<proto::WheelOutput> outputs,
                std::span<bool> received) override;
  /// Lockstep: per robot, why the hub stopped waiting for its agent ("" while it waits).
  std::span<const std::string> given_up() const { return given_up_; }
  std::span<const std::string> given_up_at(std::uint64_t tick) override {
    (void)tick;
    return given_up_;
  }
  void keep_alive() override;
  /// Tells every registered agent the match is over (a few times: UDP may drop one).
  void send_match_over(const std::string& reason);
  /// Round-trip times [s] from sending a tick to taking in its answer, if recorded.
  const std::vector<float>& latencies_s() const { return latencies_s_; }
  /// Drops a robot's agent binding (it is out of play); its datagrams count as unregistered.
  /// A fresh agent may then register for the robot (a rejoin).
  void release(int robot) override;

  const std::vector<RobotLinkCounters>& robot_counters() const { return robot_counters_; }
  const HubCounters& counters() const { return counters_; }
  const std::vector<RobotSlot>& robots() const { return robots_; }
  /// Refusal reasons given so far, in order (for the summary).
  const std::vector<std::string>& refusals() const { return refusals_; }

 private:
  AgentHub(const HubConfig& config, std::vector<RobotSlot> robots, int fd, std::uint16_t port);

  struct Received {
    sockaddr_in from{};
    std::size_t size = 0;
    bool truncated = false;
  };
  // Receives what is there (waiting up to timeout_us if nothing is), handling each datagram.
  void pump(int timeout_us, std::uint64_t lockstep_tick, bool precise = false);
  void handle(const sockaddr_in& from, const char* data, std::size_t size, bool truncated, std::uint64_t lockstep_tick);
  void handle_hello(const sockaddr_in& from, const proto::Hello& hello);
  // Lockstep, after each exchange: gives up on agents that miss or are persistently slow.
  void apply_lockstep_rules(std::span<const bool> received);
  void send_to(const sockaddr_in& to, const proto::ServerPacket& packet);
  // Sends the tick datagrams in send_buffers_ of `robots` in batches (LinkChaos applied).
  void send_ticks(std::span<const std::size_t> robots);
  // LinkChaos on arrival: how many copies to handle now (0: dropped, or held back in delayed_).
  int chaos_copies(const sockaddr_in& from, const char* data, std::size_t size);
  void release_delayed(std::uint64_t lockstep_tick);
  // The robot whose live session has this id, or −1 (one lookup for the handler and chaos).
  int robot_of_session(std::uint32_t session_id) const;

  HubConfig config_;
  std::vector<RobotSlot> robots_;
  int fd_ = -1;
  std::uint16_t port_ = 0;
  std::vector<sockaddr_in> endpoints_;    // per robot, valid if bound_[i]: where its last authentic datagram came from
  std::vector<bool> bound_;
  struct Session {
    std::uint32_t id = 0;  // 0: none
    proto::link_auth::Key key{};
    std::string agent_nonce;
    proto::link_auth::ReplayWindow received;  // sequence numbers taken from the agent
    std::uint64_t sent_sequence = 0;      // last used towards the agent
    std::string welcome;                  // the sealed welcome, resent to a repeated Hello
  };
  // Sends `packet` sealed with `session` (its next sequence number); returns the datagram.
  std::string send_sealed(Session& session, const sockaddr_in& to, const proto::ServerPacket& packet);
  std::vector<Session> sessions_;
  proto::link_auth::Key master_{};
  std::vector<RobotLinkCounters> robot_counters_;
  HubCounters counters_;
  std::vector<std::string> refusals_;

  // The exchange in progress.
  std::uint64_t current_tick_ = 0;
  std::span<proto::WheelOutput> outputs_;
  std::span<bool> received_;
  std::vector<std::uint64_t> newest_answer_;  // per robot: tick of the newest answer taken in, +1 (0 = none)
  std::vector<proto::WheelOutput> latest_;    // realtime: the newest answer not yet handed out
  std::vector<bool> fresh_;                   // realtime: latest_[r] is new since the last exchange
  std::array<std::chrono::steady_clock::time_point, 1024> sent_at_{};  // by tick % 1024
  std::vector<float> latencies_s_;
  std::chrono::system_clock::time_point arrival_{};  // the datagram being handled: the kernel's arrival stamp
  std::size_t answered_this_tick_ = 0;
  bool holding_ = false;  // in keep_alive: answers to the last tick are the agents' repeats
  std::chrono::steady_clock::time_point last_sent_{};  // the last tick datagrams (or keep-alive) went out
  // Lockstep rules for agents that do not keep up (per robot).
  std::vector<std::uint64_t> consecutive_missed_;
  std::vector<double> fastest_answer_s_;  // this window, the fastest answer taken in
  std::vector<std::uint32_t> answer_count_;
  std::vector<double> answer_time_s_;      // this tick's answer, when received
  std::vector<std::string> given_up_;      // capacity reserved: giving up does not allocate
  std::chrono::steady_clock::time_point window_start_{};

  // LinkChaos (allocates while it holds answers back; off in a normal match).
  std::mt19937_64 chaos_rng_;
  struct Delayed {
    std::chrono::steady_clock::time_point due;
    sockaddr_in from;
    std::string bytes;
  };
  std::deque<Delayed> delayed_;
  std::vector<std::size_t> to_send_;      // robots whose tick goes out now
  std::vector<std::size_t> waiting_for_;  // lockstep: robots sent this tick

  // Buffers, reused every tick (no allocation in the loop once warm).
  std::vector<std::string> send_buffers_;
  std::vector<char> receive_buffer_;
  proto::AgentPacket packet_;
};

}  // namespace omni::server
