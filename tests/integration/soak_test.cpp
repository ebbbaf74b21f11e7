// Soak (issue #10): a full 11 v 11 lockstep match of agent processes with a log, watched
// from outside. What must hold over its length: the server's memory and file descriptors
// do not grow, no log record is lost, and every datagram is accounted for.
//
// In the suite it plays 20 s (8 s in the sanitizer builds, where the same paths run
// several times slower and the memory check is off); bench/soak.sh runs the same test for
// 30 minutes of play (OMNI_SOAK_S=1800).

#include <dirent.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "match_processes.hpp"

namespace omni {
namespace {

using testing_support::server_summary;
using testing_support::start_match_processes;

long resident_kib(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  }
  return -1;
}

int open_descriptors(pid_t pid) {
  const std::string path = "/proc/" + std::to_string(pid) + "/fd";
  DIR* directory = ::opendir(path.c_str());
  if (directory == nullptr) return -1;
  int count = 0;
  while (const dirent* entry = ::readdir(directory)) count += entry->d_name[0] != '.';
  ::closedir(directory);
  return count;
}

double play_seconds() {
  const char* text = std::getenv("OMNI_SOAK_S");
  const double value = text != nullptr ? std::strtod(text, nullptr) : 0.0;
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  constexpr double kSuiteSeconds = 8.0;
#else
  constexpr double kSuiteSeconds = 20.0;
#endif
  return value > 0.0 ? value : kSuiteSeconds;
}

TEST(Soak, ElevenAsideLockstepHoldsMemoryDescriptorsLogRecordsAndDatagrams) {
  constexpr int kPerTeam = 11;
  const double play_s = play_seconds();
  const std::string log = (std::filesystem::temp_directory_path() / ("omniteam_soak_" + std::to_string(::getpid()) + ".omlog")).string();
  char half[32];
  std::snprintf(half, sizeof half, "%.3f", play_s / 2);
  auto processes = start_match_processes(kPerTeam, {"--half-s", half, "--blue", "basic", "--yellow", "formation", "--log", log},
                                         "soak");
  ASSERT_GT(processes.port, 0) << processes.server->errors();
  const pid_t server = processes.server->pid();

  // Start: once play has begun and settled (the first progress line). End: the last sample
  // before the server exits.
  ASSERT_TRUE(processes.server->wait_for_output("progress: t", 120.0)) << processes.server->errors();
  const long start_kib = resident_kib(server);
  const int start_fds = open_descriptors(server);
  long end_kib = start_kib;
  long peak_kib = start_kib;
  int end_fds = start_fds;
  int code = -1;
  const auto limit = std::chrono::steady_clock::now() + std::chrono::duration<double>(120.0 + 2.0 * play_s);
  while (!processes.server->poll(&code) && std::chrono::steady_clock::now() < limit) {
    const long kib = resident_kib(server);
    const int fds = open_descriptors(server);
    if (kib > 0) {
      end_kib = kib;
      peak_kib = std::max(peak_kib, kib);
    }
    if (fds > 0) end_fds = fds;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(processes.server->wait(10.0), 0) << processes.server->errors();
  const nlohmann::json summary = server_summary(*processes.server);
  ASSERT_TRUE(summary.is_object()) << processes.server->output().substr(0, 2000);
  EXPECT_TRUE(summary["finished"].get<bool>());

  // Memory and descriptors: what the server holds after the first second of play is what
  // it holds at the end (a leak of 100 bytes per robot per control tick would be 2 MB/s).
  std::printf("server RSS start %ld KiB, end %ld KiB, peak %ld KiB (whole run: %ld KiB); descriptors %d -> %d\n",
              start_kib, end_kib, peak_kib, processes.server->peak_rss_kib(), start_fds, end_fds);
  EXPECT_GT(start_kib, 0);
#if !defined(__SANITIZE_ADDRESS__)  // ASan's quarantine holds freed memory: RSS grows by design
  EXPECT_LT(end_kib - start_kib, 4 * 1024) << "the server's memory grew during play";
#endif
  EXPECT_LE(end_fds, start_fds) << "the server's open descriptors grew during play";

  // Datagrams: every one an agent numbered was taken (loopback loses nothing), and no tick
  // went unanswered.
  std::uint64_t sent = 0;
  std::uint64_t authentic = 0;
  for (const auto& robot : summary["robots"]) {
    const nlohmann::json& p = robot["packets"];
    SCOPED_TRACE(robot["team"].get<std::string>() + " " + std::to_string(robot["number"].get<int>()));
    EXPECT_EQ(p["missing"].get<int>(), 0);
    EXPECT_EQ(p["replayed"].get<int>(), 0);
    EXPECT_EQ(p["sequence_high"].get<std::uint64_t>(), p["authentic"].get<std::uint64_t>() + p["chaos"]["dropped_in"].get<std::uint64_t>());
    sent += p["sequence_high"].get<std::uint64_t>();
    authentic += p["authentic"].get<std::uint64_t>();
  }
  std::printf("agents sent %llu datagrams, the server took %llu\n", static_cast<unsigned long long>(sent),
              static_cast<unsigned long long>(authentic));

  // The log: every record the writer wrote reads back, and it is complete.
  const std::uint64_t written = summary["log"]["records"].get<std::uint64_t>();
  tools::ChildProcess replay({OMNITEAM, "replay", log, "--summary-json", "-"}, "soak_replay");
  ASSERT_EQ(replay.wait(120.0), 0) << replay.errors();
  const nlohmann::json read = nlohmann::json::parse(replay.output(), nullptr, false);
  ASSERT_TRUE(read.is_object()) << replay.output().substr(0, 500);
  EXPECT_TRUE(read["log"]["complete"].get<bool>());
  EXPECT_EQ(read["log"]["records"].get<std::uint64_t>(), written) << "log records lost";
  EXPECT_EQ(read["frames"].get<std::uint64_t>(), summary["log"]["frames"].get<std::uint64_t>());
  std::printf("log: %llu records written, %llu read back\n", static_cast<unsigned long long>(written),
              static_cast<unsigned long long>(read["log"]["records"].get<std::uint64_t>()));
  for (auto& agent : processes.agents) EXPECT_EQ(agent->wait(10.0), 0);
  std::filesystem::remove(log);
}

}  // namespace
}  // namespace omni
