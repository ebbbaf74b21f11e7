#include "strategy/detail/wire.hpp"

#include <cstring>

namespace omni::strategy::wire {
namespace {

template <typename T>
void put(std::string* out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out->append(bytes, sizeof(T));
}

class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  template <typename T>
  bool get(T* value) {
    if (bytes_.size() - at_ < sizeof(T)) return false;
    std::memcpy(value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return true;
  }
  bool get_bool(bool* value) {
    std::uint8_t b = 0;
    if (!get(&b) || b > 1) return false;
    *value = b != 0;
    return true;
  }
  bool done() const { return at_ == bytes_.size(); }
  std::string_view rest() const { return bytes_.substr(at_); }

 private:
  std::string_view bytes_;
  std::size_t at_ = 0;
};

void put_robot(std::string* out, const RobotView& r) {
  put<std::int32_t>(out, r.number);
  put<std::uint8_t>(out, r.present ? 1 : 0);
  for (double v : {r.x_m, r.y_m, r.orientation_rad, r.vx_team_mps, r.vy_team_mps, r.omega_radps}) put(out, v);
}

bool get_robot(Reader& in, RobotView* r) {
  return in.get(&r->number) && in.get_bool(&r->present) && in.get(&r->x_m) && in.get(&r->y_m) &&
         in.get(&r->orientation_rad) && in.get(&r->vx_team_mps) && in.get(&r->vy_team_mps) && in.get(&r->omega_radps);
}

}  // namespace

void encode_team_info(const TeamInfo& info, std::string* out) {
  out->clear();
  put<std::int32_t>(out, info.robots);
  put<std::uint64_t>(out, info.seed);
  out->append(info.team.substr(0, 16));
}

bool decode_team_info(std::string_view bytes, TeamInfo* info) {
  Reader in(bytes);
  if (!in.get(&info->robots) || !in.get(&info->seed)) return false;
  info->team = std::string(in.rest());
  return info->robots >= 0 && static_cast<std::size_t>(info->robots) <= kMaxRobotsPerSide && info->team.size() <= 16;
}

void encode_snapshot(const WorldSnapshot& s, std::string* out) {
  out->clear();
  put(out, s.time_s);
  put<std::uint8_t>(out, static_cast<std::uint8_t>(s.state));
  put<std::uint8_t>(out, s.we_kick ? 1 : 0);
  put<std::int32_t>(out, s.our_goals);
  put<std::int32_t>(out, s.their_goals);
  for (double v : {s.field.length_m, s.field.width_m, s.field.goal_width_m, s.field.defense_area_depth_m,
                   s.field.defense_area_width_m, s.field.robot_radius_m, s.field.ball_radius_m, s.ball.x_m, s.ball.y_m,
                   s.ball.vx_mps, s.ball.vy_mps}) {
    put(out, v);
  }
  put<std::uint32_t>(out, static_cast<std::uint32_t>(s.ours.size()));
  for (const OwnRobotView& r : s.ours) {
    put_robot(out, r);
    put<std::uint8_t>(out, static_cast<std::uint8_t>(r.health));
    put(out, r.speed_scale);
    put<std::uint8_t>(out, r.omnidirectional ? 1 : 0);
  }
  put<std::uint32_t>(out, static_cast<std::uint32_t>(s.theirs.size()));
  for (const RobotView& r : s.theirs) put_robot(out, r);
}

bool decode_snapshot(std::string_view bytes, WorldSnapshot* s) {
  Reader in(bytes);
  std::uint8_t state = 0;
  if (!in.get(&s->time_s) || !in.get(&state) || state > static_cast<std::uint8_t>(GameState::free_kick) ||
      !in.get_bool(&s->we_kick) || !in.get(&s->our_goals) || !in.get(&s->their_goals)) {
    return false;
  }
  s->state = static_cast<GameState>(state);
  for (double* v : {&s->field.length_m, &s->field.width_m, &s->field.goal_width_m, &s->field.defense_area_depth_m,
                    &s->field.defense_area_width_m, &s->field.robot_radius_m, &s->field.ball_radius_m, &s->ball.x_m,
                    &s->ball.y_m, &s->ball.vx_mps, &s->ball.vy_mps}) {
    if (!in.get(v)) return false;
  }
  std::uint32_t count = 0;
  if (!in.get(&count) || count > kMaxRobotsPerSide) return false;
  s->ours.resize(count);
  for (OwnRobotView& r : s->ours) {
    std::uint8_t health = 0;
    if (!get_robot(in, &r) || !in.get(&health) || health > static_cast<std::uint8_t>(RobotHealth::unresponsive) ||
        !in.get(&r.speed_scale) || !in.get_bool(&r.omnidirectional)) {
      return false;
    }
    r.health = static_cast<RobotHealth>(health);
  }
  if (!in.get(&count) || count > kMaxRobotsPerSide) return false;
  s->theirs.resize(count);
  for (RobotView& r : s->theirs) {
    if (!get_robot(in, &r)) return false;
  }
  return in.done();
}

void encode_commands(std::span<const Command> commands, std::string* out) {
  out->clear();
  put<std::uint32_t>(out, static_cast<std::uint32_t>(commands.size()));
  for (const Command& c : commands) {
    put<std::uint8_t>(out, static_cast<std::uint8_t>(c.mode));
    for (double v : {c.vx_robot_mps, c.vy_robot_mps, c.omega_radps, c.target_x_m, c.target_y_m, c.target_orientation_rad,
                     c.max_speed_mps, c.kick_speed_mps}) {
      put(out, v);
    }
    put<std::uint8_t>(out, c.dribbler_on ? 1 : 0);
  }
}

bool decode_commands(std::string_view bytes, std::span<Command> commands) {
  Reader in(bytes);
  std::uint32_t count = 0;
  if (!in.get(&count) || count != commands.size()) return false;
  for (Command& c : commands) {
    std::uint8_t mode = 0;
    if (!in.get(&mode) || mode > static_cast<std::uint8_t>(Command::Mode::target_pose)) return false;
    c.mode = static_cast<Command::Mode>(mode);
    for (double* v : {&c.vx_robot_mps, &c.vy_robot_mps, &c.omega_radps, &c.target_x_m, &c.target_y_m, &c.target_orientation_rad,
                      &c.max_speed_mps, &c.kick_speed_mps}) {
      if (!in.get(v)) return false;
    }
    if (!in.get_bool(&c.dribbler_on)) return false;
  }
  return in.done();
}

void append_frame(Kind kind, std::string_view payload, std::string* out) {
  out->push_back(static_cast<char>(kind));
  put<std::uint32_t>(out, static_cast<std::uint32_t>(payload.size()));
  out->append(payload);
}

}  // namespace omni::strategy::wire
