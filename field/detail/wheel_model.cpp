#include "field/detail/wheel_model.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>

#include "core/cpu.hpp"

namespace omni::field::detail {
namespace {

// The contact point's velocity in R: v + ω × r.
Vec2 point_velocity(const ChassisVelocity& v, Vec2 r) {
  return {v.vx_mps - v.omega_radps * r.y, v.vy_mps + v.omega_radps * r.x};
}

double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }


}  // namespace

DriveModel make_drive_model(const RobotSpec& spec) {
  DriveModel model;
  const kinematics::WheelLayout& layout = spec.layout;
  model.wheel_count = layout.wheel_count();
  model.mass_kg = layout.mass_kg;
  model.inertia_kg_m2 = layout.inertia_factor * layout.mass_kg * layout.contact_radius_m * layout.contact_radius_m;
  model.wheel_radius_m = layout.wheel_radius_m;
  // The rotor turns gear_ratio times faster than the wheel, so it adds ratio² × its inertia.
  model.wheel_inertia_kg_m2 =
      spec.wheel_inertia_kg_m2 + spec.motor.rotor_inertia_kg_m2 * spec.motor.gear_ratio * spec.motor.gear_ratio;
  model.damping_nm_s_per_rad = spec.bearing_damping_nm_s_per_rad;
  model.com_height_m = spec.centre_of_mass_height_m;
  model.load_transfer = spec.load_transfer;
  model.drive_friction = spec.drive_friction;
  model.roller_friction = spec.roller_friction;
  model.motor = spec.motor;
  model.layout = layout;
  for (int i = 0; i < model.wheel_count; ++i) {
    const double theta = layout.axis_angles_rad[static_cast<std::size_t>(i)];
    WheelGeometry& w = model.wheels[static_cast<std::size_t>(i)];
    w.contact_robot = {layout.contact_radius_m * std::cos(theta), layout.contact_radius_m * std::sin(theta)};
    w.drive_robot = {-std::sin(theta), std::cos(theta)};
    w.axle_robot = {std::cos(theta), std::sin(theta)};
    w.r_cross_d = w.contact_robot.x * w.drive_robot.y - w.contact_robot.y * w.drive_robot.x;
    w.r_cross_a = w.contact_robot.x * w.axle_robot.y - w.contact_robot.y * w.axle_robot.x;
    w.roller_mass_kg = 1.0 / (1.0 / model.mass_kg + w.r_cross_a * w.r_cross_a / model.inertia_kg_m2);
  }
  model.loads = kinematics::static_load_distribution(layout);
  return model;
}

void update_load_distribution(DriveModel& model, const kinematics::WheelMask& lifted) {
  model.loads = kinematics::static_load_distribution(model.layout, lifted);
}

void update_normal_loads(const DriveModel& model, std::span<WheelRuntime> wheels, Vec2 acceleration_robot) {
  // Inertial force −M a at the centre-of-mass height h tilts the load towards the rear of
  // the acceleration: the load centroid moves by −h a / g, i.e. Σ Nᵢ rᵢ = −M h a.
  const double weight = model.mass_kg * kGravity_mps2;
  const double h = model.load_transfer ? model.com_height_m : 0.0;
  const Eigen::Vector3d balance(weight, -model.mass_kg * h * acceleration_robot.x,
                                -model.mass_kg * h * acceleration_robot.y);
  // The transfer part sums to zero (the statics balance the weight exactly). When it would
  // take a wheel below zero the centre of pressure has reached the support polygon's edge
  // (the robot is about to tip): the transfer is scaled back to that edge, so the loads
  // stay ≥ 0 and still sum to M g.
  const Eigen::Vector3d weight_only(weight, 0.0, 0.0);
  double share = 1.0;
  for (int i = 0; i < model.wheel_count; ++i) {
    const double base = model.loads.row(i).dot(weight_only);
    const double transfer = model.loads.row(i).dot(balance) - base;
    if (base + transfer < 0.0 && transfer < 0.0) share = std::min(share, std::max(0.0, base) / -transfer);
  }
  for (int i = 0; i < model.wheel_count; ++i) {
    const double base = model.loads.row(i).dot(weight_only);
    const double transfer = model.loads.row(i).dot(balance) - base;
    wheels[static_cast<std::size_t>(i)].normal_n = std::max(0.0, base + share * transfer);
  }
}

