#include "server/config/match_flags.hpp"

#include "tools/cli_checks.hpp"

namespace omni::server {

void MatchFlags::on_given(omni::cli::Option* option, std::function<void(proto::MatchConfig&)> set) {
  given_.push_back({option, std::move(set)});
}

void MatchFlags::define(omni::cli::App& app, Program program) {
  // The defaults shown are the configuration's.
  const proto::MatchConfig d = default_match_config();
  robots_per_team_ = static_cast<int>(d.robots_per_team());
  blue_ = d.blue().strategy();
  yellow_ = d.yellow().strategy();
  division_ = d.field().division();
  agents_ = d.agents();
  inproc_threads_ = static_cast<int>(d.inproc_threads());
  clock_ = d.clock().clock();
  seed_ = d.seed();
  half_s_ = d.referee().half_s();
  duration_s_ = 2 * half_s_;
  control_period_ms_ = d.clock().control_period_ms();
  deadline_ms_ = d.clock().deadline_ms();
  slow_answer_ms_ = d.clock().slow_answer_ms();
  retransmit_ms_ = d.clock().retransmit_ms();
  register_timeout_s_ = d.clock().register_timeout_s();
  vision_mode_ = d.ssl().vision().mode();
  referee_mode_ = d.ssl().referee().mode();
  referee_source_ = d.referee().source();
  vision_cameras_ = static_cast<int>(d.ssl().vision().cameras());
  vision_rate_hz_ = d.ssl().vision().rate_hz();

  app.add_option("--config", config_path_,
                 "Match configuration file (protobuf text format, proto/match_config.proto); flags given override it");
  on_given(app.add_option("--robots-per-team", robots_per_team_, "Robots per team")->check(omni::cli::range(1, 11))->capture_default_str(),
           [this](proto::MatchConfig& c) { c.set_robots_per_team(static_cast<std::uint32_t>(robots_per_team_)); });
  on_given(app.add_option("--blue", blue_, "Blue's strategy: idle, formation, basic, a plug-in's path, or external (outside software, SSL simulation protocol)")->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_blue()->set_strategy(blue_); });
  on_given(app.add_option("--yellow", yellow_, "Yellow's strategy")->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_yellow()->set_strategy(yellow_); });
  if (program == Program::omniteam_match) {
    on_given(app.add_option("--duration-s", duration_s_, "Length of the match [s of sim time], two halves")
                 ->check(tools::finite_number(0.0, 1e6, true))
                 ->capture_default_str(),
             [this](proto::MatchConfig& c) { c.mutable_referee()->set_half_s(duration_s_ / 2); });
  } else {
    on_given(app.add_option("--half-s", half_s_, "Match: length of each half [s]")
                 ->check(tools::finite_number(0.0, 5e5, true))
                 ->capture_default_str(),
             [this](proto::MatchConfig& c) { c.mutable_referee()->set_half_s(half_s_); });
  }
  on_given(app.add_option("--clock", clock_, "lockstep (deterministic, fast) or realtime")
               ->check(omni::cli::is_member({"lockstep", "realtime"}))
               ->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_clock()->set_clock(clock_); });
  on_given(app.add_option("--control-period-ms", control_period_ms_, "Control period [ms], a whole number of 1 ms physics steps")
               ->check(tools::finite_number(1.0, 100.0))
               ->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_clock()->set_control_period_ms(control_period_ms_); });
  on_given(app.add_option("--seed", seed_, "Seed: world, sensors, strategies, vision noise")->check(tools::whole_u64())->capture_default_str(),
           [this](proto::MatchConfig& c) { c.set_seed(seed_); });
  on_given(app.add_option("--register-timeout-s", register_timeout_s_, "Wait this long for every agent to register [s]")
               ->check(tools::finite_number(0.0, 3600.0, true))
               ->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_clock()->set_register_timeout_s(register_timeout_s_); });
  on_given(app.add_option("--deadline-ms", deadline_ms_,
                          "Lockstep: wait this long for every answer [ms]; at most half the agents' 1 s silence limit")
               ->check(tools::finite_number(1.0, 500.0))
               ->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_clock()->set_deadline_ms(deadline_ms_); });
  on_given(app.add_option("--slow-answer-ms", slow_answer_ms_,
                          "Lockstep: an agent whose every answer over 1 s takes longer than this is taken out [ms]")
               ->check(tools::finite_number(1.0, 500.0))
               ->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_clock()->set_slow_answer_ms(slow_answer_ms_); });
  on_given(app.add_option("--retransmit-ms", retransmit_ms_,
                          "Lockstep: resend a tick not answered after this long, then after twice as long, … [ms]")
               ->check(tools::finite_number(1.0, 500.0))
               ->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_clock()->set_retransmit_ms(retransmit_ms_); });
  on_given(app.add_option("--fault", faults_, "team:robot:motorN:kind@Ts, e.g. blue:2:motor1:open@30s (repeatable; replaces the file's)"),
           [this](proto::MatchConfig& c) {
             c.clear_faults();
             for (const std::string& f : faults_) c.add_faults(f);
           });
  on_given(app.add_option("--division", division_, "Field: a or b")->check(omni::cli::is_member({"a", "b"}))->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_field()->set_division(division_); });
  on_given(app.add_option("--agents", agents_, "process (one omniteam-agent each) or inproc (same code, no sockets)")
               ->check(omni::cli::is_member({"process", "inproc"}))
               ->capture_default_str(),
           [this](proto::MatchConfig& c) { c.set_agents(agents_); });
  on_given(app.add_option("--inproc-threads", inproc_threads_,
                          "In-process agents: 2 runs half of the robots on a second thread (same results, a second core busy)")
               ->check(omni::cli::range(1, 2))
               ->capture_default_str(),
           [this](proto::MatchConfig& c) { c.set_inproc_threads(static_cast<std::uint32_t>(inproc_threads_)); });
  on_given(app.add_option("--vision-noise-m", vision_noise_m_, "Seeded noise on what strategies see, std dev [m]")
               ->check(tools::finite_number(0.0, 1.0)),
           [this](proto::MatchConfig& c) { c.mutable_realism()->set_vision_noise_m(vision_noise_m_); });
  on_given(app.add_option("--vision-noise-rad", vision_noise_rad_, "Seeded noise on the orientations strategies see [rad]")
               ->check(tools::finite_number(0.0, 1.0)),
           [this](proto::MatchConfig& c) { c.mutable_realism()->set_vision_noise_rad(vision_noise_rad_); });
  on_given(app.add_option("--vision-latency-ms", vision_latency_ms_, "Delay of what strategies see [ms], in whole 1/60 s frames")
               ->check(tools::finite_number(0.0, 1000.0)),
           [this](proto::MatchConfig& c) { c.mutable_realism()->set_vision_latency_ms(vision_latency_ms_); });
  on_given(app.add_option("--vision", vision_mode_,
                          "SSL-Vision output: off, unicast (to 127.0.0.1:10020) or multicast (224.5.23.2:10020; opt-in)")
               ->check(omni::cli::is_member({"off", "unicast", "multicast"}))
               ->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_ssl()->mutable_vision()->set_mode(vision_mode_); });
  on_given(app.add_option("--vision-address", vision_address_, "SSL-Vision output to this IPv4 address:port instead"),
           [this](proto::MatchConfig& c) { c.mutable_ssl()->mutable_vision()->set_address(vision_address_); });
  on_given(app.add_option("--vision-cameras", vision_cameras_, "SSL-Vision output: 1, 2, 4 or 8 cameras over the field")
               ->check(omni::cli::is_member({1, 2, 4, 8}))
               ->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_ssl()->mutable_vision()->set_cameras(static_cast<std::uint32_t>(vision_cameras_)); });
  on_given(app.add_option("--vision-rate-hz", vision_rate_hz_, "SSL-Vision output: frames per camera per second of sim time")
               ->check(tools::finite_number(0.001, 1000.0))
               ->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_ssl()->mutable_vision()->set_rate_hz(vision_rate_hz_); });
  on_given(app.add_option("--vision-drop", vision_drop_, "SSL-Vision output: each detection left out with this probability")
               ->check(tools::finite_number(0.0, 1.0)),
           [this](proto::MatchConfig& c) { c.mutable_realism()->set_vision_drop_probability(vision_drop_); });
  on_given(app.add_option("--referee-output", referee_mode_,
                          "The referee's SSL Referee messages: off, unicast (to 127.0.0.1:10003) or multicast (224.5.23.1:10003)")
               ->check(omni::cli::is_member({"off", "unicast", "multicast"}))
               ->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_ssl()->mutable_referee()->set_mode(referee_mode_); });
  on_given(app.add_option("--referee-address", referee_address_, "Referee messages to this IPv4 address:port instead"),
           [this](proto::MatchConfig& c) { c.mutable_ssl()->mutable_referee()->set_address(referee_address_); });
  on_given(app.add_option("--blue-control", blue_control_, "An external blue team's robot control port (IPv4 address:port; 127.0.0.1:10301)"),
           [this](proto::MatchConfig& c) { c.mutable_ssl()->set_blue_control(blue_control_); });
  on_given(app.add_option("--yellow-control", yellow_control_, "An external yellow team's robot control port (127.0.0.1:10302)"),
           [this](proto::MatchConfig& c) { c.mutable_ssl()->set_yellow_control(yellow_control_); });
  on_given(app.add_option("--simulation-control", simulation_control_,
                          "Take the SSL simulation protocol's teleports on this IPv4 address:port (e.g. 127.0.0.1:10300; off)"),
           [this](proto::MatchConfig& c) { c.mutable_ssl()->set_simulation_control(simulation_control_); });
  on_given(app.add_option("--synchronous", synchronous_,
                          "Let an SSL simulation protocol client step the match: its SimulationSyncRequests on this IPv4 "
                          "address:port (e.g. 127.0.0.1:10310; off; lockstep)"),
           [this](proto::MatchConfig& c) { c.mutable_ssl()->set_synchronous(synchronous_); });
  on_given(app.add_option("--grsim", grsim_, "Take grSim's command packets on this IPv4 address:port (e.g. 127.0.0.1:20011; off)"),
           [this](proto::MatchConfig& c) { c.mutable_ssl()->set_grsim(grsim_); });
  on_given(app.add_option("--referee", referee_source_, "builtin (omniteam's referee) or external (an outside game controller's messages; realtime)")
               ->check(omni::cli::is_member({"builtin", "external"}))
               ->capture_default_str(),
           [this](proto::MatchConfig& c) { c.mutable_referee()->set_source(referee_source_); });
  on_given(app.add_option("--referee-input", referee_input_, "With --referee external: read the game controller's messages here (127.0.0.1:10003)"),
           [this](proto::MatchConfig& c) { c.mutable_ssl()->set_referee_input(referee_input_); });
  on_given(app.add_option("--view", view_port_,
                          "Serve the live view on 127.0.0.1:PORT (0: any free port); the link printed at the start steers")
               ->check(omni::cli::range(0, 65535)),
           [this](proto::MatchConfig& c) { c.mutable_view()->set_listen("127.0.0.1:" + std::to_string(view_port_)); });
  on_given(app.add_option("--view-address", view_address_, "Serve the live view on this IPv4 address:port instead (e.g. 0.0.0.0:8090)"),
           [this](proto::MatchConfig& c) { c.mutable_view()->set_listen(view_address_); });
  on_given(app.add_flag("--view-paused", view_paused_, "With --view: hold the clock from the start until the page resumes it"),
           [this](proto::MatchConfig& c) { c.mutable_view()->set_start_paused(view_paused_); });
  on_given(app.add_option("--log", log_, "Write the match log here (.omlog), for omniteam replay"),
           [this](proto::MatchConfig& c) { c.set_log(log_); });
}

Result<LoadedConfig> MatchFlags::configuration() const {
  LoadedConfig loaded;
  if (!config_path_.empty()) {
    Result<LoadedConfig> read = read_match_config(config_path_);
    if (!read) return read.error();
    loaded = std::move(read).value();
  }
  for (const Given& g : given_) {
    if (g.option->count() > 0) g.set(loaded.config);
  }
  return loaded;
}

}  // namespace omni::server
