// The agent hub's decode boundary over a real UDP socket (issue #10, defect 2): an answer
// whose repeated fields do not fit what the server holds is counted and dropped before the
// tick loop, the health monitor or the log reads it. Before the fix, 12 numbers in
// capability.achievable_motions overflowed the monitor's 3 × 3 basis (SIGSEGV).

#include <arpa/inet.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "proto/agent_link_checks.hpp"
#include "proto/link_auth.hpp"
#include "server/link/agent_hub.hpp"
#include "server/match/health_monitor.hpp"
#include "server/match/match.hpp"
#include "server/run/scenario_setup.hpp"

namespace omni::server {
namespace {

constexpr const char* kToken = "hub-input-test";

// A hand-made agent: a UDP socket on loopback that speaks the link's messages.
class RawAgent {
 public:
  /// local_port 0: any free port.
  explicit RawAgent(std::uint16_t port, std::uint16_t local_port = 0) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in local{};
    local.sin_family = AF_INET;
    local.sin_port = htons(local_port);
    inet_pton(AF_INET, "127.0.0.1", &local.sin_addr);
    bound_ = ::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) == 0;
    sockaddr_in server{};
    server.sin_family = AF_INET;
    server.sin_port = htons(port);
    inet_pton(AF_INET, "127.0.0.1", &server.sin_addr);
    ::connect(fd_, reinterpret_cast<const sockaddr*>(&server), sizeof server);
  }
  ~RawAgent() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    ::close(fd_);
  }
  /// Sends `packet` sealed with the session (after hello() and welcome()).
  void send(const proto::AgentPacket& packet) {
    std::string bytes = packet.SerializeAsString();
    proto::link_auth::seal(key_, proto::link_auth::Direction::agent_to_server, session_id_, ++sequence_, &bytes);
    ::send(fd_, bytes.data(), bytes.size(), 0);
  }
  void hello(const std::string& team, int number, std::uint32_t protocol_version = proto::PROTOCOL_VERSION_CURRENT) {
    team_ = team;
    number_ = number;
    nonce_ = proto::link_auth::random_nonce();
    proto::AgentPacket packet;
    packet.mutable_hello()->set_team(team);
    packet.mutable_hello()->set_robot_number(static_cast<std::uint32_t>(number));
    packet.mutable_hello()->set_protocol_version(protocol_version);
    packet.mutable_hello()->set_agent_nonce(nonce_);
    proto::link_auth::sign_hello(proto::link_auth::master_key(kToken), packet.mutable_hello());
    const std::string bytes = packet.SerializeAsString();
    ::send(fd_, bytes.data(), bytes.size(), 0);
  }
  /// Reads the sealed welcome (after the hub has answered) and derives the session key.
  bool welcome() {
    char buffer[2048];
    const ssize_t size = receive(buffer, sizeof buffer);
    if (size <= 0) return false;
    const auto n = static_cast<std::size_t>(size);
    proto::ServerPacket packet;
    if (!packet.ParseFromArray(buffer, static_cast<int>(n - proto::link_auth::kTrailerBytes)) || !packet.has_welcome()) {
      return false;
    }
    session_id_ = packet.welcome().session_id();
    key_ = proto::link_auth::session_key(proto::link_auth::master_key(kToken), nonce_, packet.welcome().server_nonce(),
                                         session_id_, team_, static_cast<std::uint32_t>(number_));
    std::uint64_t sequence = 0;
    std::size_t payload = 0;
    return proto::link_auth::open(key_, proto::link_auth::Direction::server_to_agent, session_id_, buffer, n, &sequence,
                                  &payload) &&
           packet.welcome().accepted();
  }
  /// In a thread: answers every ControlTick after `delay` (never, if `silent`), counting ticks
  /// (a resent tick once).
  void answer_ticks(int wheels, std::chrono::milliseconds delay, bool silent) {
    const timeval timeout{0, 10000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    thread_ = std::thread([this, wheels, delay, silent] {
      char buffer[2048];
      while (!stop_) {
        const ssize_t size = ::recv(fd_, buffer, sizeof buffer, 0);
        if (size <= 0) continue;
        proto::ServerPacket packet;
        std::uint64_t sequence = 0;
        std::size_t payload = 0;
        if (!proto::link_auth::open(key_, proto::link_auth::Direction::server_to_agent, session_id_, buffer,
                                    static_cast<std::size_t>(size), &sequence, &payload) ||
            !packet.ParseFromArray(buffer, static_cast<int>(payload)) || !packet.has_tick()) {
          continue;
        }
        // The hub resends a tick not answered in time: like the real agent, count each
        // tick once and answer a repeat at once with the same answer.
        const bool repeat = any_tick_ && packet.tick().tick() == last_tick_;
        any_tick_ = true;
        last_tick_ = packet.tick().tick();
        if (!repeat) ++ticks_seen_;
        if (silent) continue;
        if (!repeat) std::this_thread::sleep_for(delay);
        proto::AgentPacket answer;
        answer.mutable_output()->set_tick(packet.tick().tick());
        for (int w = 0; w < wheels; ++w) answer.mutable_output()->add_voltage_v(0.0);
        send(answer);
      }
    });
  }
  int ticks_seen() const { return ticks_seen_; }
  bool bound() const { return bound_; }
  std::uint16_t local_port() const {
    sockaddr_in local{};
    socklen_t length = sizeof local;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&local), &length);
    return ntohs(local.sin_port);
  }
  /// Sends bytes as they are (an attacker's datagram).
  void send_raw(const std::string& bytes) const { ::send(fd_, bytes.data(), bytes.size(), 0); }
  /// Reads one datagram as a plain (unsealed) ServerPacket, within 2 s; false if none or not one.
  bool receive_plain(proto::ServerPacket* packet) {
    char buffer[2048];
    const ssize_t size = receive(buffer, sizeof buffer);
    return size > 0 && packet->ParseFromArray(buffer, static_cast<int>(size));
  }
  std::uint32_t session_id() const { return session_id_; }
  /// One datagram into `buffer`, waiting at most 2 s: its size, or ≤ 0 if none came.
  ssize_t receive(char* buffer, std::size_t capacity) {
    const timeval timeout{2, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    return ::recv(fd_, buffer, capacity, 0);
  }
  /// The sealed datagram send() would produce next, without sending it.
  std::string sealed(const proto::AgentPacket& packet) {
    std::string bytes = packet.SerializeAsString();
    proto::link_auth::seal(key_, proto::link_auth::Direction::agent_to_server, session_id_, ++sequence_, &bytes);
    return bytes;
  }

 private:
  int fd_ = -1;
  bool bound_ = false;
  std::string team_;
  int number_ = 0;
  std::string nonce_;
  proto::link_auth::Key key_{};
  std::uint32_t session_id_ = 0;
  std::uint64_t sequence_ = 0;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<int> ticks_seen_{0};
  bool any_tick_ = false;
  std::uint64_t last_tick_ = 0;
};

