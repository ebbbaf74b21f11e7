#include "server/link/agent_hub.hpp"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "core/checks.hpp"
#include "proto/agent_link_checks.hpp"
#include "proto/link_decode.hpp"

namespace omni::server {
namespace {

constexpr int kBatch = 64;  // datagrams per recvmmsg/sendmmsg call

std::string describe(const sockaddr_in& address) {
  char text[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &address.sin_addr, text, sizeof text);
  return std::string(text) + ":" + std::to_string(ntohs(address.sin_port));
}

// ServerPacket{tick = …} on the wire is field 2 (length-delimited) around the ControlTick's
// own bytes, so a tick is serialised once, without copying it into a ServerPacket.
void frame_tick(const proto::ControlTick& tick, std::string* out) {
  out->clear();
  const std::size_t size = tick.ByteSizeLong();
  out->push_back(static_cast<char>((2 << 3) | 2));
  std::size_t value = size;
  while (value >= 0x80) {
    out->push_back(static_cast<char>((value & 0x7f) | 0x80));
    value >>= 7;
  }
  out->push_back(static_cast<char>(value));
  const std::size_t header = out->size();
  out->resize(header + size);
  tick.SerializeWithCachedSizesToArray(reinterpret_cast<std::uint8_t*>(out->data() + header));
}

// The kernel's arrival stamp of a received datagram (SO_TIMESTAMPNS), or none.
std::chrono::system_clock::time_point arrival_stamp(const msghdr& header) {
  if (header.msg_controllen == 0) return {};
  for (const cmsghdr* c = CMSG_FIRSTHDR(&header); c != nullptr; c = CMSG_NXTHDR(const_cast<msghdr*>(&header), const_cast<cmsghdr*>(c))) {
    if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_TIMESTAMPNS) continue;
    timespec stamp{};
    std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
    return std::chrono::system_clock::time_point(std::chrono::duration_cast<std::chrono::system_clock::duration>(
        std::chrono::seconds(stamp.tv_sec) + std::chrono::nanoseconds(stamp.tv_nsec)));
  }
  return {};
}

}  // namespace

Result<LinkChaos> parse_link_chaos(const std::string& text) {
  LinkChaos chaos;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string part = text.substr(start, comma - start);
    start = comma + 1;
    const std::size_t equals = part.find('=');
    if (equals == std::string::npos) return Error{"link chaos: '" + part + "' is not name=value"};
    const std::string name = part.substr(0, equals);
    const std::string value = part.substr(equals + 1);
    char* end = nullptr;
    errno = 0;
    if (name == "seed") {
      const bool digits = !value.empty() && value.size() <= 20 && value.find_first_not_of("0123456789") == std::string::npos;
      const unsigned long long seed = digits ? std::strtoull(value.c_str(), &end, 10) : 0;
      if (!digits || errno == ERANGE) return Error{"link chaos: seed '" + value + "' is not a whole number 0 … 2^64 - 1"};
      chaos.seed = seed;
      continue;
    }
    const double number = std::strtod(value.c_str(), &end);
    const bool whole = !value.empty() && end != nullptr && *end == '\0' && errno == 0 && std::isfinite(number);
    if (name == "loss" || name == "duplicate") {
      if (!whole || number < 0.0 || number > 0.9) return Error{"link chaos: " + name + " '" + value + "' is not a probability in [0, 0.9]"};
      (name == "loss" ? chaos.loss : chaos.duplicate) = number;
    } else if (name == "delay-ms") {
      if (!whole || number < 0.0 || number > 100.0) return Error{"link chaos: delay-ms '" + value + "' is not in [0, 100]"};
      chaos.delay_max_s = number / 1000.0;
    } else {
      return Error{"link chaos: unknown setting '" + name + "' (loss, duplicate, delay-ms, seed)"};
    }
  }
  return chaos;
}

