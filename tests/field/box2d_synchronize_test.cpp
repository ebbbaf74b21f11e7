// Box2D's broad-phase update is omniteam's (field/detail/box2d_synchronize.cpp): it is the one
// Box2D's own step calls, it takes rotations and bounds from the step before, and every body,
// fixture box and broad-phase tree comes out as the library's own definition leaves them.

#include <bit>
#include <cstdint>
#include <memory>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include <box2d/box2d.h>
#include <gtest/gtest.h>

#include "field/detail/box2d_synchronize.hpp"
#include "field/world.hpp"
#include "tests/field/box2d_library.hpp"

// AddressSanitizer keeps freed memory out of use for a while (GCC says so with a macro,
// clang with a feature).
#if defined(__SANITIZE_ADDRESS__)
#define OMNI_FREED_MEMORY_WAITS 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OMNI_FREED_MEMORY_WAITS 1
#endif
#endif

namespace omni::field {
namespace {

constexpr const char* kSynchronizeFixtures = "_ZN6b2Body19SynchronizeFixturesEv";

std::uint32_t bits(float value) { return std::bit_cast<std::uint32_t>(value); }

// A field of its own: walls, robot-like bodies of two polygon halves, a ball, pushed about at
// random (the same pushes for the same seed), one body now and then put somewhere else or
// taken out and back, one fired at a wall fast enough for Box2D's time-of-impact pass.
class Field {
 public:
  explicit Field(float chassis_radius) : world_(b2Vec2(0.0f, 0.0f)) {
    b2BodyDef wall_def;
    b2Body* walls = world_.CreateBody(&wall_def);
    const float half_length = 3.0f;
    const float half_width = 2.0f;
    const b2Vec2 centres[4] = {{0.0f, half_width + 0.1f}, {0.0f, -half_width - 0.1f}, {half_length + 0.1f, 0.0f},
                               {-half_length - 0.1f, 0.0f}};
    const b2Vec2 halves[4] = {{half_length + 0.2f, 0.1f}, {half_length + 0.2f, 0.1f}, {0.1f, half_width + 0.2f},
                              {0.1f, half_width + 0.2f}};
    for (int i = 0; i < 4; ++i) {
      b2PolygonShape box;
      box.SetAsBox(halves[i].x, halves[i].y, centres[i], 0.0f);
      walls->CreateFixture(&box, 0.0f);
    }
    for (int r = 0; r < 12; ++r) {
      b2BodyDef def;
      def.type = b2_dynamicBody;
      def.allowSleep = false;
      def.position.Set(-1.0f + 0.19f * static_cast<float>(r % 10), r < 10 ? -1.0f + 0.2f * static_cast<float>(r % 3) : 1.2f);
      def.angle = 0.3f * static_cast<float>(r);
      b2Body* body = world_.CreateBody(&def);
      // Two convex halves of a circle of the radius, as omniteam's chassis.
      for (int half = 0; half < 2; ++half) {
        b2Vec2 points[7];
        for (int k = 0; k < 7; ++k) {
          const double angle = std::numbers::pi * (static_cast<double>(half) + static_cast<double>(k) / 6.0);
          points[k].Set(chassis_radius * static_cast<float>(std::cos(angle)), chassis_radius * static_cast<float>(std::sin(angle)));
        }
        b2PolygonShape shape;
        shape.Set(points, 7);
        body->CreateFixture(&shape, 1.0f);
      }
      bodies_.push_back(body);
    }
    bodies_.push_back(testing::add_ball(world_, b2Vec2(0.5f, 0.5f), 0.0215f, /*allow_sleep=*/false));
  }

