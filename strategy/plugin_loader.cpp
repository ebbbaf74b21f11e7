#include "strategy/plugin_loader.hpp"

#include <dlfcn.h>

#include <stdexcept>
#include <vector>

#include "omniteam/strategy_plugin.h"
#include "strategy/process_strategy.hpp"
#include "strategy/registry.hpp"

namespace omni::strategy {
namespace {

class PluginStrategy final : public Strategy {
 public:
  PluginStrategy(void* library, const omniteam_strategy* table) : library_(library), table_(table) {}
  ~PluginStrategy() override {
    if (state_ != nullptr) table_->destroy(state_);
    dlclose(library_);
  }
  PluginStrategy(const PluginStrategy&) = delete;
  PluginStrategy& operator=(const PluginStrategy&) = delete;

  void configure(const TeamInfo& info) override {
    state_ = table_->create(info.team.c_str(), info.robots, static_cast<unsigned long long>(info.seed));
    if (state_ == nullptr) throw std::runtime_error(std::string(table_->name) + ": create() failed");
  }

  void tick(const WorldSnapshot& s, std::span<Command> commands) override {
    if (state_ == nullptr) throw std::runtime_error("the plug-in was not created");
    auto convert = [](const RobotView& r, omniteam_robot* out) {
      out->number = r.number;
      out->present = r.present ? 1 : 0;
      out->x_m = r.x_m;
      out->y_m = r.y_m;
      out->orientation_rad = r.orientation_rad;
      out->vx_team_mps = r.vx_team_mps;
      out->vy_team_mps = r.vy_team_mps;
      out->omega_radps = r.omega_radps;
    };
    ours_.resize(s.ours.size());
    theirs_.resize(s.theirs.size());
    for (std::size_t i = 0; i < s.ours.size(); ++i) {
      convert(s.ours[i], &ours_[i]);
      ours_[i].health = static_cast<int>(s.ours[i].health);
      ours_[i].speed_scale = s.ours[i].speed_scale;
      ours_[i].omnidirectional = s.ours[i].omnidirectional ? 1 : 0;
    }
    for (std::size_t i = 0; i < s.theirs.size(); ++i) convert(s.theirs[i], &theirs_[i]);
    omniteam_snapshot snapshot{};
    snapshot.time_s = s.time_s;
    snapshot.state = static_cast<int>(s.state);
    snapshot.we_kick = s.we_kick ? 1 : 0;
    snapshot.our_goals = s.our_goals;
    snapshot.their_goals = s.their_goals;
    snapshot.field_length_m = s.field.length_m;
    snapshot.field_width_m = s.field.width_m;
    snapshot.goal_width_m = s.field.goal_width_m;
    snapshot.defense_area_depth_m = s.field.defense_area_depth_m;
    snapshot.defense_area_width_m = s.field.defense_area_width_m;
    snapshot.ball_x_m = s.ball.x_m;
    snapshot.ball_y_m = s.ball.y_m;
    snapshot.ball_vx_mps = s.ball.vx_mps;
    snapshot.ball_vy_mps = s.ball.vy_mps;
    snapshot.our_count = static_cast<int>(ours_.size());
    snapshot.ours = ours_.data();
    snapshot.their_count = static_cast<int>(theirs_.size());
    snapshot.theirs = theirs_.data();
    out_.assign(commands.size(), omniteam_command{});
    char error[256] = {};
    if (table_->tick(state_, &snapshot, out_.data(), static_cast<int>(out_.size()), error, sizeof error) != 0) {
      error[sizeof error - 1] = '\0';
      throw std::runtime_error(std::string(table_->name) + ": " + (error[0] ? error : "tick reported an error"));
    }
    for (std::size_t i = 0; i < commands.size(); ++i) {
      const omniteam_command& c = out_[i];
      Command& d = commands[i];
      d.mode = c.mode == OMNITEAM_TARGET_POSE ? Command::Mode::target_pose : Command::Mode::velocity;
      d.vx_robot_mps = c.vx_robot_mps;
      d.vy_robot_mps = c.vy_robot_mps;
      d.omega_radps = c.omega_radps;
      d.target_x_m = c.target_x_m;
      d.target_y_m = c.target_y_m;
      d.target_orientation_rad = c.target_orientation_rad;
      d.max_speed_mps = c.max_speed_mps > 0 ? c.max_speed_mps : 2.0;
      d.kick_speed_mps = c.kick_speed_mps;
      d.dribbler_on = c.dribbler_on != 0;
    }
  }

 private:
  void* library_;
  const omniteam_strategy* table_;
  void* state_ = nullptr;
  std::vector<omniteam_robot> ours_;
  std::vector<omniteam_robot> theirs_;
  std::vector<omniteam_command> out_;
};

}  // namespace

Result<std::unique_ptr<Strategy>> load_plugin(const std::string& path) {
  void* library = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (library == nullptr) {
    const char* reason = dlerror();
    return Error{"strategy library '" + path + "' cannot be loaded: " + (reason ? reason : "unknown reason")};
  }
  using Entry = const omniteam_strategy* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(library, "omniteam_strategy_entry"));
  if (entry == nullptr) {
    dlclose(library);
    return Error{"strategy library '" + path + "' has no entry point omniteam_strategy_entry()"};
  }
  const omniteam_strategy* table = entry();
  if (table == nullptr) {
    dlclose(library);
    return Error{"strategy library '" + path + "': omniteam_strategy_entry() returned NULL"};
  }
  // Versions 1 and 2 share one layout (2 only renamed the velocities by frame).
  if (table->abi_version < OMNITEAM_STRATEGY_ABI_OLDEST || table->abi_version > OMNITEAM_STRATEGY_ABI_VERSION) {
    const int version = table->abi_version;
    dlclose(library);
    return Error{"strategy library '" + path + "' was built for ABI version " + std::to_string(version) +
                 "; this omniteam loads versions " + std::to_string(OMNITEAM_STRATEGY_ABI_OLDEST) + " to " +
                 std::to_string(OMNITEAM_STRATEGY_ABI_VERSION) + " (rebuild it against this omniteam's strategy_plugin.h)"};
  }
  if (table->create == nullptr || table->destroy == nullptr || table->tick == nullptr || table->name == nullptr) {
    dlclose(library);
    return Error{"strategy library '" + path + "': its function table is incomplete"};
  }
  return std::unique_ptr<Strategy>(std::make_unique<PluginStrategy>(library, table));
}

bool is_plugin_path(const std::string& name_or_path) {
  return name_or_path.find('/') != std::string::npos ||
         (name_or_path.size() > 3 && name_or_path.compare(name_or_path.size() - 3, 3, ".so") == 0);
}

Result<std::unique_ptr<Strategy>> make_strategy(const std::string& name_or_path) {
  // A plug-in never runs inside the caller: its own process shares nothing but a socket.
  return is_plugin_path(name_or_path) ? start_plugin_process(name_or_path) : make_builtin(name_or_path);
}

}  // namespace omni::strategy
