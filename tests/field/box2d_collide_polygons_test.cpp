// Box2D's polygon contact is omniteam's (field/detail/box2d_collide_polygons.cpp): Box2D's
// own step calls it, its separating-axis search finds the library's separation bit for bit,
// and every manifold it gives is the library's.

#include <bit>
#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

#include <box2d/box2d.h>
#include <gtest/gtest.h>

#include "field/detail/box2d_collide_polygons.hpp"
#include "field/world.hpp"
#include "tests/field/box2d_library.hpp"

namespace omni::field {
namespace {

constexpr const char* kCollidePolygons = "_Z17b2CollidePolygonsP10b2ManifoldPK14b2PolygonShapeRK11b2TransformS3_S6_";
using CollideFunction = void (*)(b2Manifold*, const b2PolygonShape*, const b2Transform&, const b2PolygonShape*,
                                 const b2Transform&);

CollideFunction library_collide() {
  return reinterpret_cast<CollideFunction>(testing::box2d_library_symbol(kCollidePolygons));
}

// The separating-axis search as Box2D 2.4.1 states it, one edge and one corner at a time.
float reference_separation(const b2PolygonShape& poly1, const b2Transform& xf1, const b2PolygonShape& poly2,
                           const b2Transform& xf2) {
  const b2Transform xf = b2MulT(xf2, xf1);
  float best = -b2_maxFloat;
  for (int i = 0; i < poly1.m_count; ++i) {
    const b2Vec2 n = b2Mul(xf.q, poly1.m_normals[i]);
    const b2Vec2 v1 = b2Mul(xf, poly1.m_vertices[i]);
    float least = b2_maxFloat;
    for (int j = 0; j < poly2.m_count; ++j) {
      const float distance = b2Dot(n, poly2.m_vertices[j] - v1);
      if (distance < least) least = distance;
    }
    if (least > best) best = least;
  }
  return best;
}

// A convex polygon of `corners` corners at jittered angles on a circle of `radius`.
b2PolygonShape random_polygon(std::mt19937& random, int corners, float radius) {
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  b2Vec2 points[b2_maxPolygonVertices];
  const float offset = 6.0f * unit(random);
  for (int k = 0; k < corners; ++k) {
    const float angle = offset + 2.0f * std::numbers::pi_v<float> * (static_cast<float>(k) + 0.4f * unit(random)) /
                                     static_cast<float>(corners);
    points[k].Set(radius * std::cos(angle), radius * std::sin(angle));
  }
  b2PolygonShape shape;
  shape.Set(points, corners);
  return shape;
}

b2Transform random_transform(std::mt19937& random, float spread) {
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  b2Transform xf;
  xf.Set(b2Vec2(spread * unit(random), spread * unit(random)), 4.0f * unit(random));
  return xf;
}

TEST(Box2dCollidePolygons, Box2dsOwnStepReachesTheReplacement) {
  ASSERT_TRUE(World::create(WorldSpec{}).ok());  // the world links the replacement in
  void* ours = testing::bound_symbol(kCollidePolygons);
  ASSERT_NE(ours, nullptr);
  ASSERT_NE(library_collide(), nullptr);
  EXPECT_NE(ours, reinterpret_cast<void*>(library_collide())) << "the program's definition is the library's";
  // Two boxes 5 cm apart: their widened broad-phase boxes overlap, so Box2D evaluates the
  // pair each step, and finds it apart.
  b2World world(b2Vec2(0.0f, 0.0f));
  for (int k = 0; k < 2; ++k) {
    b2BodyDef def;
    def.type = b2_dynamicBody;
    def.position.Set(0.25f * static_cast<float>(k), 0.0f);
    b2PolygonShape box;
    box.SetAsBox(0.1f, 0.1f);
    world.CreateBody(&def)->CreateFixture(&box, 1.0f);
  }
  const std::uint64_t before = detail::box2d_polygon_pairs_found_apart();
  for (int s = 0; s < 10; ++s) world.Step(0.001f, 8, 3);
  EXPECT_EQ(world.GetContactCount(), 1);
  EXPECT_EQ(detail::box2d_polygon_pairs_found_apart() - before, 10u);
}

TEST(Box2dCollidePolygons, FindsTheLibrarysSeparationBitForBit) {
  std::mt19937 random(20261225);
  for (int trial = 0; trial < 20000; ++trial) {
    const b2PolygonShape a = random_polygon(random, 3 + trial % 6, 0.05f + 0.2f * static_cast<float>(trial % 7));
    const b2PolygonShape b = random_polygon(random, 3 + (trial / 6) % 6, 0.05f + 0.15f * static_cast<float>(trial % 5));
    const b2Transform xa = random_transform(random, 0.6f);
    const b2Transform xb = random_transform(random, 0.6f);
    const float expected = reference_separation(a, xa, b, xb);
    const float found = detail::box2d_max_separation(a, xa, b, xb);
    ASSERT_EQ(std::bit_cast<std::uint32_t>(found), std::bit_cast<std::uint32_t>(expected))
        << "trial " << trial << ": " << found << " against " << expected;
  }
}

TEST(Box2dCollidePolygons, GivesTheLibrarysManifoldApartTouchingAndOverlapping) {
  const CollideFunction library = library_collide();
  ASSERT_NE(library, nullptr);
  std::mt19937 random(7);
  int apart = 0;
  int touching = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const b2PolygonShape a = random_polygon(random, 3 + trial % 6, 0.09f);
    const b2PolygonShape b = random_polygon(random, 3 + (trial / 6) % 6, 0.09f);
    // Centres 0 to 0.3 m apart: from overlapping through touching to clear.
    const b2Transform xa = random_transform(random, 0.15f);
    const b2Transform xb = random_transform(random, 0.15f);
    b2Manifold ours;
    b2Manifold theirs;
    std::memset(static_cast<void*>(&ours), 0xa5, sizeof ours);  // what neither writes stays alike
    std::memset(static_cast<void*>(&theirs), 0xa5, sizeof theirs);
    b2CollidePolygons(&ours, &a, xa, &b, xb);
    library(&theirs, &a, xa, &b, xb);
    ASSERT_EQ(ours.pointCount, theirs.pointCount) << "trial " << trial;
    ASSERT_EQ(std::memcmp(&ours, &theirs, sizeof ours), 0) << "trial " << trial;
    (theirs.pointCount == 0 ? apart : touching) += 1;
  }
  // Both kinds, plenty of each.
  EXPECT_GT(apart, 2000);
  EXPECT_GT(touching, 2000);
}

}  // namespace
}  // namespace omni::field
