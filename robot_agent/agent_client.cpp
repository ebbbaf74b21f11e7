#include "robot_agent/agent_client.hpp"

#include <array>
#include <cerrno>
#include <cstdio>
#include <chrono>
#include <csignal>
#include <optional>

#include <sys/socket.h>
#include <sys/time.h>

#include <asio.hpp>

#include "proto/link_auth.hpp"
#include "proto/link_decode.hpp"

namespace omni::agent {
namespace {

constexpr std::size_t kMaxDatagramBytes = 1400;

// The hot path is one blocking receive and one send per tick: at a 1 kHz control period
// on a busy machine, system calls and wake-ups are what an agent costs. Asio owns the
// socket and turns SIGINT/SIGTERM into an event; the receive times out every
// kPollInterval so signals, Hello retries and the server-silence check get their turn (a
// signal also interrupts the receive at once: SO_RCVTIMEO receives are never restarted).
class Client {
 public:
  explicit Client(const ClientConfig& config) : config_(config), socket_(io_), signals_(io_, SIGINT, SIGTERM) {}

  ClientExit run() {
    asio::error_code error;
    const asio::ip::address address = asio::ip::make_address(config_.server_host, error);
    if (error) return {ClientExit::Reason::error, "'" + config_.server_host + "' is not an IP address"};
    const asio::ip::udp::endpoint server(address, config_.server_port);
    socket_.open(server.protocol(), error);
    if (!error) socket_.bind(asio::ip::udp::endpoint(address.is_loopback() ? address : asio::ip::address_v4::any(), 0), error);
    // connect(): the kernel then delivers only the server's datagrams to this socket.
    if (!error) socket_.connect(server, error);
    if (error) return {ClientExit::Reason::error, "cannot open a socket to the server: " + error.message()};
    const timeval timeout{0, static_cast<suseconds_t>(kPollInterval.count())};
    ::setsockopt(socket_.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);

    signals_.async_wait([this](const asio::error_code& e, int signal) {
      if (!e) exit_ = ClientExit{ClientExit::Reason::signal, "stopped by signal " + std::to_string(signal)};
    });
    if (!proto::link_auth::initialise()) return {ClientExit::Reason::error, "libsodium cannot be initialised"};
    // The token never travels: the Hello proves it with a MAC, and the session key that
    // authenticates every later datagram is derived from it and both sides' nonces.
    master_ = proto::link_auth::master_key(config_.token);
    agent_nonce_ = proto::link_auth::random_nonce();
    proto::Hello* hello = hello_.mutable_hello();
    hello->set_team(config_.team);
    hello->set_robot_number(static_cast<std::uint32_t>(config_.robot_number));
    hello->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
    hello->set_agent_nonce(agent_nonce_);
    proto::link_auth::sign_hello(master_, hello);
    hello_.SerializeToString(&hello_bytes_);

    const auto retry = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.hello_retry_s));
    const auto silence = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.server_silence_s));
    // One clock reading per turn of the loop: taken when the receive returns, it dates the
    // datagram (last_heard_) and serves the checks at the top of the next turn.
    auto now = Clock::now();
    auto next_hello = now;
    const auto started = now;
    const auto notice_every = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.waiting_notice_s));
    auto next_notice = started + notice_every;
    while (!exit_) {
      if (!session_ && config_.notice && now >= next_notice) {
        char text[160];
        std::snprintf(text, sizeof text, "waiting for the server at %s:%u (%.0f s so far; is it running, on this port?)",
                      config_.server_host.c_str(), static_cast<unsigned>(config_.server_port),
                      std::chrono::duration<double>(now - started).count());
        config_.notice(text);
        next_notice += notice_every;
      }
      // The Hello until the first tick: before the welcome, to be heard; after it, while the
      // server waits for the other agents, so that a server that dies meanwhile is noticed
      // (its port refuses the next one) — it answers a repeat with the same welcome.
      if (!ticking_ && now >= next_hello) {
        ::send(socket_.native_handle(), hello_bytes_.data(), hello_bytes_.size(), 0);  // refused before the server is up: retry
        next_hello += retry;  // fixed rate, from the previous deadline
        if (next_hello < now) next_hello = now + retry;
      }
      // The silence rule starts with the first tick: between the welcome and the kick-off
      // the server may be waiting for other agents to register.
      if (ticking_ && now - last_heard_ > silence) {
        exit_ = ClientExit{ClientExit::Reason::server_silent, "no word from the server for " +
                                                                  std::to_string(config_.server_silence_s) +
                                                                  " s: motors off, exiting"};
        break;
      }
      // A quarter of the silence limit without a tick: the last answer again, as a probe. A
      // live server counts it as a repeat; a dead one's port makes the kernel refuse it, and
      // the next receive says so at once (ECONNREFUSED), long before the silence limit.
      if (ticking_ && now - last_heard_ > silence / 4 && now >= next_probe_) {
        resend_answer();
        next_probe_ = now + silence / 4;
      }
      const ssize_t size = ::recv(socket_.native_handle(), receive_buffer_.data(), receive_buffer_.size(), 0);
      const int receive_error = errno;
      now = Clock::now();
      if (size < 0 && receive_error == ECONNREFUSED && session_) {
        // The kernel reports the refusal before datagrams already queued: the server's last
        // words (the match is over) may be waiting behind it. Read what is there, then go.
        drain_queued();
        if (!exit_) {
          exit_ = ClientExit{ClientExit::Reason::server_silent,
                             "the server's port refuses datagrams (the server is gone): motors off, exiting"};
        }
        break;
      }
      if (size >= 0) {
        handle(static_cast<std::size_t>(size), now);
        // A busy link never times out: give Asio its turn every so often anyway.
        if (++since_poll_ >= 64) {
          since_poll_ = 0;
          io_.poll();
        }
      } else {
        io_.poll();  // timeout, signal, or a refused send (ECONNREFUSED): let Asio deliver signals
      }
    }
    asio::error_code ignored;
    signals_.cancel(ignored);
    socket_.close(ignored);
    return *exit_;
  }

 private:
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::microseconds kPollInterval{50000};

  // Handles the datagrams already received, without waiting (bounded: a socket buffer's worth).
  void drain_queued() {
    for (int i = 0; i < 4096 && !exit_; ++i) {
      const ssize_t size = ::recv(socket_.native_handle(), receive_buffer_.data(), receive_buffer_.size(), MSG_DONTWAIT);
      if (size < 0) {
        if (errno == ECONNREFUSED) continue;  // another refused probe: look again
        return;                               // nothing more queued
      }
      handle(static_cast<std::size_t>(size), Clock::now());
    }
  }

  // `now`: when it was received.
  void handle(std::size_t size, Clock::time_point now) {
    if (size > kMaxDatagramBytes) {
      ++malformed_;
      return;
    }
    const char* data = receive_buffer_.data();
    if (!session_) {
      handle_registration(data, size, now);
      return;
    }
    // A session: only datagrams its key authenticates, each newer than the last.
    std::uint64_t sequence = 0;
    std::size_t payload = 0;
    if (!proto::link_auth::open(session_key_, proto::link_auth::Direction::server_to_agent, session_id_, data, size,
                                &sequence, &payload)) {
      ++forged_;
      return;
    }
    if (!received_.accept(sequence)) return;  // a replay, a duplicate, or the repeated welcome
    // A tick by the link's own reader (proto/link_decode), anything else by the library.
    if (!proto::decode_control_tick_packet(data, payload, &packet_) &&
        !packet_.ParseFromArray(data, static_cast<int>(payload))) {
      ++malformed_;
      return;
    }
    last_heard_ = now;
    if (packet_.has_match_over()) {
      exit_ = ClientExit{ClientExit::Reason::match_over, "match over: " + packet_.match_over().reason()};
      return;
    }
    if (packet_.has_tick()) {
      const std::uint64_t tick = packet_.tick().tick();
      if (answered_ && tick == answered_tick_) {
        resend_answer();  // the server sent this tick again: our answer was lost, or late
        return;
      }
      if (answered_ && tick < answered_tick_) return;  // an old tick the network delayed
      ticking_ = true;
      if (!session_->handle(packet_.tick(), output_.mutable_output()).ok()) {
        ++malformed_;
        return;
      }
      answered_ = true;
      answered_tick_ = tick;
      output_.SerializeToString(&send_buffer_);
      proto::link_auth::seal(session_key_, proto::link_auth::Direction::agent_to_server, session_id_, ++sent_sequence_,
                             &send_buffer_);
      ::send(socket_.native_handle(), send_buffer_.data(), send_buffer_.size(), 0);
    }
  }

  // The last answer again, under a new sequence number: the controller runs once per tick,
  // whatever the network repeats.
  void resend_answer() {
    if (!answered_) return;
    send_buffer_.resize(send_buffer_.size() - proto::link_auth::kTrailerBytes);
    proto::link_auth::seal(session_key_, proto::link_auth::Direction::agent_to_server, session_id_, ++sent_sequence_,
                           &send_buffer_);
    ::send(socket_.native_handle(), send_buffer_.data(), send_buffer_.size(), 0);
  }

  // Before the welcome: an authentic (sealed) answer to our Hello, or a plain refusal.
  void handle_registration(const char* data, std::size_t size, Clock::time_point now) {
    const std::uint32_t id = proto::link_auth::trailer_session_id(data, size);
    if (id != 0 && packet_.ParseFromArray(data, static_cast<int>(size - proto::link_auth::kTrailerBytes)) &&
        packet_.has_welcome() && packet_.welcome().session_id() == id &&
        packet_.welcome().server_nonce().size() == proto::link_auth::kNonceBytes) {
      const proto::link_auth::Key key =
          proto::link_auth::session_key(master_, agent_nonce_, packet_.welcome().server_nonce(), id, config_.team,
                                        static_cast<std::uint32_t>(config_.robot_number));
      std::uint64_t sequence = 0;
      std::size_t payload = 0;
      if (proto::link_auth::open(key, proto::link_auth::Direction::server_to_agent, id, data, size, &sequence, &payload)) {
        const proto::Welcome& welcome = packet_.welcome();
        if (!welcome.accepted()) {
          exit_ = ClientExit{ClientExit::Reason::refused, "the server refused robot " + config_.team + " " +
                                                              std::to_string(config_.robot_number) + ": " + welcome.reason()};
          return;
        }
        Result<AgentSession> session = AgentSession::create(welcome, config_.tuning);
        if (!session) {
          exit_ = ClientExit{ClientExit::Reason::error, session.error().message};
          return;
        }
        session_.emplace(std::move(session).value());
        session_key_ = key;
        session_id_ = id;
        (void)received_.accept(sequence);
        last_heard_ = now;
        return;
      }
    }
    // A plain refusal cannot be authenticated (the server refuses a Hello whose MAC is
    // wrong, e.g. a wrong token, without a key to seal with): believe it only when it
    // repeats, so one spoofed datagram cannot stop an agent.
    if (packet_.ParseFromArray(data, static_cast<int>(size)) && packet_.has_welcome() && !packet_.welcome().accepted()) {
      if (++plain_refusals_ >= 3) {
        exit_ = ClientExit{ClientExit::Reason::refused, "the server refused robot " + config_.team + " " +
                                                            std::to_string(config_.robot_number) + ": " +
                                                            packet_.welcome().reason()};
      }
      return;
    }
    ++malformed_;
  }

  ClientConfig config_;
  asio::io_context io_;
  asio::ip::udp::socket socket_;
  asio::signal_set signals_;
  std::array<char, kMaxDatagramBytes + 1> receive_buffer_{};
  std::string hello_bytes_;
  std::string send_buffer_;
  proto::AgentPacket hello_;
  proto::AgentPacket output_;
  proto::ServerPacket packet_;
  std::optional<AgentSession> session_;
  std::optional<ClientExit> exit_;
  Clock::time_point last_heard_{};
  std::uint64_t malformed_ = 0;
  std::uint64_t forged_ = 0;
  int plain_refusals_ = 0;
  proto::link_auth::Key master_{};
  std::string agent_nonce_;
  proto::link_auth::Key session_key_{};
  std::uint32_t session_id_ = 0;
  proto::link_auth::ReplayWindow received_;
  std::uint64_t sent_sequence_ = 0;
  int since_poll_ = 0;
  bool ticking_ = false;
  bool answered_ = false;
  std::uint64_t answered_tick_ = 0;
  Clock::time_point next_probe_{};
};

}  // namespace

int ClientExit::exit_code() const {
  switch (reason) {
    case Reason::match_over:
    case Reason::signal: return 0;
    case Reason::refused: return 2;
    case Reason::server_silent: return 3;
    case Reason::error: return 1;
  }
  return 1;
}

ClientExit run_agent(const ClientConfig& config) {
  try {
    Client client(config);
    return client.run();
  } catch (const std::exception& error) {
    return {ClientExit::Reason::error, error.what()};
  }
}

Status parse_endpoint(const std::string& text, std::string* host, std::uint16_t* port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
    return Error{"'" + text + "' is not host:port"};
  }
  const std::string port_text = text.substr(colon + 1);
  char* end = nullptr;
  const long value = std::strtol(port_text.c_str(), &end, 10);
  if (*end != '\0' || value < 1 || value > 65535) return Error{"'" + port_text + "' is not a port (1-65535)"};
  *host = text.substr(0, colon);
  if (*host == "localhost") *host = "127.0.0.1";
  *port = static_cast<std::uint16_t>(value);
  return Status::success();
}

}  // namespace omni::agent