proto::WheelOutput answer_with_motions(int numbers, int wheels) {
  proto::WheelOutput out;
  out.set_tick(0);
  for (int w = 0; w < wheels; ++w) out.add_voltage_v(1.0);
  for (int w = 0; w < wheels; ++w) out.mutable_status()->add_wheel_health(proto::WHEEL_HEALTH_OK);
  proto::Capability* c = out.mutable_status()->mutable_capability();
  c->set_omnidirectional(numbers == 9);
  c->set_speed_scale(0.5);
  for (int i = 0; i < numbers; ++i) c->add_achievable_motions(i % 3 == 0 ? 1.0 : 0.0);
  return out;
}

TEST(AgentLinkChecks, CapabilityHoldsAtMostThreeWholeVectors) {
  // A body has 3 degrees of freedom, so the achievable motions are at most 3 vectors of 3.
  for (int numbers : {0, 8, 9, 10, 12, 30, 150}) {
    const proto::WheelOutput out = answer_with_motions(numbers, 4);
    const bool fits = numbers % 3 == 0 && numbers <= 3 * 3;
    EXPECT_EQ(proto::capability_problem(out.status().capability()) == nullptr, fits) << numbers << " numbers";
    EXPECT_EQ(proto::wheel_output_problem(out, 4) == nullptr, fits) << numbers << " numbers";
  }
}