Result<AgentHub> AgentHub::create(const HubConfig& config, std::vector<RobotSlot> robots) {
  if (config.token.empty()) return Error{"agent hub: a match token is required"};
  if (!proto::link_auth::initialise()) return Error{"agent hub: libsodium cannot be initialised"};
  if (Status s = config.clock.check(); !s) return Error{"agent hub: " + s.error().message};
  const LinkChaos& chaos = config.chaos;
  if (!(chaos.loss >= 0.0 && chaos.loss <= 0.9 && chaos.duplicate >= 0.0 && chaos.duplicate <= 0.9 &&
        chaos.delay_max_s >= 0.0 && chaos.delay_max_s <= 0.1)) {
    return Error{"agent hub: link chaos probabilities must be in [0, 0.9] and its delay in [0, 100] ms"};
  }
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(config.port);
  if (inet_pton(AF_INET, config.bind_address.c_str(), &address.sin_addr) != 1) {
    return Error{"agent hub: '" + config.bind_address + "' is not an IPv4 address"};
  }
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return Error{std::string("agent hub: socket: ") + std::strerror(errno)};
  // Room for a burst of answers from every agent at once.
  const int buffer_bytes = 4 << 20;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer_bytes, sizeof buffer_bytes);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &buffer_bytes, sizeof buffer_bytes);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    const std::string reason = std::strerror(errno);
    ::close(fd);
    return Error{"agent hub: cannot bind " + describe(address) + ": " + reason};
  }
  socklen_t length = sizeof address;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  // Blocking receives wake up at least this often, so deadlines and stop flags are seen.
  const timeval receive_timeout{0, 2000};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &receive_timeout, sizeof receive_timeout);
  // Round trips are measured to the datagram's arrival in the kernel, not to when the hub
  // reads it (in realtime the hub reads at the next tick).
  if (config.record_latency) {
    const int on = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
  }
  return AgentHub(config, std::move(robots), fd, ntohs(address.sin_port));
}

AgentHub::AgentHub(const HubConfig& config, std::vector<RobotSlot> robots, int fd, std::uint16_t port)
    : config_(config), robots_(std::move(robots)), fd_(fd), port_(port) {
  const std::size_t n = robots_.size();
  endpoints_.resize(n);
  bound_.assign(n, false);
  sessions_.resize(n);
  master_ = proto::link_auth::master_key(config_.token);
  robot_counters_.resize(n);
  newest_answer_.assign(n, 0);
  latest_.resize(n);
  fresh_.assign(n, false);
  if (config_.record_latency) latencies_s_.reserve(1 << 22);
  send_buffers_.resize(n);
  consecutive_missed_.assign(n, 0);
  fastest_answer_s_.assign(n, 1e9);
  answer_count_.assign(n, 0);
  answer_time_s_.assign(n, 0.0);
  given_up_.resize(n);
  for (std::string& reason : given_up_) reason.reserve(200);
  receive_buffer_.resize(static_cast<std::size_t>(kBatch) * (kMaxDatagramBytes + 1));
  chaos_rng_.seed(config_.chaos.seed);
  to_send_.reserve(n);
  waiting_for_.reserve(n);
}

AgentHub::AgentHub(AgentHub&& other) noexcept
    : config_(std::move(other.config_)),
      robots_(std::move(other.robots_)),
      fd_(other.fd_),
      port_(other.port_),
      endpoints_(std::move(other.endpoints_)),
      bound_(std::move(other.bound_)),
      sessions_(std::move(other.sessions_)),
      master_(other.master_),
      robot_counters_(std::move(other.robot_counters_)),
      counters_(other.counters_),
      refusals_(std::move(other.refusals_)),
      newest_answer_(std::move(other.newest_answer_)),
      latest_(std::move(other.latest_)),
      fresh_(std::move(other.fresh_)),
      sent_at_(other.sent_at_),
      latencies_s_(std::move(other.latencies_s_)),
      consecutive_missed_(std::move(other.consecutive_missed_)),
      fastest_answer_s_(std::move(other.fastest_answer_s_)),
      answer_count_(std::move(other.answer_count_)),
      answer_time_s_(std::move(other.answer_time_s_)),
      given_up_(std::move(other.given_up_)),
      window_start_(other.window_start_),
      chaos_rng_(other.chaos_rng_),
      delayed_(std::move(other.delayed_)),
      to_send_(std::move(other.to_send_)),
      waiting_for_(std::move(other.waiting_for_)),
      send_buffers_(std::move(other.send_buffers_)),
      receive_buffer_(std::move(other.receive_buffer_)) {
  other.fd_ = -1;
}

