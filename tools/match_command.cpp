#include "tools/match_command.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <random>
#include <regex>
#include <thread>

#include <nlohmann/json.hpp>

#include "proto/link_auth.hpp"
#include "replay/tools/html_viewer.hpp"
#include "server/config/match_flags.hpp"
#include "tools/child_process.hpp"
#include "tools/cli_checks.hpp"

namespace omni::tools {
namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void on_interrupt(int) { g_interrupted = 1; }

// What `omniteam match` takes: the match configuration (--config and the flags that
// override it, shared with omniteam-server) and what only this front end does.
struct MatchOptions {
  server::MatchFlags match;
  std::string summary_json;
  bool quiet = false;
  bool html = false;
  std::string agent_binary;  // empty: omniteam-agent next to omniteam
  std::string agent_scheduling = "batch";  // measured faster in lockstep, the same in realtime (README)
};

// The effective configuration handed to the server, in an anonymous memory file
// (memfd_create): nothing on disk, so nothing is left behind whatever ends the launcher —
// a SIGKILLed launcher used to leave its private directory in the temp directory. The
// descriptor is inherited by the server alone (it is closed before any agent starts), which
// reads it as /proc/self/fd/N.
class ConfigMemoryFile {
 public:
  explicit ConfigMemoryFile(const std::string& text) {
    fd_ = ::memfd_create("omniteam-match-config", 0);  // no MFD_CLOEXEC: the server inherits it
    if (fd_ < 0) {
      error_ = std::string("memfd_create: ") + std::strerror(errno);
      return;
    }
    std::size_t written = 0;
    while (written < text.size()) {
      const ssize_t n = ::write(fd_, text.data() + written, text.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        error_ = std::string("write: ") + std::strerror(errno);
        close();
        return;
      }
      written += static_cast<std::size_t>(n);
    }
  }
  ~ConfigMemoryFile() { close(); }
  ConfigMemoryFile(const ConfigMemoryFile&) = delete;
  ConfigMemoryFile& operator=(const ConfigMemoryFile&) = delete;
  bool ok() const { return fd_ >= 0; }
  const std::string& error() const { return error_; }
  /// The path the server opens: its own inherited descriptor.
  std::string path() const { return "/proc/self/fd/" + std::to_string(fd_); }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
  std::string error_;
};

std::filesystem::path own_directory() {
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::current_path() : exe.parent_path();
}

void print_summary(const nlohmann::json& s) {
  if (s.value("stopped", false)) std::printf("\nThe match was stopped at %.1f s of play.", s.value("stopped_at_s", 0.0));
  std::printf("\n%s score: blue (%s) %d : %d yellow (%s)\n", s.value("stopped", false) ? "The" : "Final", s["blue"].get<std::string>().c_str(),
              s["score"]["blue"].get<int>(), s["score"]["yellow"].get<int>(), s["yellow"].get<std::string>().c_str());
  std::string threads;
  if (s.contains("inproc_helper")) {
    const double shared = s["inproc_helper"].value("shared_pieces", 0.0), alone = s["inproc_helper"].value("alone_pieces", 0.0);
    char text[64];
    std::snprintf(text, sizeof text, " on 2 threads, %.0f %% of the work shared", shared + alone > 0 ? 100.0 * shared / (shared + alone) : 0.0);
    threads = text;
  }
  std::printf("%.1f s of play in %.1f s wall: %.1fx real time (%s clock, %s agents%s)\n", s["sim_time_s"].get<double>(),
              s["wall_time_s"].get<double>(), s["real_time_factor"].get<double>(), s["clock"].get<std::string>().c_str(),
              s["agents"].get<std::string>().c_str(), threads.c_str());
  if (!s["goals"].empty()) std::printf("Goals:\n");
  for (const auto& g : s["goals"]) {
    std::printf("  %6.1f s  %-6s %s\n", g["time_s"].get<double>(), g["team"].get<std::string>().c_str(),
                g["detail"].get<std::string>().c_str());
  }
  std::printf("Robots (health changes, slip episodes, missed answers):\n");
  for (const auto& r : s["robots"]) {
    std::string changes;
    for (const auto& h : r["health_events"]) {
      if (h["time_s"].get<double>() == 0.0 && h["state"] == "healthy") continue;
      char part[200];
      std::snprintf(part, sizeof part, "%s%.1f s %s (%s)", changes.empty() ? "" : "; ", h["time_s"].get<double>(),
                    h["state"].get<std::string>().c_str(), h["reason"].get<std::string>().c_str());
      changes += part;
    }
    std::printf("  %-6s %d  %-20s %3d slips, %llu missed%s%s\n", r["team"].get<std::string>().c_str(), r["number"].get<int>(),
                r["state"].get<std::string>().c_str(), r["slip_episodes"].get<int>(),
                static_cast<unsigned long long>(r["missing"].get<std::uint64_t>()), changes.empty() ? "" : "  — ",
                changes.c_str());
  }
  int shown = 0;
  for (const auto& e : s["events"]) {
    const std::string kind = e["kind"];
    if (kind != "adaptation" && kind != "strategy_error" && kind != "fault" && kind != "agent_lost") continue;
    if (shown++ == 0) std::printf("Faults, adaptations and errors:\n");
    std::printf("  %6.1f s  %-14s %s %s\n", e["time_s"].get<double>(), kind.c_str(), e["team"].get<std::string>().c_str(),
                e["detail"].get<std::string>().c_str());
  }
  if (s.contains("vision")) {
    const nlohmann::json& v = s["vision"];
    std::printf("SSL vision: %llu frames × %d camera(s) %s to %s, %llu datagrams, %llu failed sends\n",
                static_cast<unsigned long long>(v["frames"].get<std::uint64_t>()), v["cameras"].get<int>(),
                v["mode"].get<std::string>().c_str(), v["address"].get<std::string>().c_str(),
                static_cast<unsigned long long>(v["datagrams_sent"].get<std::uint64_t>()),
                static_cast<unsigned long long>(v["send_failures"].get<std::uint64_t>()));
  }
  if (s.contains("dropped")) {
    std::printf("Dropped datagrams: %llu unregistered, %llu malformed, %llu oversized, %llu refused hellos\n",
                static_cast<unsigned long long>(s["dropped"]["unregistered"].get<std::uint64_t>()),
                static_cast<unsigned long long>(s["dropped"]["malformed"].get<std::uint64_t>()),
                static_cast<unsigned long long>(s["dropped"]["oversized"].get<std::uint64_t>()),
                static_cast<unsigned long long>(s["dropped"]["refused_hellos"].get<std::uint64_t>()));
  }
}

// "exited with status 3", or "was killed by signal 9 (Killed)" (ChildProcess reports a
// signal as 128 + its number, as a shell does).
std::string how_it_ended(int code) {
  if (code > 128 && code < 128 + NSIG) {
    return "was killed by signal " + std::to_string(code - 128) + " (" + strsignal(code - 128) + ")";
  }
  return "exited with status " + std::to_string(code);
}

// match.omlog -> match.html, next to it.
std::string html_path_for(const std::string& log) {
  std::filesystem::path path(log);
  path.replace_extension(".html");
  return path.string();
}

int run_match(const MatchOptions& o) {
  // The whole configuration is built and checked here, before anything starts.
  Result<server::LoadedConfig> loaded = o.match.configuration();
  if (!loaded) {
    std::cerr << "omniteam match: " << loaded.error().message << "\n";
    return 1;
  }
  if (o.html && loaded.value().config.log().empty()) loaded.value().config.set_log("match.omlog");
  const Result<server::MatchRunOptions> options = server::match_run_options(loaded.value());
  if (!options) {
    std::cerr << "omniteam match: " << options.error().message << "\n";
    return 1;
  }
  if (!o.summary_json.empty()) {
    if (const std::string problem = unwritable_file_problem(o.summary_json); !problem.empty()) {
      std::cerr << "omniteam match: --summary-json: " << problem << "\n";
      return 1;
    }
  }
  const int robots_per_team = options.value().match.robots_per_team;
  const bool process_agents = !options.value().inproc_agents;
  const std::string log = options.value().log_path;
  const std::filesystem::path bin = own_directory();
  const std::string server_binary = (bin / "omniteam-server").string();
  const std::string agent_binary = o.agent_binary.empty() ? (bin / "omniteam-agent").string() : o.agent_binary;
  for (const std::string& path : {server_binary, agent_binary}) {
    if (::access(path.c_str(), X_OK) != 0) {
      std::cerr << "omniteam match: cannot run " << path << "\n";
      return 1;
    }
  }
  // A fresh 128-bit secret per match (libsodium's CSPRNG), never in results.
  if (!proto::link_auth::initialise()) {
    std::cerr << "omniteam match: libsodium cannot be initialised\n";
    return 1;
  }
  const std::string token = proto::link_auth::random_token();
  // The token travels in the environment, never on a command line (readable by every local user).
  const std::vector<std::string> secret_environment = {"OMNITEAM_TOKEN=" + token};
  // The effective configuration goes to the server whole.
  ConfigMemoryFile config(server::to_text(server::effective_match_config(loaded.value().config)));
  if (!config.ok()) {
    std::cerr << "omniteam match: cannot hand the configuration to the server: " << config.error() << "\n";
    return 1;
  }
  const std::string config_path = config.path();
  std::vector<std::string> args = {server_binary, "--match", "--config", config_path};
  if (!o.summary_json.empty()) {
    args.push_back("--summary-json");
    args.push_back(o.summary_json);
  }
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  std::signal(SIGHUP, on_interrupt);  // a closed terminal stops the match like Ctrl-C
  ChildProcess server(args, "match_server", secret_environment);
  config.close();  // the server has its copy of the descriptor; no agent gets one
  if (!server.started()) {
    std::cerr << "omniteam match: cannot start the server: " << server.start_error() << "\n";
    return 1;
  }
  std::vector<std::unique_ptr<ChildProcess>> agents;
  std::vector<std::string> agent_names;
  if (process_agents) {
    // Wait for the server's port, then one agent process per robot.
    while (server.output().find("listening on") == std::string::npos) {
      if (server.poll(nullptr) || g_interrupted) {
        std::cerr << "omniteam match: the server did not start: " << server.errors();
        return 1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    std::smatch match;
    const std::string first = server.output();
    std::regex_search(first, match, std::regex("listening on 127\\.0\\.0\\.1:([0-9]+)"));
    const std::string endpoint = "127.0.0.1:" + match[1].str();
    for (const char* team : {"blue", "yellow"}) {
      for (int n = 0; n < robots_per_team; ++n) {
        agents.push_back(std::make_unique<ChildProcess>(
            std::vector<std::string>{agent_binary, "--server", endpoint, "--team", team, "--robot", std::to_string(n)},
            std::string("agent_") + team + std::to_string(n), secret_environment,
            o.agent_scheduling == "batch" ? Scheduling::batch : Scheduling::normal));
        agent_names.push_back(std::string(team) + " " + std::to_string(n));
        if (!agents.back()->started()) {
          server.signal(SIGINT);
          server.wait(5.0);
          std::cerr << "omniteam match: cannot start the agent of " << agent_names.back() << ": "
                    << agents.back()->start_error() << "\n";
          return 1;
        }
      }
    }
  }
  // Progress: the server's latest progress line, redrawn in place.
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  bool forwarded = false;
  int exit_code = -1;
  std::string shown;
  std::string refused;  // an agent the server refused: the match is not the one asked for
  bool view_shown = false;
  for (;;) {
    const bool ended = server.poll(&exit_code);
    if (!view_shown) {
      // The live view's links, once: the steering one holds the match's token.
      const std::string said = server.output();
      const auto at = said.find("live view: ");
      if (at != std::string::npos && said.find('\n', at) != std::string::npos) {
        std::fprintf(stderr, "omniteam match: %s\n", said.substr(at, said.find('\n', at) - at).c_str());
        view_shown = true;
      }
    }
    if (ended) break;
    for (std::size_t a = 0; a < agents.size() && refused.empty(); ++a) {
      int agent_code = 0;
      // Exit code 2: refused at registration (wrong token, robot taken by another process).
      if (agents[a]->poll(&agent_code) && agent_code == 2) {
        refused = "the server refused the agent of " + agent_names[a] + ": " + agents[a]->errors();
      }
    }
    if ((g_interrupted || !refused.empty()) && !forwarded) {
      server.signal(SIGINT);  // the server stops cleanly and tells the agents
      forwarded = true;
    }
    const std::string out = server.output();
    const auto at = out.rfind("progress: ");
    if (at != std::string::npos && !o.quiet) {
      const std::string line = out.substr(at + 10, out.find('\n', at) - at - 10);
      if (line != shown) {
        shown = line;
        std::fprintf(stderr, tty ? "\r%-100s" : "%s\n", line.c_str());
        std::fflush(stderr);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (tty && !o.quiet) std::fprintf(stderr, "\n");
  for (std::size_t a = 0; a < agents.size(); ++a) {
    const int code = agents[a]->wait(3.0);
    if (code != 0 && refused.empty()) {
      const std::string said = agents[a]->errors();
      std::cerr << "omniteam match: the agent of " << agent_names[a] << " " << how_it_ended(code)
                << (said.empty() ? "\n" : ": " + said + (said.back() == '\n' ? "" : "\n"));
    }
  }
  if (!refused.empty()) {
    std::cerr << "omniteam match: " << refused;
    if (refused.back() != '\n') std::cerr << "\n";
    return 1;
  }
  // 130: the server stopped on our Ctrl-C (or a signal of its own) and still wrote its
  // summary, which says when: shown, and the exit status passed on.
  const bool stopped = exit_code == 130 && server.output().find("summary: ") != std::string::npos;
  if (exit_code != 0 && !stopped) {
    const std::string errors = server.errors();
    const bool killed = exit_code > 128;
    // What the server said, and, when a signal ended it (it says nothing then), that too.
    if (!errors.empty()) std::cerr << "omniteam match: " << errors << (errors.back() == '\n' ? "" : "\n");
    if (errors.empty() || killed) std::cerr << "omniteam match: the server " << how_it_ended(exit_code) << "\n";
    return exit_code;
  }
  const std::string out = server.output();
  const auto at = out.rfind("summary: ");
  if (at == std::string::npos) {
    std::cerr << "omniteam match: the server printed no summary\n";
    return 1;
  }
  const nlohmann::json summary = nlohmann::json::parse(out.substr(at + 9), nullptr, false);
  if (summary.is_discarded()) {
    std::cerr << "omniteam match: the server's summary is not JSON\n";
    return 1;
  }
  print_summary(summary);
  for (const auto& warning : summary.value("warnings", nlohmann::json::array())) {
    std::printf("Warning: %s\n", warning.get<std::string>().c_str());
  }
  if (!o.summary_json.empty()) std::printf("Summary written to %s\n", o.summary_json.c_str());
  if (!log.empty()) {
    std::printf("Match log: %s (%llu bytes; omniteam replay %s)\n", log.c_str(),
                static_cast<unsigned long long>(summary["log"]["bytes"].get<std::uint64_t>()), log.c_str());
  }
  if (o.html) {
    const std::string html = html_path_for(log);
    if (omni::Status s = replay::write_html_viewer(log, html); !s) {
      std::cerr << "omniteam match: the viewer could not be written: " << s.error().message << "\n";
      return 1;
    }
    std::printf("Match viewer: %s (open it in a browser)\n", html.c_str());
  }
  return stopped ? 130 : 0;
}

}  // namespace

void add_match_command(omni::cli::App& app, int* exit_code) {
  auto o = std::make_shared<MatchOptions>();
  omni::cli::App* command = app.add_subcommand("match", "Play a match: a server and one agent process per robot");
  o->match.define(*command, server::MatchFlags::Program::omniteam_match);
  command->add_option("--summary-json", o->summary_json, "Write the summary as JSON to this file");
  command->add_flag("--quiet", o->quiet, "No progress line");
  command->add_option("--agent-binary", o->agent_binary,
                      "Run this firmware for every robot instead of the omniteam-agent next to omniteam");
  command->add_option("--agent-scheduling", o->agent_scheduling,
                      "How the kernel schedules the agent processes: batch (SCHED_BATCH, the default: a woken agent "
                      "does not preempt the server mid-tick) or normal (SCHED_OTHER)")
      ->check(omni::cli::is_member({"normal", "batch"}));
  command->add_flag("--html", o->html, "Also write the match viewer next to the log (the log defaults to match.omlog)");
  command->callback([o, exit_code] { *exit_code = run_match(*o); });
}

}  // namespace omni::tools
