#include "field/world.hpp"

#include "core/checks.hpp"
#include "core/exact_math.hpp"
#include "core/helper_thread.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <string>

#include <box2d/box2d.h>

#include "field/detail/ball_model.hpp"
#include "field/detail/box2d_polygon_aabb.hpp"
#include "field/detail/box2d_collide_polygons.hpp"
#include "field/detail/box2d_synchronize.hpp"
#include "field/detail/box2d_timer.hpp"
#include "field/detail/sensor_model.hpp"
#include "field/detail/wheel_model.hpp"

namespace omni::field {
namespace {

// What a fixture belongs to, for the contact listener.
enum class BodyKind : std::uintptr_t { wall = 1, robot = 2, ball = 3 };

constexpr double kPi = std::numbers::pi;

// Encoder counts per radian of the wheel (the encoder sits on the motor shaft).
double counts_per_wheel_rad(const RobotSpec& spec) {
  return spec.encoder.counts_per_motor_rev * spec.motor.gear_ratio / (2 * kPi);
}
// Box2D keeps polygons a skin of b2_polygonRadius apart; we shrink our polygons by it so
// that the outline that touches things is the one the spec gives.
constexpr double kPolygonSkin_m = b2_polygonRadius;
// Dribbler spring: ≈ 30 Hz natural frequency for the ball's 46 g, critically damped; the
// force is clamped to the dribbler's limit anyway.
constexpr double kDribblerStiffness_n_per_m = 1600.0;
constexpr double kDribblerDamping_n_s_per_m = 17.0;
// The ball touches the front when its centre is this close to resting on it (Box2D
// allows a little overlap, b2_linearSlop).
constexpr double kFrontContactTolerance_m = 0.006;
// Low-pass time constant of the chassis acceleration used for load transfer: a
// suspension does not feel single-step contact spikes.
constexpr double kLoadTransferFilter_s = 0.01;
// Fastest anything moves [m/s]: a 6.5 m/s kick off a robot driving towards it.
constexpr double kFastestBody_mps = 10.0;

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

class Fnv1a {
 public:
  template <typename T>
  void add(const T& value) {
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    for (unsigned char byte : bytes) hash_ = (hash_ ^ byte) * 0x100000001b3ull;
  }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 0xcbf29ce484222325ull;
};

Vec2 rotate(Vec2 v, double c, double s) { return {c * v.x - s * v.y, s * v.x + c * v.y}; }

// Where absent robots wait: far outside the field, each in its own spot.
Pose parking_pose(int index) { return {100.0 + 1.0 * index, 100.0, 0.0}; }

class ContactListener final : public b2ContactListener {
 public:
  explicit ContactListener(const BallSpec& ball) : ball_(ball) {}
  void PreSolve(b2Contact* contact, const b2Manifold*) override {
    const auto a = static_cast<BodyKind>(contact->GetFixtureA()->GetUserData().pointer);
    const auto b = static_cast<BodyKind>(contact->GetFixtureB()->GetUserData().pointer);
    const bool ball_involved = a == BodyKind::ball || b == BodyKind::ball;
    if (ball_involved) {
      const BodyKind other = a == BodyKind::ball ? b : a;
      contact->SetRestitution(static_cast<float>(other == BodyKind::wall ? ball_.wall_restitution
                                                                         : ball_.robot_restitution));
      // Slow bounces still bounce: Box2D's default threshold (1 m/s) would kill them.
      contact->SetRestitutionThreshold(0.05f);
      contact->SetFriction(0.2f);
    } else {
      contact->SetRestitution(0.1f);  // robots against robots and walls: nearly inelastic
      contact->SetFriction(0.3f);
    }
  }

 private:
  BallSpec ball_;
};

}  // namespace

struct World::Impl {
  struct Robot {
    RobotSpec spec;
    detail::DriveModel drive;
    std::array<detail::WheelRuntime, kMaxWheels> wheels{};
    detail::TractionCache traction_cache;
    b2Body* body = nullptr;
    RobotCommand command;
    RobotState state;
    RobotSensors sensors;
    detail::NoiseStream noise{0};
    detail::NoiseStream imu_noise{0};
    Vec2 accelerometer_bias{};
    Vec2 filtered_acceleration_robot{};
    Vec2 previous_velocity_field{};
    std::int64_t kicker_ready_tick = 0;
    double front_half_width_m = 0.0;
    std::int64_t last_command_tick = -1;  // −1: never commanded
  };
  struct ScheduledFault {
    std::int64_t tick;
    Fault fault;
  };

  WorldSpec spec;
  b2World world{b2Vec2(0.0f, 0.0f)};
  // Names this world to the broad-phase memo (field/detail/box2d_synchronize.cpp).
  std::uint64_t box2d_serial = detail::new_box2d_world_serial();
  ContactListener listener;
  std::vector<Robot> robots;
  b2Body* ball = nullptr;
  b2Body* walls = nullptr;
  Vec2 ball_roll_velocity_field{};  // the ball's rolling speed ω × r: equal to its velocity when rolling
  std::vector<ScheduledFault> schedule;  // sorted by tick, then insertion
  std::vector<FloorPatch> patches;
  std::vector<FieldEvent> events;
  std::int64_t tick = 0;
  HelperThread* helper = nullptr;
  HelperThread::Split drive_split;
  HelperThread::Split observe_split;