AgentHub::~AgentHub() {
  if (fd_ >= 0) ::close(fd_);
}

void AgentHub::send_to(const sockaddr_in& to, const proto::ServerPacket& packet) {
  std::string bytes;
  packet.SerializeToString(&bytes);
  ::sendto(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&to), sizeof to);
}

std::string AgentHub::send_sealed(Session& session, const sockaddr_in& to, const proto::ServerPacket& packet) {
  std::string bytes;
  packet.SerializeToString(&bytes);
  proto::link_auth::seal(session.key, proto::link_auth::Direction::server_to_agent, session.id, ++session.sent_sequence,
                         &bytes);
  ::sendto(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  return bytes;
}

void AgentHub::handle_hello(const sockaddr_in& from, const proto::Hello& hello) {
  auto note = [&](const std::string& reason) {
    ++counters_.refused;
    if (refusals_.size() < 100) refusals_.push_back(reason + " (from " + describe(from) + ")");
  };
  // Refusals of a Hello that does not prove the token cannot be sealed: they go plain.
  auto refuse_plain = [&](const std::string& reason) {
    proto::ServerPacket packet;
    packet.mutable_welcome()->set_accepted(false);
    packet.mutable_welcome()->set_reason(reason);
    send_to(from, packet);
    note(reason);
  };
  if (hello.protocol_version() != proto::PROTOCOL_VERSION_CURRENT) {
    refuse_plain("protocol version " + std::to_string(hello.protocol_version()) + " is not supported; this server speaks " +
                 std::to_string(proto::PROTOCOL_VERSION_CURRENT));
    return;
  }
  if (!proto::link_auth::hello_is_authentic(master_, hello)) {
    refuse_plain("wrong match token");
    return;
  }
  int slot = -1;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    if (robots_[i].team == hello.team() && robots_[i].number == static_cast<int>(hello.robot_number())) {
      slot = static_cast<int>(i);
    }
  }
  const std::string name = hello.team() + " " + std::to_string(hello.robot_number());
  // An authentic Hello gets a sealed answer, so the agent can trust a refusal too.
  auto answer = [&](const proto::Welcome& welcome_fields, Session* session) {
    proto::ServerPacket packet;
    *packet.mutable_welcome() = welcome_fields;
    packet.mutable_welcome()->set_session_id(session->id);
    packet.mutable_welcome()->set_server_nonce(proto::link_auth::random_nonce());
    session->key = proto::link_auth::session_key(master_, hello.agent_nonce(), packet.welcome().server_nonce(), session->id,
                                                 hello.team(), hello.robot_number());
    return send_sealed(*session, from, packet);
  };
  auto refuse_sealed = [&](const std::string& reason) {
    Session once;
    once.id = proto::link_auth::random_session_id();
    proto::Welcome welcome;
    welcome.set_accepted(false);
    welcome.set_reason(reason);
    answer(welcome, &once);
    note(reason);
  };
  if (slot < 0) {
    refuse_sealed("there is no robot " + name + " in this match");
    return;
  }
  const auto index = static_cast<std::size_t>(slot);
  Session& session = sessions_[index];
  if (bound_[index]) {
    if (session.agent_nonce != hello.agent_nonce()) {
      refuse_sealed("robot " + name + " already has an agent");
      return;
    }
    // The same agent again (it retries until it hears back): the same welcome.
    ::sendto(fd_, session.welcome.data(), session.welcome.size(), MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&from),
             sizeof from);
    return;
  }
  session = Session{};
  session.id = proto::link_auth::random_session_id();
  session.agent_nonce = hello.agent_nonce();
  session.welcome = answer(robots_[index].welcome, &session);
  bound_[index] = true;
  endpoints_[index] = from;
  // A fresh agent for a robot whose agent was released: it starts with a clean record.
  given_up_[index].clear();
  consecutive_missed_[index] = 0;
  fastest_answer_s_[index] = 1e9;
  answer_count_[index] = 0;
  newest_answer_[index] = 0;
  fresh_[index] = false;
  ++robot_counters_[index].registrations;
}