TEST(AgentLinkChecks, EveryRepeatedFieldAndNumberIsBounded) {
  const proto::WheelOutput good = answer_with_motions(9, 4);
  EXPECT_EQ(proto::wheel_output_problem(good, 4), nullptr);
  EXPECT_NE(proto::wheel_output_problem(good, 3), nullptr) << "4 voltages for 3 wheels";
  proto::WheelOutput bad = good;
  bad.mutable_status()->add_wheel_health(proto::WHEEL_HEALTH_OK);
  EXPECT_NE(proto::wheel_output_problem(bad, 4), nullptr) << "5 wheel health values for 4 wheels";
  bad = good;
  bad.mutable_status()->set_wheel_health(0, static_cast<proto::WheelHealth>(77));
  EXPECT_NE(proto::wheel_output_problem(bad, 4), nullptr) << "an unknown health value";
  bad = good;
  bad.set_voltage_v(2, std::numeric_limits<double>::quiet_NaN());
  EXPECT_NE(proto::wheel_output_problem(bad, 4), nullptr);
  bad = good;
  bad.mutable_status()->mutable_capability()->set_achievable_motions(4, std::numeric_limits<double>::infinity());
  EXPECT_NE(proto::wheel_output_problem(bad, 4), nullptr);
  bad = good;
  bad.mutable_status()->set_estimated_vx_mps(std::numeric_limits<double>::quiet_NaN());
  EXPECT_NE(proto::wheel_output_problem(bad, 4), nullptr);
  bad = good;
  bad.set_kick_speed_mps(-1.0);
  EXPECT_NE(proto::wheel_output_problem(bad, 4), nullptr);

  proto::ControlTick tick;
  for (int w = 0; w < 4; ++w) {
    tick.add_encoder_counts(0);
    tick.add_motor_current_a(0.0);
  }
  EXPECT_EQ(proto::control_tick_problem(tick, 4), nullptr);
  EXPECT_NE(proto::control_tick_problem(tick, 5), nullptr);
  tick.set_gyro_radps(std::numeric_limits<double>::quiet_NaN());
  EXPECT_NE(proto::control_tick_problem(tick, 4), nullptr);
}

TEST(AgentHub, EachRobotIsToldOnceAsItsAgentRegistersWithHowManyHaveOne) {
  const field::WorldSpec spec = scenario_world(3, 1);
  HubConfig config;
  config.token = kToken;
  AgentHub hub = AgentHub::create(config, scenario_slots(spec, 0.001)).value();
  const std::size_t robots = hub.robots().size();
  ASSERT_EQ(robots, 3u);
  std::vector<std::string> told;
  auto notice = [&](const std::string& robot, int registered, int of) {
    told.push_back(robot + " " + std::to_string(registered) + "/" + std::to_string(of));
  };
  // The last robot's agent first, and twice (an agent retries until it hears back).
  std::vector<std::unique_ptr<RawAgent>> agents;
  for (std::size_t k = 0; k < robots; ++k) agents.push_back(std::make_unique<RawAgent>(hub.port()));
  const RobotSlot& last = hub.robots()[robots - 1];
  agents[0]->hello(last.team, last.number);
  agents[0]->hello(last.team, last.number);
  // Nobody else: the wait runs out, having told of the one robot that has an agent.
  EXPECT_FALSE(hub.wait_for_agents(0.3, nullptr, notice).ok());
  const std::string last_name = last.team + " " + std::to_string(last.number);
  ASSERT_EQ(told, std::vector<std::string>{last_name + " 1/3"});
  // The others; a wait that finds every robot with an agent tells of each once.
  for (std::size_t k = 0; k + 1 < robots; ++k) agents[k + 1]->hello(hub.robots()[k].team, hub.robots()[k].number);
  told.clear();
  ASSERT_TRUE(hub.wait_for_agents(5.0, nullptr, notice).ok());
  ASSERT_EQ(told.size(), robots) << ::testing::PrintToString(told);
  EXPECT_EQ(told[0], last_name + " 1/3") << "the robot that had its agent already comes first";
  for (std::size_t k = 0; k + 1 < robots; ++k) {
    const RobotSlot& slot = hub.robots()[k];
    EXPECT_EQ(told[k + 1], slot.team + " " + std::to_string(slot.number) + " " + std::to_string(k + 2) + "/3");
  }
}

