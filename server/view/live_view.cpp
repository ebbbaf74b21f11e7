#include "server/view/live_view.hpp"

#include <sys/random.h>

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "proto/ssl/ssl_simulation_control.pb.h"
#include "server/record/match_log.hpp"
#include "server/ssl/simulation_control_port.hpp"

namespace omni::server::view {
namespace {

using SteadyClock = std::chrono::steady_clock;

Result<std::string> random_token() {
  unsigned char bytes[16];
  std::size_t got = 0;
  while (got < sizeof bytes) {
    const ssize_t n = ::getrandom(bytes + got, sizeof bytes - got, 0);
    if (n <= 0) return Error{"live view: no random bytes for the steering token (getrandom failed)"};
    got += static_cast<std::size_t>(n);
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string token;
  for (unsigned char b : bytes) {
    token += kHex[b >> 4];
    token += kHex[b & 15];
  }
  return token;
}

// Compares without stopping at the first difference.
bool same_secret(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ |= static_cast<unsigned char>(a[i] ^ b[i]);
  return differ == 0;
}

std::string answer_json(bool ok, const std::string& text) {
  return nlohmann::json{{"ok", ok}, {ok ? "message" : "error", text}}.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string metres(double x, double y) {
  char text[64];
  std::snprintf(text, sizeof text, "(%.2f, %.2f) m", x, y);
  return text;
}

}  // namespace

Result<std::unique_ptr<LiveView>> LiveView::open(Setup setup) {
  if (Status s = setup.options.check(); !s) return s.error();
  if (setup.match == nullptr) return Error{"live view: no match"};
  Result<std::string> token = random_token();
  if (!token) return token.error();
  std::unique_ptr<LiveView> view(new LiveView(std::move(setup)));
  view->token_ = std::move(token).value();
  nlohmann::json description = replay::viewer_description(view->setup_.header);
  description["clock"] = to_string(view->setup_.clock);
  description["title"] = "live: " + description["title"].get<std::string>();
  std::ostringstream page;
  replay::ViewerColumns none;
  replay::write_viewer_page(page, replay::ViewerMode::live, std::move(description), none, static_cast<int>(view->setup_.robots.size()));
  LiveView* raw = view.get();
  Result<std::unique_ptr<HttpServer>> server =
      HttpServer::open(view->setup_.options.listen, page.str(), [raw](const HttpRequest& r) { return raw->steer(r); });
  if (!server) return server.error();
  view->server_ = std::move(server).value();
  view->paused_ = view->setup_.options.start_paused;
  view->publish_clock();
  return view;
}

LiveView::LiveView(Setup setup) : setup_(std::move(setup)) {}

LiveView::~LiveView() { server_.reset(); }  // the HTTP thread calls steer(): stopped first

std::string LiveView::watching_link() const {
  ssl::UdpAddress shown = setup_.options.listen;
  shown.port = port();
  if (shown.ipv4 == 0) shown.ipv4 = 0x7f000001u;  // served on every address: this machine's is one
  return "http://" + shown.text() + "/";
}

std::string LiveView::steering_link() const { return watching_link() + "#token=" + token_; }

std::string LiveView::team_name(int robot) const {
  return robot >= 0 && static_cast<std::size_t>(robot) < setup_.robots.size() && setup_.robots[static_cast<std::size_t>(robot)].blue
             ? "blue"
             : "yellow";
}

HttpAnswer LiveView::steer(const HttpRequest& request) {
  const std::string* token = request.header("x-omniteam-token");
  if (token == nullptr || !same_secret(*token, token_)) {
    std::lock_guard lock(mutex_);
    ++stats_.forbidden;
    return {403, "application/json",
            answer_json(false, "steering needs the match's steering token: open the link the server printed at the start")};
  }
  const SteerContext context{setup_.robots, setup_.wheel_counts, setup_.field, setup_.clock};
  Result<SteerAction> action = parse_steering(request.body, context);
  std::lock_guard lock(mutex_);
  if (!action) {
    ++stats_.invalid;
    return {400, "application/json", answer_json(false, action.error().message)};
  }
  if (ended_) return {409, "application/json", answer_json(false, "the match is over")};
  std::vector<SteerAction>& queue = action.value().changes_world() ? world_actions_ : clock_actions_;
  if (queue.size() >= kMaxQueuedActions) {
    ++stats_.busy;
    return {429, "application/json", answer_json(false, "64 steering actions are waiting already")};
  }
  const SteerAction::Kind kind = action.value().kind;
  queue.push_back(action.value());
  if (!action.value().changes_world()) clock_pending_ = true;
  ++stats_.accepted;
  return {200, "application/json",
          answer_json(true, std::string(to_string(kind)) +
                                (action.value().changes_world() && paused_ ? ": queued for the next step (the match is paused)"
                                                                           : ": queued"))};
}

void LiveView::note(std::string text) { notes_.push_back(std::move(text)); }

void LiveView::event(double time_s, const char* kind, const std::string& team, int robot, const std::string& detail) {
  if (events_.size() >= 1000) return;  // between two publications; the log keeps them all
  events_.push_back({std::round(time_s * 1000) / 1000, kind, team, robot, detail});
}

void LiveView::publish_events() {
  if (events_.empty() && notes_.empty()) return;
  nlohmann::json batch = {{"events", std::move(events_)}, {"notes", std::move(notes_)}};
  server_->publish_ordered("events", batch.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  events_ = nlohmann::json::array();
  notes_ = nlohmann::json::array();
}

void LiveView::publish_clock() {
  char speed[32];
  if (setup_.clock == Clock::lockstep && flat_out_) {
    std::snprintf(speed, sizeof speed, "max");
  } else {
    std::snprintf(speed, sizeof speed, "%g", speed_);
  }
  const nlohmann::json clock = {{"clock", to_string(setup_.clock)}, {"paused", paused_.load()}, {"speed", speed},
                                {"rtf", std::round(rtf_ * 100) / 100}, {"ended", ended_}, {"why", ended_why_}};
  server_->publish_latest("clock", clock.dump());
}

void LiveView::publish_frame(const TickRecord* record, const field::World& world) {
  capture_frame(world, *setup_.match, record->outputs, record->commands, record->tick, setup_.control_period, &frame_);
  columns_.clear();
  columns_.add(frame_);
  std::ostringstream out;
  columns_.write_json(out, static_cast<int>(setup_.robots.size()));
  server_->publish_latest("frame", out.str());
  const auto now = SteadyClock::now();
  const double wall = std::chrono::duration<double>(now - last_frame_wall_).count();
  if (last_frame_wall_ != SteadyClock::time_point{} && wall > 0 && !paused_) {
    const double rate = (world.time_s() - last_frame_sim_s_) / wall;
    rtf_ = rtf_ == 0 ? rate : 0.7 * rtf_ + 0.3 * rate;
  }
  if (paused_) rtf_ = 0;
  last_frame_wall_ = now;
  last_frame_sim_s_ = world.time_s();
  frame_due_ = false;
  std::lock_guard lock(mutex_);
  ++stats_.frames;
}

void LiveView::at_vision(const TickRecord& record, const field::World& world) {
  for (const MatchEvent& e : record.events) {
    if (e.kind == EventKind::outside_order) continue;  // up to 60 a second per robot: in the log, not the list
    event(e.time_s, to_string(e.kind), e.team, e.robot, e.detail);
  }
  const auto now = SteadyClock::now();
  const bool due = frame_due_ || paused_ ||
                   std::chrono::duration<double>(now - last_frame_wall_).count() >= 1.0 / setup_.options.frame_rate_hz;
  if (due) {
    publish_frame(&record, world);
    publish_clock();
  }
  publish_events();
}

void LiveView::after_tick(const TickRecord& record, const field::World& world) {
  for (const field::FieldEvent& e : record.field_events) {
    if (e.kind == field::FieldEvent::Kind::fault_applied && e.robot >= 0 && e.robot < world.robot_count()) {
      char detail[64];
      std::snprintf(detail, sizeof detail, "wheel %d: %s", e.wheel + 1, field::to_string(e.fault));
      event(world.time_s(), to_string(EventKind::fault), team_name(e.robot), setup_.match->number_of(e.robot), detail);
    }
  }
  last_tick_ = record.tick;
  ticked_ = true;
}

void LiveView::drain(const field::World& world, Requests& requests) {
  for (std::string& text : pending_steering_) {
    MatchEvent e;
    e.time_s = world.time_s();
    e.kind = EventKind::steering;
    e.detail = std::move(text);
    requests.report(std::move(e));
  }
  pending_steering_.clear();
  std::vector<SteerAction> actions;
  {
    std::lock_guard lock(mutex_);
    actions.swap(world_actions_);
  }
  if (actions.empty()) return;
  std::uint64_t placed = 0, faults = 0;
  for (const SteerAction& a : actions) {
    frame_due_ = true;
    if (a.kind == SteerAction::Kind::fault) {
      const std::string team = team_name(a.robot);
      const int number = setup_.match->number_of(a.robot);
      if (Status s = requests.inject_fault(a.fault, team, number); !s) {
        note("fault refused: " + s.error().message);
      } else {
        ++faults;
        note(team + " " + std::to_string(number) + " wheel " + std::to_string(a.fault.wheel + 1) + ": " +
             field::to_string(a.fault.kind) + " injected");
      }
      continue;
    }
    // A drag: the simulation control's teleport, through the same path.
    proto::ssl::SimulatorCommand command;
    proto::ssl::SimulatorControl& control = *command.mutable_control();
    std::string what;
    if (a.kind == SteerAction::Kind::place_ball) {
      proto::ssl::TeleportBall& ball = *control.mutable_teleport_ball();
      ball.set_x(static_cast<float>(a.x_m));
      ball.set_y(static_cast<float>(a.y_m));
      ball.set_vx(0);
      ball.set_vy(0);
      what = "ball placed at " + metres(a.x_m, a.y_m);
    } else {
      proto::ssl::TeleportRobot& robot = *control.add_teleport_robot();
      const ssl::RobotIdentity& who = setup_.robots[static_cast<std::size_t>(a.robot)];
      robot.mutable_id()->set_id(static_cast<std::uint32_t>(who.number));
      robot.mutable_id()->set_team(who.blue ? proto::ssl::BLUE : proto::ssl::YELLOW);
      robot.set_x(static_cast<float>(a.x_m));
      robot.set_y(static_cast<float>(a.y_m));
      robot.set_orientation(static_cast<float>(a.orientation_rad));
      what = team_name(a.robot) + " " + std::to_string(who.number) + " placed at " + metres(a.x_m, a.y_m);
    }
    google::protobuf::RepeatedPtrField<proto::ssl::SimulatorError> errors;
    ssl::SimulatorTargets targets;
    targets.no_pace = "the live view's speed control sets the pace";
    placed += static_cast<std::uint64_t>(ssl::apply_simulator_command(command, world, setup_.robots, requests, errors, targets));
    if (errors.empty()) {
      note(what);
    } else {
      for (const proto::ssl::SimulatorError& e : errors) note("drag refused: " + e.message());
    }
  }
  std::lock_guard lock(mutex_);
  stats_.placements += placed;
  stats_.faults += faults;
}

void LiveView::update(ClockPace& pace) {
  if (!started_) {
    started_ = true;
    if (setup_.options.start_paused) {
      // Held after the first tick: the page has the kick-off's frame to show.
      pace.paused = true;
      pace.step_ticks = 1;
      pending_steering_.push_back("paused from the start (view.start_paused)");
    }
    flat_out_ = pace.flat_out;
    speed_ = pace.speed;
  }
  const bool was_held = paused_;
  paused_ = pace.paused && pace.step_ticks == 0;
  if (paused_ != was_held) publish_clock();
  if (!clock_pending_.load(std::memory_order_acquire)) return;
  std::vector<SteerAction> actions;
  {
    std::lock_guard lock(mutex_);
    actions.swap(clock_actions_);
    clock_pending_ = false;
    stats_.clock_changes += actions.size();
  }
  char text[128];
  const double now_s = ticked_ ? static_cast<double>(last_tick_ + 1) * setup_.control_period.seconds() : 0.0;
  for (const SteerAction& a : actions) {
    switch (a.kind) {
      case SteerAction::Kind::pause:
        pace.paused = true;
        pace.step_ticks = 0;
        std::snprintf(text, sizeof text, "paused at %.3f s", now_s);
        break;
      case SteerAction::Kind::resume:
        pace.paused = false;
        pace.step_ticks = 0;
        std::snprintf(text, sizeof text, "resumed at %.3f s", now_s);
        break;
      case SteerAction::Kind::step: {
        // Up to and through the next vision tick (where a frame is shown), then whole frames.
        const auto per = static_cast<std::uint64_t>(std::max(1, setup_.ticks_per_vision));
        const std::uint64_t next = ticked_ ? last_tick_ + 1 : 0;
        const std::uint64_t to_vision = (per - next % per) % per + 1;
        pace.paused = true;
        pace.step_ticks += to_vision + static_cast<std::uint64_t>(a.frames - 1) * per;
        std::snprintf(text, sizeof text, "stepped %d frame%s from %.3f s", a.frames, a.frames == 1 ? "" : "s", now_s);
        frame_due_ = true;
        break;
      }
      case SteerAction::Kind::speed:
        pace.flat_out = a.flat_out;
        if (!a.flat_out) pace.speed = a.speed;
        if (a.flat_out) {
          std::snprintf(text, sizeof text, "speed: as fast as possible");
        } else {
          std::snprintf(text, sizeof text, "speed: %g× real time", a.speed);
        }
        break;
      default: continue;
    }
    pending_steering_.emplace_back(text);
    note(text);
  }
  flat_out_ = pace.flat_out;
  speed_ = pace.speed;
  paused_ = pace.paused && pace.step_ticks == 0;
  publish_clock();
  publish_events();
}

void LiveView::finish(const field::World& world, const std::string& why) {
  {
    std::lock_guard lock(mutex_);
    ended_ = true;
  }
  ended_why_ = why;
  paused_ = false;
  char text[160];
  std::snprintf(text, sizeof text, "the match is over at %.2f s: %s", world.time_s(), why.c_str());
  note(text);
  publish_clock();
  publish_events();
}

LiveViewStats LiveView::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace omni::server::view
