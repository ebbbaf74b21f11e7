#pragma once
// The match options of the command line, written once for `omniteam match` and
// `omniteam-server --match`: `--config FILE` and the flags that override single fields of
// it. A flag left out leaves the file's value (or the default); a flag given wins.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "server/config/match_config.hpp"
#include "tools/cli_checks.hpp"

namespace omni::server {

class MatchFlags {
 public:
  /// Which program: `omniteam match` takes the match's length (--duration-s, both
  /// halves); omniteam-server takes --half-s (its --duration-s belongs to scenarios).
  enum class Program { omniteam_match, server };

  /// Adds --config and the match flags to `app`. The flags' defaults shown in --help are
  /// the configuration's defaults.
  void define(omni::cli::App& app, Program program);

  /// The configuration: the --config file's (or an empty one), with every flag given on
  /// top. Errors: the file cannot be read or parsed (file, line, column).
  Result<LoadedConfig> configuration() const;

  // The values as parsed (the defaults if not given): the server's scenario mode shares
  // the run flags with matches.
  std::uint64_t seed() const { return seed_; }
  const std::string& clock() const { return clock_; }
  double control_period_ms() const { return control_period_ms_; }
  double deadline_ms() const { return deadline_ms_; }
  double slow_answer_ms() const { return slow_answer_ms_; }
  double retransmit_ms() const { return retransmit_ms_; }
  double register_timeout_s() const { return register_timeout_s_; }

 private:
  // Registers a flag and what it sets when given.
  void on_given(omni::cli::Option* option, std::function<void(proto::MatchConfig&)> set);

  std::string config_path_;
  int robots_per_team_ = 6;
  std::string blue_, yellow_, division_, agents_, clock_, log_, vision_mode_, vision_address_, referee_mode_, referee_address_, blue_control_, yellow_control_, simulation_control_, synchronous_, grsim_, referee_source_, referee_input_;
  int vision_cameras_ = 1;
  int inproc_threads_ = 1;
  int view_port_ = 8090;
  std::string view_address_;
  bool view_paused_ = false;
  double vision_rate_hz_ = 60, vision_drop_ = 0;
  std::uint64_t seed_ = 1;
  double duration_s_ = 0, half_s_ = 0, control_period_ms_ = 1, deadline_ms_ = 500, slow_answer_ms_ = 50,
         retransmit_ms_ = 5, register_timeout_s_ = 20, vision_noise_m_ = 0, vision_noise_rad_ = 0,
         vision_latency_ms_ = 0;
  std::vector<std::string> faults_;
  struct Given {
    omni::cli::Option* option;
    std::function<void(proto::MatchConfig&)> set;
  };
  std::vector<Given> given_;
};

}  // namespace omni::server