TEST(AgentHub, AnswersThatDoNotFitTheRobotAreCountedAndDroppedBeforeTheMonitorSeesThem) {
  const field::WorldSpec spec = scenario_world(1, 1);
  HubConfig config;
  config.token = kToken;
  config.clock.clock = Clock::realtime;  // answers are taken in as they arrive, no deadline to wait for
  AgentHub hub = AgentHub::create(config, scenario_slots(spec, 0.001)).value();
  const int wheels = hub.robots()[0].welcome.robot().axis_angles_rad_size();
  ASSERT_GT(wheels, 0);
  RawAgent agent(hub.port());
  agent.hello("blue", 0);
  ASSERT_TRUE(hub.wait_for_agents(5.0).ok());
  ASSERT_TRUE(agent.welcome());

  field::World world = field::World::create(spec).value();
  HealthMonitor monitor({}, {TeamColor::blue}, {0});
  std::uint64_t dropped_so_far = 0;
  std::uint64_t tick = 0;  // each answer must be newer than the last one taken in
  for (int numbers : {0, 8, 9, 10, 12, 30, 150}) {
    proto::AgentPacket packet;
    *packet.mutable_output() = answer_with_motions(numbers, wheels);
    packet.mutable_output()->set_tick(tick);
    agent.send(packet);
    // Realtime applies the answer to tick k at tick k + 1.
    std::vector<proto::ControlTick> ticks(1);
    ticks[0].set_tick(tick + 1);
    std::vector<proto::WheelOutput> outputs(1);
    bool received[1] = {false};
    // The datagram is on loopback already; give the kernel a moment to queue it.
    for (int attempt = 0; attempt < 200 && !received[0] && hub.robot_counters()[0].malformed == dropped_so_far; ++attempt) {
      hub.exchange(ticks, outputs, received);
      if (!received[0]) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ++tick;
    const bool fits = numbers % 3 == 0 && numbers <= 9;
    if (fits) {
      EXPECT_TRUE(received[0]) << numbers << " numbers: a well-formed answer is used";
      const std::vector<double> last = {0.0};
      const std::vector<std::uint64_t> missed = {0};
      const std::vector<HighLevelCommand> commanded(1);
      Requests requests(world, hub);
      monitor.observe(world, requests, outputs, last, missed, commanded);
      EXPECT_EQ(monitor.records()[0].achievable.cols(), numbers / 3);
    } else {
      EXPECT_FALSE(received[0]) << numbers << " numbers must not reach the monitor";
      EXPECT_EQ(hub.robot_counters()[0].malformed, dropped_so_far + 1) << numbers << " numbers: counted as malformed";
    }
    dropped_so_far = hub.robot_counters()[0].malformed;
  }
  EXPECT_EQ(dropped_so_far, 5u);
}

TEST(AgentHub, LockstepStopsWaitingForAnAgentThatMissesOrIsPersistentlySlow) {
  // Issue #10, defect 7: a dead agent used to cost 17 deadlines, and one answering just
  // under the deadline made the match crawl for ever. Three robots: one prompt, one that
  // never answers, one that answers every tick 20 ms late against a 10 ms budget.
  const field::WorldSpec spec = scenario_world(3, 1);
  HubConfig config;
  config.token = kToken;
  config.clock.clock = Clock::lockstep;
  config.clock.deadline_s = 0.1;
  config.clock.max_consecutive_missed = 3;
  config.clock.slow_answer_budget_s = 0.01;
  config.clock.slow_window_s = 0.3;
  AgentHub hub = AgentHub::create(config, scenario_slots(spec, 0.001)).value();
  const int wheels = hub.robots()[0].welcome.robot().axis_angles_rad_size();
  std::vector<std::unique_ptr<RawAgent>> agents;
  for (std::size_t r = 0; r < hub.robots().size(); ++r) {
    agents.push_back(std::make_unique<RawAgent>(hub.port()));
    agents.back()->hello(hub.robots()[r].team, hub.robots()[r].number);
  }
  ASSERT_TRUE(hub.wait_for_agents(5.0).ok());
  for (auto& agent : agents) ASSERT_TRUE(agent->welcome());
  agents[0]->answer_ticks(wheels, std::chrono::milliseconds(0), false);
  agents[1]->answer_ticks(wheels, std::chrono::milliseconds(0), true);
  agents[2]->answer_ticks(wheels, std::chrono::milliseconds(20), false);

  std::vector<proto::ControlTick> ticks(3);
  std::vector<proto::WheelOutput> outputs(3);
  bool received[3] = {};
  int exchanges = 0;
  for (; exchanges < 200 && (hub.given_up()[1].empty() || hub.given_up()[2].empty()); ++exchanges) {
    for (auto& t : ticks) t.set_tick(static_cast<std::uint64_t>(exchanges));
    std::fill(std::begin(received), std::end(received), false);
    hub.exchange(ticks, outputs, received);
    EXPECT_TRUE(received[0]) << "the prompt agent answers tick " << exchanges;
    if (exchanges == 2) {
      EXPECT_THAT(hub.given_up()[1], ::testing::HasSubstr("missed 3 lockstep deadlines")) << "after exactly 3";
    }
    if (exchanges < 2) {
      EXPECT_TRUE(hub.given_up()[1].empty());
    }
  }
  ASSERT_LT(exchanges, 200);
  EXPECT_THAT(hub.given_up()[2], ::testing::HasSubstr("too slow to wait for"));
  EXPECT_TRUE(hub.given_up()[0].empty());
  // Once given up, an agent gets no more ticks: the others go on at their own pace.
  const int silent_seen = agents[1]->ticks_seen();
  const int slow_seen = agents[2]->ticks_seen();
  for (int k = 0; k < 20; ++k) {
    for (auto& t : ticks) t.set_tick(static_cast<std::uint64_t>(exchanges + k));
    std::fill(std::begin(received), std::end(received), false);
    hub.exchange(ticks, outputs, received);
    EXPECT_TRUE(received[0]);
    EXPECT_FALSE(received[1]);
    EXPECT_FALSE(received[2]);
  }
  EXPECT_EQ(silent_seen, 3);
  EXPECT_EQ(agents[1]->ticks_seen(), silent_seen);
  EXPECT_EQ(agents[2]->ticks_seen(), slow_seen);
  EXPECT_EQ(agents[0]->ticks_seen(), exchanges + 20);
}

TEST(AgentHub, RefusesADeadlineTheAgentsWouldTakeForSilence) {
  HubConfig config;
  config.token = kToken;
  config.clock.deadline_s = kAgentSilenceLimitS;  // the agents would give up on the server while it waits
  const Result<AgentHub> hub = AgentHub::create(config, scenario_slots(scenario_world(1, 1), 0.001));
  ASSERT_FALSE(hub.ok());
  EXPECT_THAT(hub.error().message, ::testing::HasSubstr("at most"));
}

TEST(LinkAuth, ASealedDatagramOpensOnlyWithItsKeyDirectionAndSession) {
  ASSERT_TRUE(proto::link_auth::initialise());
  const proto::link_auth::Key master = proto::link_auth::master_key("token");
  const proto::link_auth::Key key = proto::link_auth::session_key(master, std::string(16, 'a'), std::string(16, 'b'), 7, "blue", 1);
  const proto::link_auth::Key other = proto::link_auth::session_key(master, std::string(16, 'a'), std::string(16, 'c'), 7, "blue", 1);
  std::string datagram = "payload bytes";
  proto::link_auth::seal(key, proto::link_auth::Direction::agent_to_server, 7, 42, &datagram);
  ASSERT_EQ(datagram.size(), 13 + proto::link_auth::kTrailerBytes);
  EXPECT_EQ(proto::link_auth::trailer_session_id(datagram.data(), datagram.size()), 7u);
  std::uint64_t sequence = 0;
  std::size_t payload = 0;
  using proto::link_auth::Direction;
  EXPECT_TRUE(proto::link_auth::open(key, Direction::agent_to_server, 7, datagram.data(), datagram.size(), &sequence, &payload));
  EXPECT_EQ(sequence, 42u);
  EXPECT_EQ(payload, 13u);
  EXPECT_FALSE(proto::link_auth::open(other, Direction::agent_to_server, 7, datagram.data(), datagram.size(), &sequence, &payload));
  EXPECT_FALSE(proto::link_auth::open(key, Direction::server_to_agent, 7, datagram.data(), datagram.size(), &sequence, &payload))
      << "a datagram cannot be reflected back to its sender";
  EXPECT_FALSE(proto::link_auth::open(key, Direction::agent_to_server, 8, datagram.data(), datagram.size(), &sequence, &payload));
  for (std::size_t at = 0; at < datagram.size(); ++at) {
    std::string flipped = datagram;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x01);
    EXPECT_FALSE(proto::link_auth::open(key, Direction::agent_to_server, 7, flipped.data(), flipped.size(), &sequence, &payload))
        << "byte " << at;
  }
  proto::Hello hello;
  hello.set_team("blue");
  hello.set_robot_number(1);
  hello.set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
  hello.set_agent_nonce(proto::link_auth::random_nonce());
  proto::link_auth::sign_hello(master, &hello);
  EXPECT_TRUE(proto::link_auth::hello_is_authentic(master, hello));
  EXPECT_FALSE(proto::link_auth::hello_is_authentic(proto::link_auth::master_key("tokem"), hello));
  hello.set_robot_number(2);
  EXPECT_FALSE(proto::link_auth::hello_is_authentic(master, hello)) << "the MAC covers the robot it claims";
}