  explicit Impl(const WorldSpec& world_spec) : spec(world_spec), listener(world_spec.ball) {
    world.SetContactListener(&listener);
    world.SetAllowSleeping(false);
    // Continuous collision costs a fifth of a step here. At 1 kHz nothing needs it: the
    // fastest ball (6.5 m/s, a little more off a moving robot) moves under 8 mm a step,
    // well under the ball's 21.5 mm radius, so discrete contacts catch every hit. Longer
    // steps switch it on.
    world.SetContinuousPhysics(world_spec.step_s * kFastestBody_mps > 0.5 * world_spec.ball.radius_m);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void build_walls();
  void build_ball();
  void build_robot(const RobotSetup& setup, int index);
  void apply_due_faults();
  void time_out_silent_drivers();
  void apply_fault_now(const Fault& fault);
  Status check(const Fault& fault) const;
  // A robot's wheels for one step: the motors first (prepare_drive), the traction solve
  // (for two robots at once where it can), then the forces handed to Box2D (finish_drive).
  detail::TractionProblem prepare_drive(Robot& robot, double h);
  void finish_drive(Robot& robot, double h);
  void drive_robots(double h);
  void drive_robots(double h, std::size_t begin, std::size_t end);
  void ball_floor_friction(double h);
  void dribble(Robot& robot);
  void kick(Robot& robot, int index);
  void observe(Robot& robot, double h);
  double friction_scale_at(Vec2 p_field) const;
  bool ball_at_front(const Robot& robot, Vec2* offset_robot) const;
};

// ---- construction ----------------------------------------------------------------

Status WorldSpec::validate() const {
  if (Status s = field.validate(); !s) return s;
  if (Status s = ball.validate(); !s) return s;
  if (!std::isfinite(step_s) || step_s <= 0.0 || step_s > 0.01) {
    return Error{"world spec: step_s = " + number_text(step_s) + ", must be in (0, 0.01] s"};
  }
  if (velocity_iterations < 1 || position_iterations < 1 || traction_iterations < 1) {
    return Error{"world spec: iteration counts must be >= 1"};
  }
  if (!std::isfinite(motor_timeout_s) || motor_timeout_s < step_s || motor_timeout_s > 10.0) {
    return Error{"world spec: motor_timeout_s = " + number_text(motor_timeout_s) + ", must be in [step_s, 10] s"};
  }
  for (std::size_t i = 0; i < robots.size(); ++i) {
    if (Status s = robots[i].spec.validate(); !s) {
      return Error{"robot " + std::to_string(i) + ": " + s.error().message};
    }
    const Pose& p = robots[i].pose_field;
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.orientation_rad)) {
      return Error{"robot " + std::to_string(i) + ": starting pose is not finite"};
    }
  }
  if (!std::isfinite(ball_position_field.x) || !std::isfinite(ball_position_field.y)) {
    return Error{"world spec: ball position is not finite"};
  }
  return Status::success();
}

void World::Impl::build_walls() {
  b2BodyDef def;
  def.type = b2_staticBody;
  walls = world.CreateBody(&def);
  const FieldSpec& f = spec.field;
  auto box = [&](double cx, double cy, double half_x, double half_y) {
    b2PolygonShape shape;
    shape.SetAsBox(static_cast<float>(half_x - kPolygonSkin_m), static_cast<float>(half_y - kPolygonSkin_m),
                   b2Vec2(static_cast<float>(cx), static_cast<float>(cy)), 0.0f);
    b2FixtureDef fixture;
    fixture.shape = &shape;
    fixture.userData.pointer = static_cast<std::uintptr_t>(BodyKind::wall);
    walls->CreateFixture(&fixture);
  };
  const double outer_x = f.length_m / 2 + f.boundary_width_m;
  const double outer_y = f.width_m / 2 + f.boundary_width_m;
  const double t = f.wall_thickness_m;
  box(0, outer_y + t / 2, outer_x + t, t / 2);   // touch-line walls
  box(0, -outer_y - t / 2, outer_x + t, t / 2);
  box(outer_x + t / 2, 0, t / 2, outer_y + t);   // goal-line walls
  box(-outer_x - t / 2, 0, t / 2, outer_y + t);
  // Goals: two side walls whose ends on the goal line are the posts, and a back wall.
  const double gt = f.goal_wall_thickness_m;
  for (const int side : {+1, -1}) {
    const double line = side * f.length_m / 2;
    const double back = side * (f.length_m / 2 + f.goal_depth_m + gt / 2);
    const double side_x = side * (f.length_m / 2 + (f.goal_depth_m + gt) / 2);
    box(side_x, f.goal_width_m / 2 + gt / 2, (f.goal_depth_m + gt) / 2, gt / 2);
    box(side_x, -f.goal_width_m / 2 - gt / 2, (f.goal_depth_m + gt) / 2, gt / 2);
    box(back, 0, gt / 2, f.goal_width_m / 2 + gt);
    (void)line;
  }
}

void World::Impl::build_ball() {
  b2BodyDef def;
  def.type = b2_dynamicBody;
  def.bullet = true;  // continuous collision against robots too, not only walls
  def.allowSleep = false;
  def.position.Set(static_cast<float>(spec.ball_position_field.x), static_cast<float>(spec.ball_position_field.y));
  ball = world.CreateBody(&def);
  b2CircleShape shape;
  shape.m_radius = static_cast<float>(spec.ball.radius_m);
  b2FixtureDef fixture;
  fixture.shape = &shape;
  fixture.density = static_cast<float>(spec.ball.mass_kg / (kPi * spec.ball.radius_m * spec.ball.radius_m));
  fixture.userData.pointer = static_cast<std::uintptr_t>(BodyKind::ball);
  ball->CreateFixture(&fixture);
  b2MassData mass;
  mass.mass = static_cast<float>(spec.ball.mass_kg);
  mass.center.SetZero();
  // The ball does not spin in the plane in our model; Box2D's in-plane rotation is cosmetic.
  mass.I = static_cast<float>(0.4 * spec.ball.mass_kg * spec.ball.radius_m * spec.ball.radius_m);
  ball->SetMassData(&mass);
}