void AgentHub::handle(const sockaddr_in& from, const char* data, std::size_t size, bool truncated,
                      std::uint64_t lockstep_tick) {
  if (truncated || size > kMaxDatagramBytes) {
    ++counters_.oversized;
    return;
  }
  // A datagram of a live session? Its trailer names the session; its tag must prove it.
  const std::uint32_t session_id = proto::link_auth::trailer_session_id(data, size);
  const int robot = robot_of_session(session_id);
  if (robot < 0) {
    // Outside a session only a Hello may come.
    if (!packet_.ParseFromArray(data, static_cast<int>(size)) || packet_.body_case() == proto::AgentPacket::BODY_NOT_SET) {
      ++counters_.malformed;
    } else if (packet_.has_hello()) {
      handle_hello(from, packet_.hello());
    } else {
      ++counters_.unregistered;
    }
    return;
  }
  Session& session = sessions_[static_cast<std::size_t>(robot)];
  std::uint64_t sequence = 0;
  std::size_t payload = 0;
  if (!proto::link_auth::open(session.key, proto::link_auth::Direction::agent_to_server, session_id, data, size, &sequence,
                              &payload)) {
    ++counters_.forged;
    return;
  }
  RobotLinkCounters& link = robot_counters_[static_cast<std::size_t>(robot)];
  if (!session.received.accept(sequence)) {
    ++link.replayed;
    return;
  }
  ++link.authentic;
  link.sequence_high = std::max(link.sequence_high, sequence);
  endpoints_[static_cast<std::size_t>(robot)] = from;  // ticks go where the agent is now
  // The answer as the library would read it, by the link's own reader (proto/link_decode),
  // or by the library when that reader declines it.
  if ((!proto::decode_wheel_output_packet(data, payload, &packet_) &&
       !packet_.ParseFromArray(data, static_cast<int>(payload))) ||
      !packet_.has_output()) {
    ++robot_counters_[static_cast<std::size_t>(robot)].malformed;
    return;
  }
  const auto r = static_cast<std::size_t>(robot);
  RobotLinkCounters& counters = robot_counters_[r];
  proto::WheelOutput* output = packet_.mutable_output();
  // The decode boundary: every repeated field bounded by what this robot has, every number
  // finite, before anything (the tick loop, the monitor, the log) reads the answer.
  const int wheels = robots_[r].welcome.robot().axis_angles_rad_size();
  if (proto::wheel_output_problem(*output, wheels) != nullptr) {
    ++counters.malformed;
    return;
  }
  const std::uint64_t tick = output->tick();
  auto record_latency = [&] {
    if (!config_.record_latency || latencies_s_.size() == latencies_s_.capacity()) return;
    // The kernel stamped the arrival on the system clock: take its age off the steady time.
    const auto waited = arrival_ == std::chrono::system_clock::time_point{}
                            ? std::chrono::system_clock::duration{}
                            : std::max(std::chrono::system_clock::duration{}, std::chrono::system_clock::now() - arrival_);
    latencies_s_.push_back(
        std::chrono::duration<float>(std::chrono::steady_clock::now() - sent_at_[tick % sent_at_.size()] - waited).count());
  };
  if (config_.clock.waits_for_answers()) {
    if (holding_ && tick == current_tick_) return;  // a repeat of the answer already used: keeps the agent alive
    if (outputs_.empty() || !given_up_[r].empty()) {
      ++counters.late;  // between exchanges (while waiting for agents), or no longer waited for
      return;
    }
    if (tick == lockstep_tick) {
      if (received_[r]) {
        ++counters.duplicate;
        return;
      }
      outputs_[r].Swap(output);
      received_[r] = true;
      ++answered_this_tick_;
      ++counters.answered;
      answer_time_s_[r] = std::chrono::duration<double>(std::chrono::steady_clock::now() - sent_at_[tick % sent_at_.size()]).count();
      record_latency();
    } else if (tick < lockstep_tick) {
      ++counters.late;
    } else {
      ++counters.stale;  // an answer to a tick not sent yet
    }
    return;
  }
  // Realtime: the newest answer wins, whichever tick it answers; it waits in latest_
  // until the next exchange hands it out.
  if (holding_ && tick + 1 == newest_answer_[r]) return;  // a held tick's repeat answered again: keeps the agent alive
  if (tick > current_tick_) {
    ++counters.stale;
  } else if (tick + 1 > newest_answer_[r]) {
    latest_[r].Swap(output);
    fresh_[r] = true;
    newest_answer_[r] = tick + 1;
    record_latency();
  } else if (tick + 1 == newest_answer_[r]) {
    ++counters.duplicate;
  } else {
    ++counters.stale;
  }
}

