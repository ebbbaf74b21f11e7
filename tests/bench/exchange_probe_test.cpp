// The bare exchange probe is the yardstick match_bench and link_bench measure against, so
// it must exchange what it says: every agent answers every tick, from separate processes
// that are all gone when it returns, and it refuses options it cannot honour.

#include <sys/wait.h>

#include <cerrno>
#include <cstdio>

#include <gtest/gtest.h>

#include "bench/exchange_probe.hpp"

namespace omni::bench {
namespace {

TEST(ExchangeProbe, EveryAgentAnswersEveryTickAndNoAgentOutlivesTheProbe) {
  ExchangeProbeOptions options;
  options.agents = 3;
  options.ticks = 400;
  options.control_period_s = 0.002;
  const auto result = run_exchange_probe(options);
  ASSERT_TRUE(result.ok()) << result.error().message;
  const ExchangeProbeResult& r = result.value();
  EXPECT_EQ(r.ticks, options.ticks);
  EXPECT_EQ(r.answers, options.ticks * static_cast<std::uint64_t>(options.agents));
  EXPECT_EQ(r.missing, 0u);
  ASSERT_GT(r.wall_s, 0.0);
  EXPECT_DOUBLE_EQ(r.real_time_factor(), static_cast<double>(options.ticks) * options.control_period_s / r.wall_s);
  EXPECT_GT(r.cpu_s, 0.0);
  // Its CPU is split into user and system time, which make up the whole.
  EXPECT_GE(r.user_s, 0.0);
  EXPECT_GE(r.system_s, 0.0);
  EXPECT_DOUBLE_EQ(r.cpu_s, r.user_s + r.system_s);
  // Every forked agent has been reaped: this process has no child left.
  errno = 0;
  EXPECT_EQ(waitpid(-1, nullptr, WNOHANG), -1);
  EXPECT_EQ(errno, ECHILD);
  const std::string line = describe(r, options.agents);
  EXPECT_NE(line.find("3 agents: 400 ticks"), std::string::npos) << line;
  EXPECT_NE(line.find("0 missing answers"), std::string::npos) << line;
  char split[64];
  std::snprintf(split, sizeof split, "(user %.3f, system %.3f)", r.per_sim_s(r.user_s), r.per_sim_s(r.system_s));
  EXPECT_NE(line.find(split), std::string::npos) << line;
}

TEST(ExchangeProbe, DatagramsOfAnyAllowedSizeAreExchanged) {
  ExchangeProbeOptions options;
  options.agents = 2;
  options.ticks = 50;
  options.request_bytes = 8;
  options.answer_bytes = 4000;
  const auto result = run_exchange_probe(options);
  ASSERT_TRUE(result.ok()) << result.error().message;
  EXPECT_EQ(result.value().answers, 100u);
}

TEST(ExchangeProbe, OptionsItCannotHonourAreRefusedByName) {
  const auto refused = [](ExchangeProbeOptions options, const std::string& name) {
    const Status status = validate(options);
    ASSERT_FALSE(status.ok()) << name;
    EXPECT_NE(status.error().message.find(name), std::string::npos) << status.error().message;
    const auto run = run_exchange_probe(options);
    EXPECT_FALSE(run.ok()) << name;
  };
  ExchangeProbeOptions o;
  o.agents = 0;
  refused(o, "agents");
  o = {};
  o.agents = 257;
  refused(o, "agents");
  o = {};
  o.ticks = 0;
  refused(o, "ticks");
  o = {};
  o.request_bytes = 7;  // no room for the tick number
  refused(o, "request_bytes");
  o = {};
  o.answer_bytes = 65508;
  refused(o, "answer_bytes");
  o = {};
  o.answer_timeout_s = 0.0;
  refused(o, "answer_timeout_s");
  o = {};
  o.control_period_s = -0.001;
  refused(o, "control_period_s");
  EXPECT_TRUE(validate(ExchangeProbeOptions{}).ok());
}

}  // namespace
}  // namespace omni::bench