  void step(std::mt19937& random, int index) {
    std::uniform_real_distribution<float> push(-30.0f, 30.0f);
    for (b2Body* body : bodies_) {
      // A pull towards the middle keeps them in a crowd.
      const b2Vec2 pull = -0.5f * body->GetMass() * body->GetPosition();
      body->ApplyForceToCenter(pull + 0.01f * b2Vec2(push(random), push(random)), true);
      body->ApplyTorque(0.0001f * push(random), true);
    }
    if (index % 97 == 13) {  // placed elsewhere, as a referee does
      bodies_[static_cast<std::size_t>(index % 12)]->SetTransform(b2Vec2(0.2f * push(random) / 30.0f, 0.0f), push(random));
    }
    if (index % 211 == 50) bodies_[3]->SetEnabled(false);  // taken out: its proxies go
    if (index % 211 == 120) bodies_[3]->SetEnabled(true);   // and back, new proxies
    // At a wall, 12 cm a step, each way in turn: fast enough for Box2D's time-of-impact pass,
    // and for the broad phase to stretch the body's tree box ahead of it and shrink it after.
    if (index % 150 == 0) {
      const float speed = (index / 150) % 2 == 0 ? 120.0f : -120.0f;
      bodies_[11]->SetLinearVelocity((index / 300) % 2 == 0 ? b2Vec2(0.0f, speed) : b2Vec2(speed, 0.0f));
    }
    world_.Step(0.001f, 8, 3);
  }

  // Every number a step leaves that the synchronisation touches or that follows from it.
  void expect_same_as(const Field& other, int step) const {
    for (std::size_t i = 0; i < bodies_.size(); ++i) {
      const b2Body* a = bodies_[i];
      const b2Body* b = other.bodies_[i];
      ASSERT_EQ(bits(a->GetPosition().x), bits(b->GetPosition().x)) << "body " << i << " at step " << step;
      ASSERT_EQ(bits(a->GetPosition().y), bits(b->GetPosition().y)) << "body " << i << " at step " << step;
      ASSERT_EQ(bits(a->GetAngle()), bits(b->GetAngle())) << "body " << i << " at step " << step;
      ASSERT_EQ(bits(a->GetTransform().q.s), bits(b->GetTransform().q.s)) << "body " << i << " at step " << step;
      ASSERT_EQ(bits(a->GetLinearVelocity().x), bits(b->GetLinearVelocity().x)) << "body " << i << " at step " << step;
      ASSERT_EQ(bits(a->GetAngularVelocity()), bits(b->GetAngularVelocity())) << "body " << i << " at step " << step;
      const b2Fixture* fa = a->GetFixtureList();
      const b2Fixture* fb = b->GetFixtureList();
      for (; fa != nullptr && fb != nullptr; fa = fa->GetNext(), fb = fb->GetNext()) {
        if (!a->IsEnabled()) continue;  // no proxies
        const b2AABB& ba = fa->GetAABB(0);
        const b2AABB& bb = fb->GetAABB(0);
        ASSERT_EQ(bits(ba.lowerBound.x), bits(bb.lowerBound.x)) << "body " << i << " at step " << step;
        ASSERT_EQ(bits(ba.lowerBound.y), bits(bb.lowerBound.y)) << "body " << i << " at step " << step;
        ASSERT_EQ(bits(ba.upperBound.x), bits(bb.upperBound.x)) << "body " << i << " at step " << step;
        ASSERT_EQ(bits(ba.upperBound.y), bits(bb.upperBound.y)) << "body " << i << " at step " << step;
      }
    }
    // The broad phase's tree of widened boxes: each proxy's box, and what it found.
    const std::vector<b2AABB> boxes = tree_boxes();
    const std::vector<b2AABB> other_boxes = other.tree_boxes();
    ASSERT_EQ(boxes.size(), other_boxes.size()) << "at step " << step;
    for (std::size_t k = 0; k < boxes.size(); ++k) {
      ASSERT_EQ(bits(boxes[k].lowerBound.x), bits(other_boxes[k].lowerBound.x)) << "proxy " << k << " at step " << step;
      ASSERT_EQ(bits(boxes[k].lowerBound.y), bits(other_boxes[k].lowerBound.y)) << "proxy " << k << " at step " << step;
      ASSERT_EQ(bits(boxes[k].upperBound.x), bits(other_boxes[k].upperBound.x)) << "proxy " << k << " at step " << step;
      ASSERT_EQ(bits(boxes[k].upperBound.y), bits(other_boxes[k].upperBound.y)) << "proxy " << k << " at step " << step;
    }
    ASSERT_EQ(world_.GetTreeHeight(), other.world_.GetTreeHeight()) << "at step " << step;
    ASSERT_EQ(world_.GetTreeBalance(), other.world_.GetTreeBalance()) << "at step " << step;
    ASSERT_EQ(bits(world_.GetTreeQuality()), bits(other.world_.GetTreeQuality())) << "at step " << step;
    ASSERT_EQ(world_.GetContactCount(), other.world_.GetContactCount()) << "at step " << step;
  }