void step_motors(const DriveModel& model, std::span<WheelRuntime> wheels, double h) {
  const MotorSpec& motor = model.motor;
  const double k_t = motor.torque_constant_nm_per_a * motor.gear_ratio;       // wheel torque per amp
  const double k_e = motor.back_emf_constant_v_s_per_rad * motor.gear_ratio;  // volts per wheel rad/s
  const double r = motor.winding_resistance_ohm;
  const double j = model.wheel_inertia_kg_m2;
  const double b = model.damping_nm_s_per_rad;
  for (int i = 0; i < model.wheel_count; ++i) {
    WheelRuntime& w = wheels[static_cast<std::size_t>(i)];
    if (w.faults.motor_locked) {
      w.speed_radps = 0.0;
      w.response_inertia_kg_m2 = 0.0;  // unused: a locked wheel does not turn
      continue;
    }
    if (w.faults.motor_open) {
      // No circuit, no torque: only bearing friction, implicitly.
      w.response_inertia_kg_m2 = j + h * b;
      w.speed_radps *= j / w.response_inertia_kg_m2;
      continue;
    }
    const double scale = w.faults.torque_scale;
    // Implicit in ω′: J (ω′ − ω) = h [scale·k_t (V − k_e ω′)/R − b ω′] (− r P from traction).
    const double electrical_damping = scale * k_t * k_e / r;
    const double unlimited_inertia = j + h * (electrical_damping + b);
    const double free_speed = (j * w.speed_radps + h * scale * k_t * w.voltage_v / r) / unlimited_inertia;
    if (std::abs(w.voltage_v - k_e * free_speed) / r <= motor.current_limit_a) {
      w.speed_radps = free_speed;
      w.response_inertia_kg_m2 = unlimited_inertia;
    } else {
      // The driver limits current: a constant torque, independent of speed.
      const double current = std::copysign(motor.current_limit_a, w.voltage_v - k_e * free_speed);
      w.response_inertia_kg_m2 = j + h * b;
      w.speed_radps = (j * w.speed_radps + h * scale * k_t * current) / w.response_inertia_kg_m2;
    }
  }
}

void finish_motors(const DriveModel& model, std::span<WheelRuntime> wheels) {
  const MotorSpec& motor = model.motor;
  const double k_e = motor.back_emf_constant_v_s_per_rad * motor.gear_ratio;
  for (int i = 0; i < model.wheel_count; ++i) {
    WheelRuntime& w = wheels[static_cast<std::size_t>(i)];
    w.current_a = w.faults.motor_open
                      ? 0.0
                      : std::clamp((w.voltage_v - k_e * w.speed_radps) / motor.winding_resistance_ohm,
                                   -motor.current_limit_a, motor.current_limit_a);
  }
}

double drive_slip_mps(const DriveModel& model, int wheel, const WheelRuntime& runtime, const ChassisVelocity& v) {
  const WheelGeometry& g = model.wheels[static_cast<std::size_t>(wheel)];
  return dot(point_velocity(v, g.contact_robot), g.drive_robot) - model.wheel_radius_m * runtime.speed_radps;
}

void refresh_traction_cache(const DriveModel& model, std::span<const WheelRuntime> wheels, TractionCache& cache) {
  const int n = model.wheel_count;
  bool same = cache.valid;
  for (int i = 0; i < n && same; ++i) {
    const WheelRuntime& w = wheels[static_cast<std::size_t>(i)];
    // A locked wheel's inertia is unused; its gain is zero instead.
    same = cache.response_inertia[static_cast<std::size_t>(i)] == w.response_inertia_kg_m2 &&
           (cache.wheel_gain[static_cast<std::size_t>(i)] == 0.0) == w.faults.motor_locked;
  }
  if (same) return;
  // Rare (the current limit toggles, a fault): a small dense inverse is fine here.
  const double rw = model.wheel_radius_m;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kinematics::kMaxWheels, kinematics::kMaxWheels> k(n, n);
  for (int i = 0; i < n; ++i) {
    const WheelGeometry& gi = model.wheels[static_cast<std::size_t>(i)];
    for (int j = 0; j < n; ++j) {
      const WheelGeometry& gj = model.wheels[static_cast<std::size_t>(j)];
      k(i, j) = dot(gi.drive_robot, gj.drive_robot) / model.mass_kg + gi.r_cross_d * gj.r_cross_d / model.inertia_kg_m2;
    }
    const WheelRuntime& w = wheels[static_cast<std::size_t>(i)];
    const double gain = w.faults.motor_locked ? 0.0 : rw / w.response_inertia_kg_m2;
    k(i, i) += rw * gain;
    cache.response_inertia[static_cast<std::size_t>(i)] = w.response_inertia_kg_m2;
    cache.wheel_gain[static_cast<std::size_t>(i)] = gain;
    cache.drive_mass[static_cast<std::size_t>(i)] = 1.0 / k(i, i);
  }
  const auto inverse = k.inverse().eval();
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) cache.inverse[static_cast<std::size_t>(i * n + j)] = inverse(i, j);
  }
  cache.valid = true;
}