void AgentHub::pump(int timeout_us, std::uint64_t lockstep_tick, bool precise) {
  // Lockstep waits with one system call per wake-up: a blocking recvmmsg that returns as
  // soon as one datagram is there (MSG_WAITFORONE), with all others that have arrived,
  // bounded by the socket's 2 ms receive timeout. Where the wait must end on time
  // (realtime pacing), ppoll() with the exact timeout comes first. 0 only drains.
  int flags = MSG_DONTWAIT;
  if (timeout_us > 0 && precise) {
    pollfd descriptor{fd_, POLLIN, 0};
    const timespec timeout{timeout_us / 1000000, static_cast<long>(timeout_us % 1000000) * 1000};
    if (::ppoll(&descriptor, 1, &timeout, nullptr) <= 0) {  // nothing, or a signal
      release_delayed(lockstep_tick);
      return;
    }
  } else if (timeout_us > 0) {
    flags = MSG_WAITFORONE;
  }
  mmsghdr messages[kBatch];
  iovec vectors[kBatch];
  sockaddr_in sources[kBatch];
  // Room for the kernel's arrival stamp (SO_TIMESTAMPNS, on when latency is recorded).
  alignas(cmsghdr) char stamps[kBatch][CMSG_SPACE(sizeof(timespec))];
  for (;;) {
    for (int i = 0; i < kBatch; ++i) {
      vectors[i] = {receive_buffer_.data() + static_cast<std::size_t>(i) * (kMaxDatagramBytes + 1), kMaxDatagramBytes + 1};
      messages[i] = {};
      messages[i].msg_hdr.msg_iov = &vectors[i];
      messages[i].msg_hdr.msg_iovlen = 1;
      messages[i].msg_hdr.msg_name = &sources[i];
      messages[i].msg_hdr.msg_namelen = sizeof sources[i];
      if (config_.record_latency) {
        messages[i].msg_hdr.msg_control = stamps[i];
        messages[i].msg_hdr.msg_controllen = sizeof stamps[i];
      }
    }
    const int count = ::recvmmsg(fd_, messages, kBatch, flags, nullptr);
    if (count <= 0) break;  // EAGAIN: drained or timed out; EINTR: a signal; else: try again next pump
    flags = MSG_DONTWAIT;
    for (int i = 0; i < count; ++i) {
      const bool truncated = (messages[i].msg_hdr.msg_flags & MSG_TRUNC) != 0 || messages[i].msg_len > kMaxDatagramBytes;
      const char* data = static_cast<const char*>(vectors[i].iov_base);
      const int copies = truncated ? 1 : chaos_copies(sources[i], data, messages[i].msg_len);
      arrival_ = arrival_stamp(messages[i].msg_hdr);
      for (int c = 0; c < copies; ++c) handle(sources[i], data, messages[i].msg_len, truncated, lockstep_tick);
      arrival_ = {};
    }
    if (count < kBatch) break;
  }
  release_delayed(lockstep_tick);
}

int AgentHub::robot_of_session(std::uint32_t session_id) const {
  if (session_id == 0) return -1;  // 0 is never a session
  int robot = -1;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    if (bound_[i] && sessions_[i].id == session_id) robot = static_cast<int>(i);
  }
  return robot;
}