  // Every broad-phase proxy's tree box, in the order of the bodies and their fixtures.
  std::vector<b2AABB> tree_boxes() const {
    struct Collect {
      const b2BroadPhase* broad_phase;
      std::vector<std::pair<const b2Fixture*, b2AABB>> found;
      bool QueryCallback(int32 proxy) {
        const auto* p = static_cast<const b2FixtureProxy*>(broad_phase->GetUserData(proxy));
        found.emplace_back(p->fixture, broad_phase->GetFatAABB(proxy));
        return true;
      }
    };
    const b2BroadPhase& broad_phase = world_.GetContactManager().m_broadPhase;
    Collect collect{&broad_phase, {}};
    b2AABB everywhere;
    everywhere.lowerBound.Set(-1e6f, -1e6f);
    everywhere.upperBound.Set(1e6f, 1e6f);
    broad_phase.Query(&collect, everywhere);
    std::vector<b2AABB> boxes;
    for (const b2Body* body : bodies_) {
      for (const b2Fixture* f = body->GetFixtureList(); f != nullptr; f = f->GetNext()) {
        for (const auto& [fixture, box] : collect.found) {
          if (fixture == f) boxes.push_back(box);
        }
      }
    }
    return boxes;
  }

  // A step with no push and nothing moved: bodies at rest stay where they were built.
  void rest() { world_.Step(0.001f, 8, 3); }

  std::vector<const void*> fixtures() const {
    std::vector<const void*> all;
    for (const b2Body* body : bodies_) {
      for (const b2Fixture* f = body->GetFixtureList(); f != nullptr; f = f->GetNext()) all.push_back(f);
    }
    return all;
  }

  int touching() const {
    int count = 0;
    for (const b2Contact* c = world_.GetContactList(); c != nullptr; c = c->GetNext()) count += c->IsTouching() ? 1 : 0;
    return count;
  }

