#pragma once
// The live view (`--view PORT`, `view.listen`): the match as it runs, in a browser, with no
// install. The server serves the viewer page (replay/viewer, live mode) and streams to it:
//   "frame"   the world as the log captures it, at most view.frame_rate_hz per wall second
//             (a slow browser skips frames; the tick never waits for one)
//   "clock"   lockstep or realtime, paused or not, the speed, the real-time factor
//   "events"  the match's events as they happen, and what each steering action did
// Steering (POST /steer, steering.hpp) needs the match's steering token — a random one per
// match, in the link printed at the start (http://127.0.0.1:PORT/#token=…; the fragment
// never reaches a server log); without it the page watches and every steer is refused (403).
//   drags of the ball and robots go through the simulation control's teleports
//     (ssl::apply_simulator_command) in the command phase, so the tick loop records them as
//     outside_placement events and --verify makes them again;
//   faults go through Requests::inject_fault (recorded as outside_fault, re-made too);
//   pause, resume, single step and speed change the clock's pace (PaceControl) — not what
//     the match computes: a lockstep match paused, stepped or slowed gives the same state
//     hash — and are logged as steering events.
// Threads: the HTTP server has its own; the tick thread publishes (never blocking on a
// browser) and takes the queued steering at its command phase and before each tick.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/result.hpp"
#include "proto/match_log.pb.h"
#include "replay/viewer/viewer_page.hpp"
#include "server/match/match.hpp"
#include "server/match/match_setup.hpp"
#include "server/runtime/clock_driver.hpp"
#include "server/runtime/tick_record.hpp"
#include "server/view/http_server.hpp"
#include "server/view/steering.hpp"

namespace omni::server::view {

/// At most this many steering actions wait for the tick thread; more are answered 429.
inline constexpr std::size_t kMaxQueuedActions = 64;

struct LiveViewStats {
  std::uint64_t frames = 0;     ///< frames published
  std::uint64_t accepted = 0;   ///< steering actions queued
  std::uint64_t forbidden = 0;  ///< refused: no or wrong token
  std::uint64_t invalid = 0;    ///< refused: not a valid action (the answer said why)
  std::uint64_t busy = 0;       ///< refused: kMaxQueuedActions were waiting
  std::uint64_t placements = 0; ///< drags applied
  std::uint64_t faults = 0;     ///< faults injected
  std::uint64_t clock_changes = 0;  ///< pauses, resumes, steps, speeds applied
};

class LiveView final : public TickObserver, public RequestSource, public PaceControl {
 public:
  struct Setup {
    ViewOptions options;
    proto::log::LogHeader header;   ///< the match's (the page's description)
    const Match* match = nullptr;
    std::vector<ssl::RobotIdentity> robots;  ///< who each world robot is
    std::vector<int> wheel_counts;           ///< per world robot
    field::FieldSpec field;
    Clock clock = Clock::lockstep;
    ControlPeriod control_period = ControlPeriod::one_millisecond();
    int ticks_per_vision = 17;  ///< a step's frame, in control ticks
  };
  /// Starts serving. Errors: the address cannot be bound; no random source for the token.
  static Result<std::unique_ptr<LiveView>> open(Setup setup);
  ~LiveView() override;

  /// The page with the steering token: http://ADDRESS:PORT/#token=…
  std::string steering_link() const;
  /// The page for watching only.
  std::string watching_link() const;
  std::uint16_t port() const { return server_->port(); }

  void at_vision(const TickRecord& record, const field::World& world) override;
  void after_tick(const TickRecord& record, const field::World& world) override;
  void drain(const field::World& world, Requests& requests) override;
  void update(ClockPace& pace) override;
  /// The match is over (why): the page is told, with the last frame.
  void finish(const field::World& world, const std::string& why);

  LiveViewStats stats() const;
  HttpStats http_stats() const { return server_->stats(); }

 private:
  explicit LiveView(Setup setup);
  HttpAnswer steer(const HttpRequest& request);  // the HTTP thread's
  void publish_frame(const TickRecord* record, const field::World& world);
  void publish_clock();
  void publish_events();
  void note(std::string text);
  void event(double time_s, const char* kind, const std::string& team, int robot, const std::string& detail);
  std::string team_name(int robot) const;

  Setup setup_;
  std::string token_;
  std::unique_ptr<HttpServer> server_;

  // Handed from the HTTP thread to the tick thread.
  mutable std::mutex mutex_;
  std::vector<SteerAction> world_actions_;
  std::vector<SteerAction> clock_actions_;
  std::atomic<bool> clock_pending_{false};
  LiveViewStats stats_;

  // The tick thread's.
  replay::WorldFrame frame_;
  replay::ViewerColumns columns_;
  std::vector<std::string> pending_steering_;  // steering events to report at the next command phase
  nlohmann::json events_ = nlohmann::json::array();
  nlohmann::json notes_ = nlohmann::json::array();
  std::chrono::steady_clock::time_point last_frame_wall_{};
  double last_frame_sim_s_ = 0;
  double rtf_ = 0;
  std::atomic<bool> paused_{false};  // the HTTP thread reads it for its answers
  bool flat_out_ = true;
  double speed_ = 1.0;
  bool ended_ = false;
  std::string ended_why_;
  bool frame_due_ = true;
  bool started_ = false;     // update() has run once (start_paused applied)
  bool ticked_ = false;      // a tick has run
  std::uint64_t last_tick_ = 0;  // the next vision frame is published whatever the rate (a step's, a drag's)
};

}  // namespace omni::server::view