void World::Impl::build_robot(const RobotSetup& setup, int index) {
  Robot robot;
  robot.spec = setup.spec;
  robot.drive = detail::make_drive_model(setup.spec);
  robot.noise = detail::NoiseStream(splitmix64(spec.seed ^ splitmix64(static_cast<std::uint64_t>(index) + 1)));
  robot.imu_noise = detail::NoiseStream(splitmix64(spec.seed ^ splitmix64(static_cast<std::uint64_t>(index) + 0x1d0001)));
  robot.accelerometer_bias = {robot.imu_noise.gaussian(setup.spec.accelerometer_bias_mps2),
                              robot.imu_noise.gaussian(setup.spec.accelerometer_bias_mps2)};
  robot.state.wheel_count = robot.drive.wheel_count;
  robot.state.present = setup.present;
  robot.front_half_width_m = std::sqrt(setup.spec.chassis_radius_m * setup.spec.chassis_radius_m -
                                       setup.spec.front_distance_m * setup.spec.front_distance_m);

  const Pose pose = setup.present ? setup.pose_field : parking_pose(index);
  b2BodyDef def;
  def.type = b2_dynamicBody;
  def.allowSleep = false;
  def.position.Set(static_cast<float>(pose.x_m), static_cast<float>(pose.y_m));
  // Box2D's body frame is R (x right, y forward), so its angle is orientation − π/2.
  def.angle = static_cast<float>(pose.orientation_rad - kPi / 2);
  def.enabled = setup.present;
  robot.body = world.CreateBody(&def);

  // Chassis: a circle with a flat front at y = front_distance. Box2D polygons have at
  // most 8 vertices, so the outline is split into two convex halves along the line from
  // the front face's right end to the back: 12 arc segments of 24° (within 2 mm of the
  // circle) and the flat face.
  const double radius = setup.spec.chassis_radius_m - kPolygonSkin_m;
  const double front = setup.spec.front_distance_m - kPolygonSkin_m;
  const double front_angle = std::asin(std::clamp(front / radius, -1.0, 1.0));  // right end of the face
  const double left_end = kPi - front_angle;                                      // left end of the face
  const double back = 1.5 * kPi;
  auto arc_point = [&](double angle) {
    return b2Vec2(static_cast<float>(radius * std::cos(angle)), static_cast<float>(radius * std::sin(angle)));
  };
  auto add_piece = [&](const b2Vec2* points, int count) {
    b2PolygonShape shape;
    shape.Set(points, count);
    b2FixtureDef fixture;
    fixture.shape = &shape;
    fixture.density = 1.0f;  // replaced by SetMassData below
    fixture.userData.pointer = static_cast<std::uintptr_t>(BodyKind::robot);
    robot.body->CreateFixture(&fixture);
  };
  constexpr int kSegmentsPerHalf = 6;
  {
    // Left half: the flat face (right end → left end), then the arc down to the back.
    b2Vec2 points[kSegmentsPerHalf + 2];
    points[0] = arc_point(front_angle);
    for (int k = 0; k <= kSegmentsPerHalf; ++k) points[k + 1] = arc_point(left_end + (back - left_end) * k / kSegmentsPerHalf);
    add_piece(points, kSegmentsPerHalf + 2);
  }
  {
    // Right half: from the back round to the face's right end.
    b2Vec2 points[kSegmentsPerHalf + 1];
    const double right_end = front_angle + 2 * kPi;
    for (int k = 0; k <= kSegmentsPerHalf; ++k) points[k] = arc_point(back + (right_end - back) * k / kSegmentsPerHalf);
    add_piece(points, kSegmentsPerHalf + 1);
  }
  b2MassData mass;
  mass.mass = static_cast<float>(robot.drive.mass_kg);
  mass.center.SetZero();  // the body origin is the centre of mass
  mass.I = static_cast<float>(robot.drive.inertia_kg_m2);
  robot.body->SetMassData(&mass);

  detail::update_normal_loads(robot.drive, std::span(robot.wheels.data(), robot.drive.wheel_count), {});
  robots.push_back(std::move(robot));
  observe(robots.back(), spec.step_s);
}

Result<World> World::create(const WorldSpec& spec) {
  if (Status s = spec.validate(); !s) return s.error();
  // Box2D's profile clock is omniteam's, and stopped (field/detail/box2d_timer.cpp).
  if (!detail::box2d_timer_replaced()) return Error{"world: Box2D's profiling timer is not replaced"};
  // And its polygons' bounding boxes, the same bits faster (field/detail/box2d_polygon_aabb.cpp).
  if (!detail::box2d_polygon_aabb_replaced()) return Error{"world: Box2D's polygon bounding box is not replaced"};
  // And its broad-phase update, remembering the step before (field/detail/box2d_synchronize.cpp).
  if (!detail::box2d_synchronize_replaced()) {
    return Error{"world: Box2D's own b2Body::SynchronizeFixtures is not found in libbox2d.so.2.4.1 (the replacement hands it "
                 "other worlds' bodies)"};
  }
  // And its polygon contact's separating-axis search (field/detail/box2d_collide_polygons.cpp).
  if (!detail::box2d_collide_polygons_replaced()) {
    return Error{"world: Box2D's own b2CollidePolygons is not found in libbox2d.so.2.4.1 (the replacement hands it the touching pairs)"};
  }
  auto impl = std::make_unique<Impl>(spec);
  impl->build_walls();
  impl->build_ball();
  impl->robots.reserve(spec.robots.size());
  for (std::size_t i = 0; i < spec.robots.size(); ++i) impl->build_robot(spec.robots[i], static_cast<int>(i));
  impl->events.reserve(64);
  return World(std::move(impl));
}