// Issue #16: realtime has a defined timing. The hub takes in the answers that came while it
// slept before it sends tick k, so tick k applies the answer to tick k − 1 — never to tick
// k itself, however fast the agent — and the round trip it reports is to the datagram's
// arrival (the kernel's stamp), not to the next tick that reads it.
TEST(AgentHub, RealtimeAppliesTheAnswerToThePreviousTickAndTimesItsArrival) {
  const field::WorldSpec spec = scenario_world(1, 1);
  HubConfig config;
  config.token = kToken;
  config.clock.clock = Clock::realtime;
  config.record_latency = true;
  AgentHub hub = AgentHub::create(config, scenario_slots(spec, 0.001)).value();
  const int wheels = hub.robots()[0].welcome.robot().axis_angles_rad_size();
  RawAgent agent(hub.port());
  agent.hello("blue", 0);
  ASSERT_TRUE(hub.wait_for_agents(5.0).ok());
  ASSERT_TRUE(agent.welcome());
  agent.answer_ticks(wheels, std::chrono::milliseconds(0), false);

  const auto sleep = std::chrono::milliseconds(5);
  constexpr std::uint64_t kTicks = 60;
  std::uint64_t previous = 0;  // ticks whose applied answer was to the tick before
  std::uint64_t taken = 0;     // ticks that applied an answer
  for (std::uint64_t k = 0; k < kTicks; ++k) {
    std::vector<proto::ControlTick> ticks(1);
    ticks[0].set_tick(k);
    std::vector<proto::WheelOutput> outputs(1);
    bool received[1] = {false};
    hub.exchange(ticks, outputs, received);
    if (k == 0) {
      EXPECT_FALSE(received[0]) << "nothing can answer a tick not sent yet";
    }
    if (received[0]) {
      ++taken;
      EXPECT_LT(outputs[0].tick(), k) << "tick " << k << " applied an answer to itself";
      previous += outputs[0].tick() + 1 == k;
    }
    std::this_thread::sleep_for(sleep);
  }
  // The agent answers within microseconds and the hub sleeps 5 ms: on a loaded machine an
  // answer may still miss its period now and then, not one in ten.
  EXPECT_GE(previous, (kTicks - 1) * 9 / 10);
  EXPECT_EQ(hub.robot_counters()[0].answered, taken);
  ASSERT_GE(hub.latencies_s().size(), (kTicks - 1) * 9 / 10);
  std::vector<float> latencies = hub.latencies_s();
  std::sort(latencies.begin(), latencies.end());
  const double median_s = latencies[latencies.size() / 2];
  EXPECT_GT(median_s, 0.0);
  EXPECT_LT(median_s, 0.5 * std::chrono::duration<double>(sleep).count())
      << "the round trip is to the answer's arrival, not to the read 5 ms later";
}

