// Box2D's polygon bounding box is omniteam's (field/detail/box2d_polygon_aabb.cpp): it is the
// one Box2D's own code calls, and it gives the library's bits exactly.

#include <array>
#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

#include <box2d/box2d.h>
#include <gtest/gtest.h>

#include "field/world.hpp"
#include "tests/field/box2d_library.hpp"

namespace omni::field {
namespace {

constexpr const char* kComputeAabb = "_ZNK14b2PolygonShape11ComputeAABBEP6b2AABBRK11b2Transformi";
// A member function in the Itanium C++ ABI: `this` first, the reference as a pointer.
using ComputeAabbFunction = void (*)(const b2PolygonShape*, b2AABB*, const b2Transform*, int32);

// The library's own definition, looked up in libbox2d.so itself (its dependencies have none).
void* library_definition() { return testing::box2d_library_symbol(kComputeAabb); }

TEST(Box2dPolygonAabb, Box2dsOwnVirtualCallsReachTheReplacement) {
  // The world makes sure the replacement is linked in wherever it is used.
  ASSERT_TRUE(World::create(WorldSpec{}).ok());
  void* ours = testing::bound_symbol(kComputeAabb);
  void* theirs = library_definition();
  ASSERT_NE(ours, nullptr);
  ASSERT_NE(theirs, nullptr) << "libbox2d.so.2.4.1 is not loaded: " << dlerror();
  EXPECT_NE(ours, theirs) << "the program's definition is the library's";
  // b2PolygonShape's virtual table is the library's; the loader filled its ComputeAABB slot
  // with the program's definition. Its eight slots: two destructors and six functions.
  b2PolygonShape shape;
  shape.SetAsBox(1.0f, 2.0f);
  const auto* table = *reinterpret_cast<void* const* const*>(&shape);
  int ours_found = 0;
  int theirs_found = 0;
  for (int slot = 0; slot < 8; ++slot) {
    ours_found += table[slot] == ours ? 1 : 0;
    theirs_found += table[slot] == theirs ? 1 : 0;
  }
  EXPECT_EQ(ours_found, 1);
  EXPECT_EQ(theirs_found, 0);
  // And as Box2D uses it: a body's fixture bound where it stands.
  b2World world(b2Vec2(0.0f, 0.0f));
  b2BodyDef def;
  def.type = b2_dynamicBody;
  def.position.Set(3.0f, -1.0f);
  def.angle = 0.5f;
  b2Body* body = world.CreateBody(&def);
  b2Fixture* fixture = body->CreateFixture(&shape, 1.0f);
  world.Step(0.001f, 8, 3);
  b2AABB expected;
  reinterpret_cast<ComputeAabbFunction>(theirs)(&shape, &expected, &body->GetTransform(), 0);
  const b2AABB& fat = fixture->GetAABB(0);
  // The broad phase's box (the bound, widened) holds the library's exact bound.
  EXPECT_LE(fat.lowerBound.x, expected.lowerBound.x);
  EXPECT_LE(fat.lowerBound.y, expected.lowerBound.y);
  EXPECT_GE(fat.upperBound.x, expected.upperBound.x);
  EXPECT_GE(fat.upperBound.y, expected.upperBound.y);
}

TEST(Box2dPolygonAabb, GivesTheLibrarysBitsForEveryVertexCountAndTransform) {
  const auto theirs = reinterpret_cast<ComputeAabbFunction>(library_definition());
  ASSERT_NE(theirs, nullptr);
  std::mt19937 random(20261224);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::array<int, b2_maxPolygonVertices + 1> seen{};
  for (int trial = 0; trial < 3000; ++trial) {
    // A convex polygon of 3 to 8 corners on a circle, at jittered angles around it and some
    // way off the origin: no two corners near each other, so Set keeps every one.
    const int corners = 3 + trial % (b2_maxPolygonVertices - 2);
    const float radius = 0.05f + 3.0f * unit(random);
    const b2Vec2 centre(unit(random) - 0.5f, unit(random) - 0.5f);
    const float turn = 2.0f * std::numbers::pi_v<float> * unit(random);
    std::array<b2Vec2, b2_maxPolygonVertices> points{};
    for (int i = 0; i < corners; ++i) {
      const float a = turn + 2.0f * std::numbers::pi_v<float> * (static_cast<float>(i) + 0.6f * unit(random)) /
                                 static_cast<float>(corners);
      points[static_cast<std::size_t>(i)] = centre + radius * b2Vec2(std::cos(a), std::sin(a));
    }
    b2PolygonShape shape;
    if (trial % 7 == 0) {
      shape.SetAsBox(radius, 0.5f * radius);  // the walls' pieces
    } else {
      shape.Set(points.data(), corners);
    }
    ++seen[static_cast<std::size_t>(shape.m_count)];
    // Transforms: at rest at the origin (zeros of both signs), and anywhere on a field.
    b2Transform xf;
    switch (trial % 4) {
      case 0: xf.SetIdentity(); break;
      case 1: xf.Set(b2Vec2(-0.0f, 0.0f), std::numbers::pi_v<float>); break;
      default: xf.Set(b2Vec2(20.0f * unit(random) - 10.0f, 14.0f * unit(random) - 7.0f), 20.0f * unit(random) - 10.0f);
    }
    b2AABB mine;
    b2AABB library;
    shape.ComputeAABB(&mine, xf, 0);
    theirs(&shape, &library, &xf, 0);
    ASSERT_EQ(std::memcmp(&mine, &library, sizeof(b2AABB)), 0)
        << "trial " << trial << ", " << shape.m_count << " vertices: (" << mine.lowerBound.x << ", "
        << mine.lowerBound.y << ")–(" << mine.upperBound.x << ", " << mine.upperBound.y << ") against ("
        << library.lowerBound.x << ", " << library.lowerBound.y << ")–(" << library.upperBound.x << ", "
        << library.upperBound.y << ")";
  }
  // Every vertex count was among them (Set kept every corner it was given).
  for (int count = 3; count <= b2_maxPolygonVertices; ++count) {
    EXPECT_GT(seen[static_cast<std::size_t>(count)], 0) << count << " vertices";
  }
}

}  // namespace
}  // namespace omni::field