World::World(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;
World::~World() = default;

// ---- commands, faults, placement -------------------------------------------------

Status World::set_command(int robot, const RobotCommand& command) {
  if (robot < 0 || robot >= robot_count()) {
    return Error{"command for robot " + std::to_string(robot) + ": no such robot (there are " +
                 std::to_string(robot_count()) + ")"};
  }
  Impl::Robot& r = impl_->robots[static_cast<std::size_t>(robot)];
  for (int i = 0; i < r.drive.wheel_count; ++i) {
    if (!std::isfinite(command.voltages_v[static_cast<std::size_t>(i)])) {
      return Error{"command for robot " + std::to_string(robot) + ": voltage of wheel " + std::to_string(i + 1) +
                   " is not finite"};
    }
  }
  if (!std::isfinite(command.kick_speed_mps) || command.kick_speed_mps < 0.0) {
    return Error{"command for robot " + std::to_string(robot) + ": kick speed must be finite and >= 0"};
  }
  // The driver's PWM: ±supply at most, in whole duty steps. Worked out in a local copy,
  // whose stores cannot alias the motor's constants (so they are read, and their step
  // divided out, once rather than per wheel), then stored whole. Measured against the
  // struct copied first and the loop in place: in-process 11 v 11 59.4× → 59.9×.
  RobotCommand applied = command;
  for (int i = 0; i < r.drive.wheel_count; ++i) {
    double& v = applied.voltages_v[static_cast<std::size_t>(i)];
    v = pwm_voltage(r.spec.motor, pwm_duty(r.spec.motor, v));
  }
  r.command = applied;
  r.last_command_tick = impl_->tick;
  r.state.motors_timed_out = false;
  return Status::success();
}

Status World::Impl::check(const Fault& fault) const {
  if (fault.robot < 0 || fault.robot >= static_cast<int>(robots.size())) {
    return Error{"fault " + std::string(to_string(fault.kind)) + ": no robot " + std::to_string(fault.robot)};
  }
  const int wheels = robots[static_cast<std::size_t>(fault.robot)].drive.wheel_count;
  if (fault.wheel < 0 || fault.wheel >= wheels) {
    return Error{"fault " + std::string(to_string(fault.kind)) + ": robot " + std::to_string(fault.robot) +
                 " has wheels 1 to " + std::to_string(wheels) + ", not " + std::to_string(fault.wheel + 1)};
  }
  if (fault.kind == FaultKind::motor_weak &&
      (!std::isfinite(fault.torque_scale) || fault.torque_scale < 0.0 || fault.torque_scale > 1.0)) {
    return Error{"fault motor_weak: torque scale " + std::to_string(fault.torque_scale) + " is outside [0, 1]"};
  }
  return Status::success();
}

Status World::apply_fault(const Fault& fault) {
  if (Status s = impl_->check(fault); !s) return s;
  impl_->apply_fault_now(fault);
  return Status::success();
}

Status World::schedule_fault(double time_s, const Fault& fault) {
  if (!std::isfinite(time_s)) return Error{"fault time is not finite"};
  const auto tick = static_cast<std::int64_t>(std::llround(time_s / impl_->spec.step_s));
  if (tick < impl_->tick) {
    return Error{"fault at " + number_text(time_s) + " s is in the past (now " + number_text(this->time_s()) +
                 " s)"};
  }
  // Validate now (robot, wheel, scale) so a bad fault fails at scheduling, not later.
  if (Status s = impl_->check(fault); !s) return s;
  auto& schedule = impl_->schedule;
  const auto position = std::upper_bound(schedule.begin(), schedule.end(), tick,
                                         [](std::int64_t t, const Impl::ScheduledFault& s) { return t < s.tick; });
  schedule.insert(position, Impl::ScheduledFault{tick, fault});
  return Status::success();
}

Status World::add_floor_patch(const FloorPatch& patch) {
  const double values[] = {patch.min_field.x, patch.min_field.y, patch.max_field.x, patch.max_field.y,
                           patch.friction_scale};
  for (double v : values) {
    if (!std::isfinite(v)) return Error{"floor patch: a corner or the friction scale is not finite"};
  }
  if (patch.min_field.x > patch.max_field.x || patch.min_field.y > patch.max_field.y) {
    return Error{"floor patch: min corner must be below max corner in x and y"};
  }
  if (patch.friction_scale < 0.0) return Error{"floor patch: friction scale must be >= 0"};
  impl_->patches.push_back(patch);
  return Status::success();
}

void World::Impl::apply_fault_now(const Fault& fault) {
  Robot& robot = robots[static_cast<std::size_t>(fault.robot)];
  detail::WheelRuntime& wheel = robot.wheels[static_cast<std::size_t>(fault.wheel)];
  WheelFaults& f = wheel.faults;
  const bool was_lifted = f.lifted;
  switch (fault.kind) {
    case FaultKind::motor_open: f.motor_open = true; break;
    case FaultKind::motor_weak: f.torque_scale = fault.torque_scale; break;
    case FaultKind::motor_locked: f.motor_locked = true; wheel.speed_radps = 0.0; break;
    case FaultKind::encoder_dead: f.encoder_dead = true; break;
    case FaultKind::encoder_stuck: f.encoder_stuck = true; break;
    case FaultKind::wheel_lifted: f.lifted = true; break;
    case FaultKind::clear: f = WheelFaults{}; break;
  }
  if (f.lifted != was_lifted) {
    kinematics::WheelMask lifted;
    for (int i = 0; i < robot.drive.wheel_count; ++i) lifted.set(static_cast<std::size_t>(i), robot.wheels[static_cast<std::size_t>(i)].faults.lifted);
    detail::update_load_distribution(robot.drive, lifted);
  }
  robot.state.wheels[static_cast<std::size_t>(fault.wheel)].faults = f;
  FieldEvent event;
  event.kind = FieldEvent::Kind::fault_applied;
  event.tick = tick;
  event.robot = fault.robot;
  event.wheel = fault.wheel;
  event.fault = fault.kind;
  events.push_back(event);
}

Status World::place_robot(int index, const Pose& pose) {
  if (index < 0 || index >= robot_count()) return Error{"place robot: no robot " + std::to_string(index)};
  if (!std::isfinite(pose.x_m) || !std::isfinite(pose.y_m) || !std::isfinite(pose.orientation_rad)) {
    return Error{"place robot " + std::to_string(index) + ": pose is not finite"};
  }
  Impl::Robot& robot = impl_->robots[static_cast<std::size_t>(index)];
  robot.body->SetTransform(b2Vec2(static_cast<float>(pose.x_m), static_cast<float>(pose.y_m)),
                           static_cast<float>(pose.orientation_rad - kPi / 2));
  robot.body->SetLinearVelocity(b2Vec2(0, 0));
  robot.body->SetAngularVelocity(0);
  for (auto& wheel : robot.wheels) {
    wheel.speed_radps = 0;
    wheel.drive_impulse_ns = 0;
    wheel.roller_impulse_ns = 0;
  }
  robot.previous_velocity_field = {};
  robot.filtered_acceleration_robot = {};
  impl_->observe(robot, impl_->spec.step_s);
  return Status::success();
}

Status World::set_robot_present(int index, bool present, const Pose& pose) {
  if (index < 0 || index >= robot_count()) return Error{"set robot present: no robot " + std::to_string(index)};
  Impl::Robot& robot = impl_->robots[static_cast<std::size_t>(index)];
  if (Status s = place_robot(index, present ? pose : parking_pose(index)); !s) return s;
  robot.body->SetEnabled(present);
  robot.state.present = present;
  return Status::success();
}

void World::place_ball(Vec2 position, Vec2 velocity, bool rolling) {
  impl_->ball->SetTransform(b2Vec2(static_cast<float>(position.x), static_cast<float>(position.y)), 0.0f);
  impl_->ball->SetLinearVelocity(b2Vec2(static_cast<float>(velocity.x), static_cast<float>(velocity.y)));
  impl_->ball->SetAngularVelocity(0.0f);
  impl_->ball_roll_velocity_field = rolling ? velocity : Vec2{};
}

// ---- the step ----------------------------------------------------------------------

void World::Impl::time_out_silent_drivers() {
  // Whole steps, so the cut comes at the same step on every machine.
  const auto timeout_steps = static_cast<std::int64_t>(std::llround(spec.motor_timeout_s / spec.step_s));
  for (std::size_t i = 0; i < robots.size(); ++i) {
    Robot& r = robots[i];
    if (r.last_command_tick < 0 || r.state.motors_timed_out || tick - r.last_command_tick < timeout_steps) continue;
    r.state.motors_timed_out = true;
    r.command = RobotCommand{};
    FieldEvent event;
    event.kind = FieldEvent::Kind::motor_timeout;
    event.tick = tick;
    event.robot = static_cast<int>(i);
    events.push_back(event);
  }
}

void World::Impl::apply_due_faults() {
  std::size_t done = 0;
  while (done < schedule.size() && schedule[done].tick <= tick) {
    apply_fault_now(schedule[done].fault);
    ++done;
  }
  if (done > 0) schedule.erase(schedule.begin(), schedule.begin() + static_cast<std::ptrdiff_t>(done));
}

double World::Impl::friction_scale_at(Vec2 p) const {
  double scale = 1.0;
  for (const FloorPatch& patch : patches) {
    if (p.x >= patch.min_field.x && p.x <= patch.max_field.x && p.y >= patch.min_field.y && p.y <= patch.max_field.y) {
      scale = std::min(scale, patch.friction_scale);
    }
  }
  return scale;
}

detail::TractionProblem World::Impl::prepare_drive(Robot& robot, double h) {
  b2Body* body = robot.body;
  const double c = body->GetTransform().q.c;
  const double s = body->GetTransform().q.s;
  const b2Vec2 position = body->GetPosition();
  const b2Vec2 velocity = body->GetLinearVelocity();
  const Vec2 v_robot = rotate({velocity.x, velocity.y}, c, -s);
  const std::span<detail::WheelRuntime> wheels(robot.wheels.data(), static_cast<std::size_t>(robot.drive.wheel_count));

  for (int i = 0; i < robot.drive.wheel_count; ++i) {
    detail::WheelRuntime& w = wheels[static_cast<std::size_t>(i)];
    w.voltage_v = robot.command.voltages_v[static_cast<std::size_t>(i)];
    const Vec2 contact_field =
        rotate(robot.drive.wheels[static_cast<std::size_t>(i)].contact_robot, c, s);
    w.friction_scale = patches.empty() ? 1.0 : friction_scale_at({position.x + contact_field.x, position.y + contact_field.y});
  }
  detail::update_normal_loads(robot.drive, wheels, robot.filtered_acceleration_robot);
  detail::step_motors(robot.drive, wheels, h);
  const detail::ChassisVelocity v0{v_robot.x, v_robot.y, body->GetAngularVelocity()};
  return {&robot.drive, wheels, &robot.traction_cache, v0};
}

void World::Impl::finish_drive(Robot& robot, double h) {
  b2Body* body = robot.body;
  const double c = body->GetTransform().q.c;
  const double s = body->GetTransform().q.s;
  const b2Vec2 position = body->GetPosition();
  const std::span<detail::WheelRuntime> wheels(robot.wheels.data(), static_cast<std::size_t>(robot.drive.wheel_count));
  detail::finish_motors(robot.drive, wheels);

  // Hand each wheel's floor force to Box2D at its contact point.
  for (int i = 0; i < robot.drive.wheel_count; ++i) {
    const detail::WheelRuntime& w = wheels[static_cast<std::size_t>(i)];
    const detail::WheelGeometry& g = robot.drive.wheels[static_cast<std::size_t>(i)];
    const Vec2 force_robot{(w.drive_impulse_ns * g.drive_robot.x + w.roller_impulse_ns * g.axle_robot.x) / h,
                           (w.drive_impulse_ns * g.drive_robot.y + w.roller_impulse_ns * g.axle_robot.y) / h};
    const Vec2 force_field = rotate(force_robot, c, s);
    const Vec2 contact_field = rotate(g.contact_robot, c, s);
    body->ApplyForce(b2Vec2(static_cast<float>(force_field.x), static_cast<float>(force_field.y)),
                     b2Vec2(position.x + static_cast<float>(contact_field.x),
                            position.y + static_cast<float>(contact_field.y)),
                     true);
    robot.wheels[static_cast<std::size_t>(i)].angle_rad += w.speed_radps * h;
  }
}

void World::Impl::drive_robots(double h) {
  if (helper == nullptr) return drive_robots(h, 0, robots.size());
  helper->share(robots.size(), drive_split, [&](std::size_t begin, std::size_t end) { drive_robots(h, begin, end); });
}

void World::Impl::drive_robots(double h, std::size_t begin, std::size_t end) {
  // Robots are independent until Box2D steps: four at a time, each exactly as alone (the
  // rest in a pair and alone).
  std::array<Robot*, 4> waiting{};
  std::array<detail::TractionProblem, 4> problems{};
  std::size_t count = 0;
  for (std::size_t r = begin; r < end; ++r) {
    Robot& robot = robots[r];
    if (!robot.state.present) continue;
    problems[count] = prepare_drive(robot, h);
    waiting[count++] = &robot;
    if (count < waiting.size()) continue;
    detail::solve_traction_four({&problems[0], &problems[1], &problems[2], &problems[3]}, h, spec.traction_iterations);
    for (Robot* done : waiting) finish_drive(*done, h);
    count = 0;
  }
  std::size_t next = 0;
  for (; next + 2 <= count; next += 2) {
    detail::solve_traction_pair(problems[next], problems[next + 1], h, spec.traction_iterations);
  }
  if (next < count) {
    detail::TractionProblem& last = problems[next];
    detail::solve_traction(*last.model, last.wheels, *last.cache, last.velocity, h, spec.traction_iterations);
  }
  for (std::size_t i = 0; i < count; ++i) finish_drive(*waiting[i], h);
}

void World::Impl::ball_floor_friction(double h) {
  // The two-phase ball model (field/detail/ball_model.hpp).
  const b2Vec2 v = ball->GetLinearVelocity();
  const detail::BallMotion next = detail::ball_floor_step({{v.x, v.y}, ball_roll_velocity_field}, spec.ball, h);
  ball_roll_velocity_field = next.roll_field;
  ball->SetLinearVelocity(b2Vec2(static_cast<float>(next.velocity_field.x), static_cast<float>(next.velocity_field.y)));
}

bool World::Impl::ball_at_front(const Robot& robot, Vec2* offset_robot) const {
  // Ball centre in R, relative to where it rests touching the front face.
  const b2Vec2 local = robot.body->GetLocalPoint(ball->GetPosition());
  const double resting_y = robot.spec.front_distance_m + spec.ball.radius_m;
  const Vec2 offset{local.x, local.y - resting_y};
  if (offset_robot != nullptr) *offset_robot = offset;
  return std::abs(offset.x) <= robot.front_half_width_m && offset.y >= -kFrontContactTolerance_m &&
         offset.y <= robot.spec.dribbler_capture_distance_m;
}

void World::Impl::dribble(Robot& robot) {
  Vec2 offset;
  if (!robot.command.dribbler_on || !ball_at_front(robot, &offset)) return;
  // A spring-damper pulls the ball onto the dribbler bar (slightly into the face, as the
  // bar's back-spin does), clamped to what the dribbler can hold.
  const double angle = robot.body->GetAngle();
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  const b2Vec2 ball_velocity = ball->GetLinearVelocity();
  const b2Vec2 anchor_velocity = robot.body->GetLinearVelocityFromWorldPoint(ball->GetPosition());
  const Vec2 relative_velocity =
      rotate({ball_velocity.x - anchor_velocity.x, ball_velocity.y - anchor_velocity.y}, c, -s);
  const double pull_in = 0.002;  // m: rest position slightly inside the face
  Vec2 force_robot{-kDribblerStiffness_n_per_m * offset.x - kDribblerDamping_n_s_per_m * relative_velocity.x,
                   -kDribblerStiffness_n_per_m * (offset.y + pull_in) - kDribblerDamping_n_s_per_m * relative_velocity.y};
  const double magnitude = std::hypot(force_robot.x, force_robot.y);
  const double limit = robot.spec.dribbler_max_force_n;
  if (magnitude > limit) {
    force_robot.x *= limit / magnitude;
    force_robot.y *= limit / magnitude;
  }
  const Vec2 force_field = rotate(force_robot, c, s);
  const b2Vec2 f(static_cast<float>(force_field.x), static_cast<float>(force_field.y));
  ball->ApplyForceToCenter(f, true);
  robot.body->ApplyForce(-f, ball->GetPosition(), true);
  // The spinning bar keeps the ball rolling against it, not sliding on the carpet.
  ball_roll_velocity_field = {ball_velocity.x, ball_velocity.y};
}

void World::Impl::kick(Robot& robot, int index) {
  if (robot.command.kick_speed_mps <= 0.0 || tick < robot.kicker_ready_tick) return;
  if (!ball_at_front(robot, nullptr)) return;
  const double angle = robot.body->GetAngle();
  const Vec2 forward_field{-std::sin(angle), std::cos(angle)};  // R's y axis in F
  const b2Vec2 base = robot.body->GetLinearVelocityFromWorldPoint(ball->GetPosition());
  const double cap = robot.spec.max_kick_speed_mps;
  const double kick = std::min(robot.command.kick_speed_mps, cap);
  Vec2 velocity{base.x + kick * forward_field.x, base.y + kick * forward_field.y};
  const double speed = std::hypot(velocity.x, velocity.y);
  if (speed > cap) {
    velocity.x *= cap / speed;
    velocity.y *= cap / speed;
  }
  // Recoil: the momentum the ball gains, the robot loses, at the kicker.
  const b2Vec2 before = ball->GetLinearVelocity();
  const double ball_mass = spec.ball.mass_kg;
  const b2Vec2 recoil(static_cast<float>(-ball_mass * (velocity.x - before.x)),
                      static_cast<float>(-ball_mass * (velocity.y - before.y)));
  robot.body->ApplyLinearImpulse(recoil, ball->GetPosition(), true);
  ball->SetLinearVelocity(b2Vec2(static_cast<float>(velocity.x), static_cast<float>(velocity.y)));
  ball_roll_velocity_field = {};  // a straight kick hits the centre: the ball slides first
  robot.kicker_ready_tick = tick + static_cast<std::int64_t>(std::llround(robot.spec.kicker_recharge_s / spec.step_s));
  FieldEvent event;
  event.kind = FieldEvent::Kind::kick;
  event.tick = tick;
  event.robot = index;
  event.speed_mps = std::min(speed, cap);
  events.push_back(event);
}

void World::Impl::observe(Robot& robot, double h) {
  b2Body* body = robot.body;
  const double angle = body->GetAngle();
  const double c = body->GetTransform().q.c;
  const double s = body->GetTransform().q.s;
  const b2Vec2 position = body->GetPosition();
  const b2Vec2 velocity = body->GetLinearVelocity();
  RobotState& state = robot.state;
  state.pose_field = {position.x, position.y, remainder_exact(angle + kPi / 2, 2 * kPi)};
  state.velocity_field = {velocity.x, velocity.y};
  state.omega_radps = body->GetAngularVelocity();
  state.velocity_robot = rotate(state.velocity_field, c, -s);
  const detail::ChassisVelocity now{state.velocity_robot.x, state.velocity_robot.y, state.omega_radps};

  // The chassis's inertial acceleration, in R, for load transfer, low-pass filtered: the
  // change of the field-frame velocity (d v_R/dt alone would miss ω × v, so a spin while
  // driving would swing the loads and a circle would shift none).
  const Vec2 acceleration_field{(state.velocity_field.x - robot.previous_velocity_field.x) / h,
                                (state.velocity_field.y - robot.previous_velocity_field.y) / h};
  const Vec2 acceleration_robot = rotate(acceleration_field, c, -s);
  const double blend = h / (kLoadTransferFilter_s + h);
  robot.filtered_acceleration_robot.x += blend * (acceleration_robot.x - robot.filtered_acceleration_robot.x);
  robot.filtered_acceleration_robot.y += blend * (acceleration_robot.y - robot.filtered_acceleration_robot.y);
  robot.previous_velocity_field = state.velocity_field;

  const double counts_per_rad = counts_per_wheel_rad(robot.spec);
  RobotSensors& sensors = robot.sensors;
  for (int i = 0; i < robot.drive.wheel_count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const detail::WheelRuntime& w = robot.wheels[k];
    WheelState& ws = state.wheels[k];
    ws.speed_radps = w.speed_radps;
    ws.voltage_v = w.voltage_v;
    ws.current_a = w.current_a;
    ws.traction_n = w.drive_impulse_ns / h;
    ws.roller_force_n = w.roller_impulse_ns / h;
    ws.normal_load_n = w.normal_n;
    ws.slip_mps = detail::drive_slip_mps(robot.drive, i, w, now);
    ws.faults = w.faults;

    // The sensor models (field/detail/sensor_model.hpp), in a fixed order per wheel.
    sensors.previous_encoder_counts[k] = sensors.encoder_counts[k];
    sensors.encoder_counts[k] = detail::read_encoder(sensors.encoder_counts[k], w.angle_rad, counts_per_rad,
                                                     w.faults, robot.spec.encoder.noise_counts, robot.noise);
    sensors.motor_current_a[k] = detail::read_current(w.current_a, w.faults, robot.spec.current_noise_a, robot.noise);
  }
  sensors.gyro_radps = state.omega_radps + robot.noise.gaussian(robot.spec.gyro_noise_radps);
  sensors.accelerometer_mps2 = {
      acceleration_robot.x + robot.accelerometer_bias.x + robot.imu_noise.gaussian(robot.spec.accelerometer_noise_mps2),
      acceleration_robot.y + robot.accelerometer_bias.y + robot.imu_noise.gaussian(robot.spec.accelerometer_noise_mps2)};
  state.ball_in_dribbler = state.present && ball_at_front(robot, nullptr);
  sensors.ball_in_dribbler = state.ball_in_dribbler;
}

void World::step() {
  Impl& w = *impl_;
  const double h = w.spec.step_s;
  w.events.clear();
  w.apply_due_faults();
  w.time_out_silent_drivers();
  w.drive_robots(h);
  w.ball_floor_friction(h);
  for (Impl::Robot& robot : w.robots) {
    if (robot.state.present) w.dribble(robot);
  }
  {
    const detail::Box2dStepScope scope(w.box2d_serial);  // this world's fixtures never change their shapes
    w.world.Step(static_cast<float>(h), w.spec.velocity_iterations, w.spec.position_iterations);
  }
  for (std::size_t i = 0; i < w.robots.size(); ++i) {
    if (w.robots[i].state.present) w.kick(w.robots[i], static_cast<int>(i));
  }
  ++w.tick;
  if (w.helper == nullptr) {
    for (Impl::Robot& robot : w.robots) w.observe(robot, h);
    return;
  }
  w.helper->share(w.robots.size(), w.observe_split, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) w.observe(w.robots[i], h);
  });
}