TEST(AgentHub, AnAgentOfTheLastProtocolIsRefusedWithBothVersionsNamed) {
  // Protocol 3 changed the datagrams' tag: an agent built for protocol 2 would have every
  // datagram counted as forged, so its Hello is refused first, saying why.
  const field::WorldSpec spec = scenario_world(1, 1);
  HubConfig config;
  config.token = kToken;
  AgentHub hub = AgentHub::create(config, scenario_slots(spec, 0.001)).value();
  const std::uint32_t current = proto::PROTOCOL_VERSION_CURRENT;
  ASSERT_GE(current, 2u);
  RawAgent old_agent(hub.port());
  old_agent.hello("blue", 0, current - 1);
  EXPECT_FALSE(hub.wait_for_agents(0.3).ok()) << "no agent registered";
  proto::ServerPacket answer;
  ASSERT_TRUE(old_agent.receive_plain(&answer)) << "the refusal goes plain: the agent has no session key";
  ASSERT_TRUE(answer.has_welcome());
  EXPECT_FALSE(answer.welcome().accepted());
  const std::string expected = "protocol version " + std::to_string(current - 1) + " is not supported; this server speaks " +
                               std::to_string(current);
  EXPECT_EQ(answer.welcome().reason(), expected);
  EXPECT_EQ(hub.counters().refused, 1u);
  ASSERT_EQ(hub.refusals().size(), 1u);
  EXPECT_THAT(hub.refusals()[0], ::testing::HasSubstr(expected));
  // The same agent with the current protocol registers.
  RawAgent agent(hub.port());
  agent.hello("blue", 0);
  EXPECT_TRUE(hub.wait_for_agents(5.0).ok());
  EXPECT_TRUE(agent.welcome());
}

