// Box2D's profiling clock is omniteam's and stopped (field/detail/box2d_timer.cpp): the
// replacement is really the one Box2D calls, in a program that links the field.

#include <chrono>
#include <thread>

#include <box2d/box2d.h>
#include <gtest/gtest.h>

#include "field/world.hpp"
#include "tests/field/box2d_library.hpp"

namespace omni::field {
namespace {

TEST(Box2dTimer, TheProfileClockReadsNothingInsideBox2dEither) {
  // Directly: a timer across 5 ms of wall time reads 0.
  b2Timer timer;
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(timer.GetMilliseconds(), 0.0f);
  // And as Box2D's own code uses it: the profile of a step with bodies in contact is 0.
  b2World world(b2Vec2(0.0f, -10.0f));
  b2BodyDef ground_def;
  b2Body* ground = world.CreateBody(&ground_def);
  b2PolygonShape box;
  box.SetAsBox(10.0f, 0.5f);
  ground->CreateFixture(&box, 0.0f);
  b2Body* body = testing::add_ball(world, b2Vec2(0.0f, 1.0f), 0.5f);
  for (int i = 0; i < 200; ++i) world.Step(1.0f / 60.0f, 8, 3);
  EXPECT_EQ(world.GetProfile().step, 0.0f);
  EXPECT_EQ(world.GetProfile().solve, 0.0f);
  EXPECT_LT(body->GetPosition().y, 1.01f) << "the physics itself ran";
  // The world makes sure the replacement is linked in wherever it is used.
  EXPECT_TRUE(World::create(WorldSpec{}).ok());
}

}  // namespace
}  // namespace omni::field