int AgentHub::chaos_copies(const sockaddr_in& from, const char* data, std::size_t size) {
  const LinkChaos& chaos = config_.chaos;
  if (!chaos.enabled()) return 1;
  const int robot = robot_of_session(proto::link_auth::trailer_session_id(data, size));
  if (robot < 0) return 1;  // not session traffic: chaos is for the tick link only
  RobotLinkCounters& counters = robot_counters_[static_cast<std::size_t>(robot)];
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  if (uniform(chaos_rng_) < chaos.loss) {
    ++counters.chaos_dropped_in;
    counters.sequence_high = std::max(counters.sequence_high, proto::link_auth::trailer_sequence(data, size));
    return 0;
  }
  int copies = 1;
  if (uniform(chaos_rng_) < chaos.duplicate) {
    ++counters.chaos_duplicated_in;
    copies = 2;
  }
  if (chaos.delay_max_s <= 0.0) return copies;
  // Each copy arrives after its own delay, so answers overtake each other.
  const auto now = std::chrono::steady_clock::now();
  for (int c = 0; c < copies; ++c) {
    ++counters.chaos_delayed_in;
    const auto delay = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(uniform(chaos_rng_) * chaos.delay_max_s));
    delayed_.push_back({now + delay, from, std::string(data, size)});
  }
  return 0;
}

void AgentHub::release_delayed(std::uint64_t lockstep_tick) {
  if (delayed_.empty()) return;
  const auto now = std::chrono::steady_clock::now();
  // Not sorted by due time (each has its own delay): take out every one that is due.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < delayed_.size(); ++i) {
    if (delayed_[i].due <= now) {
      const Delayed due = std::move(delayed_[i]);
      handle(due.from, due.bytes.data(), due.bytes.size(), false, lockstep_tick);
    } else {
      if (kept != i) delayed_[kept] = std::move(delayed_[i]);
      ++kept;
    }
  }
  delayed_.resize(kept);
}

Status AgentHub::wait_for_agents(double timeout_s, const volatile bool* stop, const RegisteredNotice& registered_notice) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  std::vector<bool> told(bound_.size(), false);
  int told_count = 0;
  for (;;) {
    std::size_t registered = 0;
    for (std::size_t i = 0; i < robots_.size(); ++i) {
      if (!bound_[i]) continue;
      ++registered;
      if (told[i]) continue;
      told[i] = true;
      ++told_count;
      if (registered_notice) {
        registered_notice(robots_[i].team + " " + std::to_string(robots_[i].number), told_count,
                          static_cast<int>(robots_.size()));
      }
    }
    if (registered == robots_.size()) return Status::success();
    if ((stop != nullptr && *stop) || std::chrono::steady_clock::now() >= deadline) break;
    pump(50000, 0, /*precise=*/true);
  }
  std::string missing;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    if (bound_[i]) continue;
    missing += (missing.empty() ? "" : ", ") + robots_[i].team + " " + std::to_string(robots_[i].number);
  }
  return Error{"no agent registered for robot(s) " + missing + " within " + number_text(timeout_s) + " s"};
}

void AgentHub::send_ticks(std::span<const std::size_t> robots) {
  mmsghdr messages[kBatch];
  iovec vectors[kBatch];
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const LinkChaos& chaos = config_.chaos;
  std::size_t next = 0;
  while (next < robots.size()) {
    int batch = 0;
    for (; next < robots.size() && batch + 2 <= kBatch; ++next) {
      const std::size_t r = robots[next];
      RobotLinkCounters& counters = robot_counters_[r];
      ++counters.sent;
      int copies = 1;
      if (chaos.enabled()) {
        if (uniform(chaos_rng_) < chaos.loss) {
          ++counters.chaos_dropped_out;
          continue;
        }
        if (uniform(chaos_rng_) < chaos.duplicate) {
          ++counters.chaos_duplicated_out;
          copies = 2;
        }
      }
      for (int c = 0; c < copies; ++c) {
        vectors[batch] = {send_buffers_[r].data(), send_buffers_[r].size()};
        messages[batch] = {};
        messages[batch].msg_hdr.msg_iov = &vectors[batch];
        messages[batch].msg_hdr.msg_iovlen = 1;
        messages[batch].msg_hdr.msg_name = &endpoints_[r];
        messages[batch].msg_hdr.msg_namelen = sizeof endpoints_[r];
        ++batch;
      }
    }
    // Never block on a send: on loopback, datagrams an agent has not read yet are charged
    // to the server's socket, and a slow agent must not stall the server (in realtime it
    // would stall everyone). A full buffer drops the tick for that agent.
    int sent = 0;
    while (sent < batch) {
      const int count = ::sendmmsg(fd_, messages + sent, static_cast<unsigned>(batch - sent), MSG_DONTWAIT);
      if (count <= 0) {
        if (errno == EINTR) continue;
        // A full buffer or a vanished peer: skip that agent's tick, send the others'.
        ++sent;
        continue;
      }
      sent += count;
    }
  }
}