TEST(AgentHub, AProcessOnADeadAgentsPortCannotDriveItsRobot) {
  // Issue #10, defect 3: after an agent died, a process that bound the same UDP port was
  // accepted as that robot. Now the session's key, not the endpoint, decides.
  const field::WorldSpec spec = scenario_world(1, 1);
  HubConfig config;
  config.token = kToken;
  config.clock.clock = Clock::realtime;
  AgentHub hub = AgentHub::create(config, scenario_slots(spec, 0.001)).value();
  const int wheels = hub.robots()[0].welcome.robot().axis_angles_rad_size();
  std::uint16_t port = 0;
  std::uint32_t session = 0;
  std::string captured;  // a genuine answer, captured on the wire
  proto::AgentPacket answer;
  answer.mutable_output()->set_tick(0);
  for (int w = 0; w < wheels; ++w) answer.mutable_output()->add_voltage_v(1.0);
  {
    RawAgent agent(hub.port());
    agent.hello("blue", 0);
    ASSERT_TRUE(hub.wait_for_agents(5.0).ok());
    ASSERT_TRUE(agent.welcome());
    port = agent.local_port();
    session = agent.session_id();
    captured = agent.sealed(answer);
    agent.send_raw(captured);
  }  // the agent dies
  std::vector<proto::ControlTick> ticks(1);
  std::vector<proto::WheelOutput> outputs(1);
  bool received[1] = {false};
  for (int attempt = 0; attempt < 200 && !received[0]; ++attempt) {
    hub.exchange(ticks, outputs, received);
    if (!received[0]) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(received[0]) << "the genuine answer is used";
  const std::uint64_t answered = hub.robot_counters()[0].answered;

  RawAgent intruder(hub.port(), port);  // the same port
  ASSERT_TRUE(intruder.bound());
  intruder.send_raw(answer.SerializeAsString());  // plain: outside any session
  std::string forged = answer.SerializeAsString();
  proto::link_auth::seal(proto::link_auth::master_key("guessed"), proto::link_auth::Direction::agent_to_server, session, 99,
                         &forged);
  intruder.send_raw(forged);    // names the session, wrong key
  intruder.send_raw(captured);  // a replay of the genuine datagram
  for (int k = 1; k <= 20; ++k) {
    ticks[0].set_tick(static_cast<std::uint64_t>(k));
    received[0] = false;
    hub.exchange(ticks, outputs, received);
    EXPECT_FALSE(received[0]);
    hub.idle_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(2));
  }
  EXPECT_EQ(hub.robot_counters()[0].answered, answered);
  EXPECT_EQ(hub.counters().unregistered, 1u);
  EXPECT_EQ(hub.counters().forged, 1u);
  EXPECT_EQ(hub.robot_counters()[0].replayed, 1u);
}

}  // namespace
}  // namespace omni::server