void World::share_steps_with(HelperThread* helper) { impl_->helper = helper; }

// ---- queries -------------------------------------------------------------------------

std::int64_t World::tick() const { return impl_->tick; }
double World::time_s() const { return static_cast<double>(impl_->tick) * impl_->spec.step_s; }
double World::step_s() const { return impl_->spec.step_s; }
int World::robot_count() const { return static_cast<int>(impl_->robots.size()); }
const RobotState& World::robot(int index) const { return impl_->robots.at(static_cast<std::size_t>(index)).state; }
const RobotSensors& World::sensors(int index) const {
  return impl_->robots.at(static_cast<std::size_t>(index)).sensors;
}
double World::encoder_speed_radps(int index, int wheel) const {
  const Impl::Robot& robot = impl_->robots.at(static_cast<std::size_t>(index));
  const auto k = static_cast<std::size_t>(wheel);
  return detail::encoder_speed_radps(robot.sensors.previous_encoder_counts.at(k), robot.sensors.encoder_counts.at(k),
                                     counts_per_wheel_rad(robot.spec), impl_->spec.step_s);
}
const RobotSpec& World::robot_spec(int index) const { return impl_->robots.at(static_cast<std::size_t>(index)).spec; }
const FieldSpec& World::field() const { return impl_->spec.field; }
std::span<const FieldEvent> World::events() const { return impl_->events; }