void AgentHub::keep_alive() {
  // A fifth of the agents' 1 s silence limit: a lost repeat or two is no harm.
  constexpr auto kEvery = std::chrono::milliseconds(200);
  holding_ = true;
  pump(0, current_tick_);  // the repeats' answers that came: taken in, not used
  const auto now = std::chrono::steady_clock::now();
  if (now - last_sent_ >= kEvery) {
    // The last tick again, sealed anew (a fresh sequence number): the agents answer it
    // with the answer they gave, and hear the server.
    to_send_.clear();
    for (std::size_t r : waiting_for_) {
      if (!bound_[r] || !given_up_[r].empty() || send_buffers_[r].size() < proto::link_auth::kTrailerBytes) continue;
      std::string& datagram = send_buffers_[r];
      datagram.resize(datagram.size() - proto::link_auth::kTrailerBytes);
      Session& session = sessions_[r];
      proto::link_auth::seal(session.key, proto::link_auth::Direction::server_to_agent, session.id, ++session.sent_sequence,
                             &datagram);
      ++robot_counters_[r].held;
      to_send_.push_back(r);
    }
    send_ticks(to_send_);
    last_sent_ = now;
  }
  holding_ = false;
}

void AgentHub::exchange(std::span<const proto::ControlTick> ticks, std::span<proto::WheelOutput> outputs,
                        std::span<bool> received) {
  const std::uint64_t tick = ticks.empty() ? 0 : ticks[0].tick();
  if (!config_.clock.waits_for_answers()) {
    // Realtime: the answers that came in since the last tick are taken before tick k is
    // sent, so the answer applied at tick k is the one to tick k − 1 (or, late, to an
    // earlier one), never to tick k itself: a constant one-period delay from sensing to
    // actuation, which the agent sees in applied_output_tick_plus_one.
    pump(0, tick);
    for (std::size_t r = 0; r < robots_.size() && r < received.size(); ++r) {
      if (!fresh_[r]) continue;
      outputs[r].Swap(&latest_[r]);
      fresh_[r] = false;
      received[r] = true;
      ++robot_counters_[r].answered;
    }
  }
  current_tick_ = tick;
  outputs_ = outputs;
  received_ = received;
  answered_this_tick_ = 0;

  // Send tick k to every bound agent, in batches.
  sent_at_[tick % sent_at_.size()] = std::chrono::steady_clock::now();
  last_sent_ = sent_at_[tick % sent_at_.size()];
  waiting_for_.clear();
  for (std::size_t r = 0; r < robots_.size() && r < ticks.size(); ++r) {
    if (!bound_[r] || !given_up_[r].empty()) continue;
    frame_tick(ticks[r], &send_buffers_[r]);
    Session& session = sessions_[r];
    proto::link_auth::seal(session.key, proto::link_auth::Direction::server_to_agent, session.id, ++session.sent_sequence,
                           &send_buffers_[r]);
    waiting_for_.push_back(r);
  }
  send_ticks(waiting_for_);
  const std::size_t expected = waiting_for_.size();

  if (config_.clock.waits_for_answers()) {
    const std::chrono::steady_clock::time_point deadline =
        std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                               std::chrono::duration<double>(config_.clock.deadline_s));
    // Spin briefly first: on a machine where agents answer within microseconds, a core
    // that sleeps costs a wake-up (an interrupt, a VM exit) per answer.
    const auto spin_until = std::chrono::steady_clock::now() + std::chrono::microseconds(config_.clock.spin_us);
    while (answered_this_tick_ < expected && std::chrono::steady_clock::now() < spin_until) pump(0, tick);
    // A tick not answered in time is sent again (a new sequence number, the same tick),
    // at doubling intervals up to 8 times the first, until the deadline: a few dozen tries
    // in a 0.5 s deadline, so even a link that loses 30 % misses no deadline.
    auto interval = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(config_.clock.retransmit_after_s));
    const auto max_interval = interval * 8;
    auto next_retransmit = sent_at_[tick % sent_at_.size()] + interval;
    while (answered_this_tick_ < expected) {
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline) break;
      if (now >= next_retransmit) {
        to_send_.clear();
        for (std::size_t r : waiting_for_) {
          if (r >= received.size() || received[r] || !given_up_[r].empty()) continue;
          std::string& datagram = send_buffers_[r];
          datagram.resize(datagram.size() - proto::link_auth::kTrailerBytes);
          Session& session = sessions_[r];
          proto::link_auth::seal(session.key, proto::link_auth::Direction::server_to_agent, session.id,
                                 ++session.sent_sequence, &datagram);
          ++robot_counters_[r].retransmitted;
          to_send_.push_back(r);
        }
        send_ticks(to_send_);
        interval = std::min(interval * 2, max_interval);
        next_retransmit = now + interval;
      }
      const auto until = std::min(deadline, next_retransmit);
      const auto left = std::chrono::duration_cast<std::chrono::microseconds>(until - std::chrono::steady_clock::now());
      // Waits shorter than the socket's 2 ms receive timeout end on time (ppoll).
      pump(static_cast<int>(std::max<std::int64_t>(left.count(), 1)), tick, /*precise=*/left.count() < 2000);
    }
    for (std::size_t r = 0; r < robots_.size() && r < received.size(); ++r) {
      if (bound_[r] && !received[r] && given_up_[r].empty()) ++robot_counters_[r].missing;  // sent, not answered
    }
    apply_lockstep_rules(received);
  }
  outputs_ = {};
  received_ = {};
}