namespace {

// The solve for `Lanes` robots side by side: each robot's arithmetic exactly as if it were
// solved alone (nothing passes between lanes), but with the robots' steps interleaved.
// A robot's solve is a chain of dependent steps — each roller's relaxation waits for the
// chassis velocity the previous one left — so one robot alone leaves the processor
// waiting; two give it independent work to overlap. All lanes have the same wheel count.
template <int Lanes>
void solve_lanes(std::array<TractionProblem*, Lanes> problems, double h, int iterations) {
  const int n = problems[0]->model->wheel_count;
  // Per-step constants of each wheel's two constraints (divisions out of the loops).
  struct Row {
    double drive_mass;    // 1 / K_ii: impulse per unit slip for this wheel alone
    double roller_mass;   // the same along the axle, without the wheel
    double wheel_gain;    // r / J_response: wheel speed change per unit impulse
    double drive_limit;   // μ N h
    double roller_limit;  // μ_roller N h
  };
  struct Lane {
    const DriveModel* model;
    WheelRuntime* wheels;
    const TractionCache* cache;
    ChassisVelocity v;
    double rw;
    double inverse_mass;
    double inverse_inertia;
    std::array<Row, kinematics::kMaxWheels> rows;
  };
  std::array<Lane, Lanes> lanes;
  for (int l = 0; l < Lanes; ++l) {
    TractionProblem& p = *problems[static_cast<std::size_t>(l)];
    refresh_traction_cache(*p.model, p.wheels, *p.cache);
    Lane& lane = lanes[static_cast<std::size_t>(l)];
    lane.model = p.model;
    lane.wheels = p.wheels.data();
    lane.cache = p.cache;
    lane.v = p.velocity;
    lane.rw = p.model->wheel_radius_m;
    lane.inverse_mass = 1.0 / p.model->mass_kg;
    lane.inverse_inertia = 1.0 / p.model->inertia_kg_m2;
  }

  auto apply_drive = [](Lane& lane, int i, double delta) {
    const WheelGeometry& g = lane.model->wheels[static_cast<std::size_t>(i)];
    lane.v.vx_mps += delta * g.drive_robot.x * lane.inverse_mass;
    lane.v.vy_mps += delta * g.drive_robot.y * lane.inverse_mass;
    lane.v.omega_radps += delta * g.r_cross_d * lane.inverse_inertia;
    lane.wheels[i].speed_radps -= lane.rows[static_cast<std::size_t>(i)].wheel_gain * delta;
  };
  auto apply_roller = [](Lane& lane, int i, double delta) {
    const WheelGeometry& g = lane.model->wheels[static_cast<std::size_t>(i)];
    lane.v.vx_mps += delta * g.axle_robot.x * lane.inverse_mass;
    lane.v.vy_mps += delta * g.axle_robot.y * lane.inverse_mass;
    lane.v.omega_radps += delta * g.r_cross_a * lane.inverse_inertia;
  };
  auto drive_slip = [](const Lane& lane, int i) {
    const WheelGeometry& g = lane.model->wheels[static_cast<std::size_t>(i)];
    return dot(point_velocity(lane.v, g.contact_robot), g.drive_robot) - lane.rw * lane.wheels[i].speed_radps;
  };

  // Warm start: last step's impulses are the best first guess (Box2D does the same).
  for (int i = 0; i < n; ++i) {
    for (Lane& lane : lanes) {
      WheelRuntime& w = lane.wheels[i];
      const WheelGeometry& g = lane.model->wheels[static_cast<std::size_t>(i)];
      Row& row = lane.rows[static_cast<std::size_t>(i)];
      const double grip = w.friction_scale * w.normal_n * h;
      row.drive_limit = lane.model->drive_friction * grip;
      row.roller_limit = lane.model->roller_friction * grip;
      row.wheel_gain = lane.cache->wheel_gain[static_cast<std::size_t>(i)];
      row.drive_mass = lane.cache->drive_mass[static_cast<std::size_t>(i)];
      row.roller_mass = g.roller_mass_kg;
      const double drive = std::clamp(w.drive_impulse_ns, -row.drive_limit, row.drive_limit);
      const double roller = std::clamp(w.roller_impulse_ns, -row.roller_limit, row.roller_limit);
      w.drive_impulse_ns = drive;
      w.roller_impulse_ns = roller;
      apply_drive(lane, i, drive);
      apply_roller(lane, i, roller);
    }
  }

  for (int round = 0; round < iterations; ++round) {
    // Rollers: they roll, resisted only by a small Coulomb friction (one relaxation pass).
    for (int i = 0; i < n; ++i) {
      for (Lane& lane : lanes) {
        WheelRuntime& w = lane.wheels[i];
        const Row& row = lane.rows[static_cast<std::size_t>(i)];
        const WheelGeometry& g = lane.model->wheels[static_cast<std::size_t>(i)];
        const double axle_speed = dot(point_velocity(lane.v, g.contact_robot), g.axle_robot);
        const double old = w.roller_impulse_ns;
        w.roller_impulse_ns = std::clamp(old - axle_speed * row.roller_mass, -row.roller_limit, row.roller_limit);
        apply_roller(lane, i, w.roller_impulse_ns - old);
      }
    }

    // Drive: all wheels at once — λ = −K⁻¹ s zeroes every slip — if friction allows it.
    std::array<bool, Lanes> within_friction;
    std::array<std::array<double, kinematics::kMaxWheels>, Lanes> deltas;
    for (int l = 0; l < Lanes; ++l) {
      Lane& lane = lanes[static_cast<std::size_t>(l)];
      std::array<double, kinematics::kMaxWheels> slip{};
      for (int i = 0; i < n; ++i) slip[static_cast<std::size_t>(i)] = drive_slip(lane, i);
      std::array<double, kinematics::kMaxWheels>& delta = deltas[static_cast<std::size_t>(l)];
      bool within = true;
      for (int i = 0; i < n; ++i) {
        double sum = 0.0;
        for (int j = 0; j < n; ++j) {
          sum -= lane.cache->inverse[static_cast<std::size_t>(i * n + j)] * slip[static_cast<std::size_t>(j)];
        }
        delta[static_cast<std::size_t>(i)] = sum;
        within = within && std::abs(lane.wheels[i].drive_impulse_ns + sum) <= lane.rows[static_cast<std::size_t>(i)].drive_limit;
      }
      within_friction[static_cast<std::size_t>(l)] = within;
    }
    for (int l = 0; l < Lanes; ++l) {
      if (!within_friction[static_cast<std::size_t>(l)]) continue;
      Lane& lane = lanes[static_cast<std::size_t>(l)];
      for (int i = 0; i < n; ++i) {
        const double delta = deltas[static_cast<std::size_t>(l)][static_cast<std::size_t>(i)];
        lane.wheels[i].drive_impulse_ns += delta;
        apply_drive(lane, i, delta);
      }
    }
    // Some wheel would slip: a clamped Gauss–Seidel sweep on the drive constraints.
    for (int i = 0; i < n; ++i) {
      for (int l = 0; l < Lanes; ++l) {
        if (within_friction[static_cast<std::size_t>(l)]) continue;
        Lane& lane = lanes[static_cast<std::size_t>(l)];
        WheelRuntime& w = lane.wheels[i];
        const Row& row = lane.rows[static_cast<std::size_t>(i)];
        const double old = w.drive_impulse_ns;
        w.drive_impulse_ns = std::clamp(old - drive_slip(lane, i) * row.drive_mass, -row.drive_limit, row.drive_limit);
        apply_drive(lane, i, w.drive_impulse_ns - old);
      }
    }
  }
  for (int l = 0; l < Lanes; ++l) problems[static_cast<std::size_t>(l)]->velocity = lanes[static_cast<std::size_t>(l)].v;
}

}  // namespace

ChassisVelocity solve_traction(const DriveModel& model, std::span<WheelRuntime> wheels, TractionCache& cache,
                               ChassisVelocity v, double h, int iterations) {
  TractionProblem problem{&model, wheels, &cache, v};
  solve_lanes<1>({&problem}, h, iterations);
  return problem.velocity;
}

void solve_traction_pair(TractionProblem& first, TractionProblem& second, double h, int iterations) {
  if (first.model->wheel_count != second.model->wheel_count) {
    solve_lanes<1>({&first}, h, iterations);
    solve_lanes<1>({&second}, h, iterations);
    return;
  }
  solve_lanes<2>({&first, &second}, h, iterations);
}

void solve_traction_four(std::array<TractionProblem*, 4> problems, double h, int iterations) {
  const int n = problems[0]->model->wheel_count;
  bool same = true;
  for (const TractionProblem* p : problems) same = same && p->model->wheel_count == n;
  if (same && cpu_has_avx()) {
    solve_traction_four_avx(problems, h, iterations);
    return;
  }
  solve_traction_pair(*problems[0], *problems[1], h, iterations);
  solve_traction_pair(*problems[2], *problems[3], h, iterations);
}

}  // namespace omni::field::detail