BallState World::ball() const {
  const b2Vec2 p = impl_->ball->GetPosition();
  const b2Vec2 v = impl_->ball->GetLinearVelocity();
  const Vec2 roll = impl_->ball_roll_velocity_field;
  BallState state;
  state.position_field = {p.x, p.y};
  state.velocity_field = {v.x, v.y};
  state.rolling = std::hypot(v.x - roll.x, v.y - roll.y) < 1e-3;
  return state;
}

const BallSpec& World::ball_spec() const { return impl_->spec.ball; }

std::uint64_t World::state_hash() const {
  Fnv1a hash;
  hash.add(impl_->tick);
  auto add_body = [&](const b2Body* body) {
    hash.add(body->GetPosition().x);
    hash.add(body->GetPosition().y);
    hash.add(body->GetAngle());
    hash.add(body->GetLinearVelocity().x);
    hash.add(body->GetLinearVelocity().y);
    hash.add(body->GetAngularVelocity());
  };
  add_body(impl_->ball);
  hash.add(impl_->ball_roll_velocity_field.x);
  hash.add(impl_->ball_roll_velocity_field.y);
  for (const Impl::Robot& robot : impl_->robots) {
    add_body(robot.body);
    for (int i = 0; i < robot.drive.wheel_count; ++i) {
      hash.add(robot.wheels[static_cast<std::size_t>(i)].speed_radps);
      hash.add(robot.wheels[static_cast<std::size_t>(i)].angle_rad);
    }
  }
  return hash.value();
}

const char* to_string(FaultKind kind) {
  switch (kind) {
    case FaultKind::motor_open: return "motor_open";
    case FaultKind::motor_weak: return "motor_weak";
    case FaultKind::motor_locked: return "motor_locked";
    case FaultKind::encoder_dead: return "encoder_dead";
    case FaultKind::encoder_stuck: return "encoder_stuck";
    case FaultKind::wheel_lifted: return "wheel_lifted";
    case FaultKind::clear: return "clear";
  }
  return "unknown";
}

}  // namespace omni::field