void AgentHub::apply_lockstep_rules(std::span<const bool> received) {
  char reason[200];
  for (std::size_t r = 0; r < robots_.size() && r < received.size(); ++r) {
    if (!bound_[r] || !given_up_[r].empty()) continue;
    if (received[r]) {
      consecutive_missed_[r] = 0;
      fastest_answer_s_[r] = std::min(fastest_answer_s_[r], answer_time_s_[r]);
      ++answer_count_[r];
    } else if (++consecutive_missed_[r] >= static_cast<std::uint64_t>(config_.clock.max_consecutive_missed)) {
      std::snprintf(reason, sizeof reason, "its agent missed %llu lockstep deadlines of %.0f ms in a row",
                    static_cast<unsigned long long>(consecutive_missed_[r]), config_.clock.deadline_s * 1000);
      given_up_[r].assign(reason);
    }
  }
  const auto now = std::chrono::steady_clock::now();
  if (window_start_ == std::chrono::steady_clock::time_point{}) window_start_ = now;
  const double window_s = std::chrono::duration<double>(now - window_start_).count();
  if (window_s < config_.clock.slow_window_s) return;
  for (std::size_t r = 0; r < robots_.size(); ++r) {
    if (bound_[r] && given_up_[r].empty() && answer_count_[r] >= 2 && fastest_answer_s_[r] > config_.clock.slow_answer_budget_s) {
      std::snprintf(reason, sizeof reason,
                    "its agent's %u answers over the last %.1f s each took over %.0f ms (the fastest %.0f ms): "
                    "too slow to wait for",
                    answer_count_[r], window_s, config_.clock.slow_answer_budget_s * 1000, fastest_answer_s_[r] * 1000);
      given_up_[r].assign(reason);
    }
    fastest_answer_s_[r] = 1e9;
    answer_count_[r] = 0;
  }
  window_start_ = now;
}

void AgentHub::send_match_over(const std::string& reason) {
  proto::ServerPacket packet;
  packet.mutable_match_over()->set_reason(reason);
  for (int repeat = 0; repeat < 3; ++repeat) {
    for (std::size_t r = 0; r < robots_.size(); ++r) {
      if (bound_[r]) send_sealed(sessions_[r], endpoints_[r], packet);
    }
  }
}

void AgentHub::release(int robot) {
  const auto r = static_cast<std::size_t>(robot);
  if (r >= robots_.size() || !bound_[r]) return;
  bound_[r] = false;
  sessions_[r] = Session{};
}

}  // namespace omni::server