 private:
  b2World world_;
  std::vector<b2Body*> bodies_;
};

// Steps `remembering` with the memo, inside a step scope, and `library` with Box2D's own
// definition, each from the same seed, comparing them after every step.
void play_side_by_side(Field& remembering, Field& library, int steps, int* touching_steps) {
  std::mt19937 random_a(7);
  std::mt19937 random_b(7);
  const std::uint64_t serial = detail::new_box2d_world_serial();
  for (int s = 0; s < steps; ++s) {
    {
      const detail::Box2dStepScope scope(serial);
      remembering.step(random_a, s);
    }
    detail::remember_box2d_bounds(false);
    library.step(random_b, s);
    detail::remember_box2d_bounds(true);
    remembering.expect_same_as(library, s);
    if (::testing::Test::HasFatalFailure()) return;
    *touching_steps += remembering.touching() > 0 ? 1 : 0;
  }
}

TEST(Box2dSynchronize, Box2dsOwnStepReachesTheReplacement) {
  ASSERT_TRUE(World::create(WorldSpec{}).ok());  // the world links the replacement in
  void* ours = testing::bound_symbol(kSynchronizeFixtures);
  void* theirs = testing::box2d_library_symbol(kSynchronizeFixtures);
  ASSERT_NE(ours, nullptr);
  ASSERT_NE(theirs, nullptr);
  EXPECT_NE(ours, theirs) << "the program's definition is the library's";
}

TEST(Box2dSynchronize, LeavesEveryBodyBoxAndTreeAsTheLibrarysOwnDefinition) {
  Field remembering(0.09f);
  Field library(0.09f);
  const detail::Box2dRecalls before = detail::box2d_recalls();
  int touching_steps = 0;
  constexpr int kSteps = 3000;
  play_side_by_side(remembering, library, kSteps, &touching_steps);
  const detail::Box2dRecalls after = detail::box2d_recalls();
  // The memo was used: most steps took each body's rotation (13 bodies) and each fixture's
  // bound (25 fixtures) from the step before; placements, the fast body's time-of-impact
  // steps and the taken-out body miss it.
  EXPECT_GT(after.rotations - before.rotations, static_cast<std::uint64_t>(0.9 * kSteps * 13));
  EXPECT_GT(after.bounds - before.bounds, static_cast<std::uint64_t>(0.9 * kSteps * 25));
  EXPECT_LE(after.rotations - before.rotations, static_cast<std::uint64_t>(kSteps * 13));
  // And the bodies met: contacts were solved, not just boxes moved.
  EXPECT_GT(touching_steps, kSteps / 2);
}

TEST(Box2dSynchronize, AWorldNeverTakesTheBoundsOfAnotherThatStoodInItsPlace) {
  // A first field, one step at rest and gone; a second of smaller shapes, built the same way
  // and at the same places — its fixtures take the first one's addresses and proxy ids, and
  // its first step starts from the transforms the first one's step ended at: it must bound
  // its own shapes, not take the first field's bounds.
  std::vector<const void*> first_fixtures;
  {
    Field first(0.09f);
    const detail::Box2dStepScope scope(detail::new_box2d_world_serial());
    first.rest();
    first_fixtures = first.fixtures();
  }
  Field remembering(0.06f);
#if !defined(OMNI_FREED_MEMORY_WAITS)
  EXPECT_EQ(remembering.fixtures(), first_fixtures) << "the allocator put the second field elsewhere: the test's premise";
#endif
  Field library(0.06f);
  int touching_steps = 0;
  play_side_by_side(remembering, library, 300, &touching_steps);
}

TEST(Box2dSynchronize, OmniteamsWorldTakesEachRotationAndBoundFromTheStepBefore) {
  WorldSpec spec;
  for (int r = 0; r < 4; ++r) spec.robots.push_back({RobotSpec{}, Pose{-1.0 + 0.6 * r, 0.5, 0.1 * r}, true});
  Result<World> created = World::create(spec);
  ASSERT_TRUE(created.ok()) << created.error().message;
  World world = std::move(created).value();
  Result<World> created_library = World::create(spec);
  ASSERT_TRUE(created_library.ok());
  World library = std::move(created_library).value();
  RobotCommand command;
  for (int w = 0; w < 4; ++w) command.voltages_v[static_cast<std::size_t>(w)] = w % 2 == 0 ? 6.0 : -4.0;
  for (int r = 0; r < 4; ++r) {
    ASSERT_TRUE(world.set_command(r, command).ok());
    ASSERT_TRUE(library.set_command(r, command).ok());
  }
  world.step();  // the first step has nothing to remember
  detail::remember_box2d_bounds(false);
  library.step();
  detail::remember_box2d_bounds(true);
  const detail::Box2dRecalls before = detail::box2d_recalls();
  constexpr int kSteps = 500;
  for (int s = 0; s < kSteps; ++s) {
    world.step();
    detail::remember_box2d_bounds(false);
    library.step();
    detail::remember_box2d_bounds(true);
  }
  const detail::Box2dRecalls after = detail::box2d_recalls();
  // Four robots of two pieces and the ball: every rotation and every bound, each step.
  EXPECT_EQ(after.rotations - before.rotations, static_cast<std::uint64_t>(kSteps * 5));
  EXPECT_EQ(after.bounds - before.bounds, static_cast<std::uint64_t>(kSteps * 9));
  EXPECT_EQ(world.state_hash(), library.state_hash());
  EXPECT_NE(world.robot(0).pose_field.x_m, spec.robots[0].pose_field.x_m) << "the robots did not move";
}

}  // namespace
}  // namespace omni::field