namespace omni::server {
namespace {

TEST(LinkAuth, TheReplayWindowTakesEachSequenceNumberOnceEvenOutOfOrder) {
  proto::link_auth::ReplayWindow window;
  EXPECT_FALSE(window.accept(0)) << "0 is never a sequence number";
  EXPECT_TRUE(window.accept(1));
  EXPECT_TRUE(window.accept(3));
  EXPECT_TRUE(window.accept(2)) << "delayed past a newer one: still new";
  EXPECT_FALSE(window.accept(2));
  EXPECT_FALSE(window.accept(3));
  EXPECT_TRUE(window.accept(100));
  EXPECT_EQ(window.newest(), 100u);
  const std::uint64_t oldest_kept = 100 - proto::link_auth::ReplayWindow::kSize + 1;
  EXPECT_FALSE(window.accept(oldest_kept - 1)) << "older than the window: refused, it might be a replay";
  EXPECT_TRUE(window.accept(oldest_kept));
  EXPECT_FALSE(window.accept(oldest_kept));
  EXPECT_TRUE(window.accept(99));
  EXPECT_FALSE(window.accept(100));
  EXPECT_TRUE(window.accept(100 + 1000)) << "a jump clears the window";
  EXPECT_FALSE(window.accept(100 + 1000));
  EXPECT_TRUE(window.accept(100 + 1000 - 1));
}

TEST(LinkChaosSettings, AreParsedWholeAndRangeChecked) {
  Result<LinkChaos> chaos = parse_link_chaos("loss=0.3,duplicate=0.05,delay-ms=2.5,seed=18446744073709551615");
  ASSERT_TRUE(chaos) << chaos.error().message;
  EXPECT_DOUBLE_EQ(chaos.value().loss, 0.3);
  EXPECT_DOUBLE_EQ(chaos.value().duplicate, 0.05);
  EXPECT_DOUBLE_EQ(chaos.value().delay_max_s, 0.0025);
  EXPECT_EQ(chaos.value().seed, 18446744073709551615ull);
  EXPECT_TRUE(chaos.value().enabled());
  EXPECT_FALSE(LinkChaos{}.enabled());
  for (const char* bad : {"loss=1.5", "loss=0.1x", "loss=nan", "duplicate=-0.1", "delay-ms=101", "delay-ms=", "seed=-1",
                          "seed=18446744073709551616", "jitter=3", "loss", ""}) {
    Result<LinkChaos> refused = parse_link_chaos(bad);
    ASSERT_FALSE(refused) << bad;
    EXPECT_THAT(refused.error().message, ::testing::HasSubstr("link chaos")) << bad;
  }
  // The hub refuses what the parser would, when built in code.
  HubConfig config;
  config.token = "t";
  config.chaos.loss = 0.95;
  EXPECT_FALSE(AgentHub::create(config, {}));
  config.chaos.loss = 0.0;
  config.clock.retransmit_after_s = 0.0;
  EXPECT_FALSE(AgentHub::create(config, {}));
}

}  // namespace
}  // namespace omni::server
