#pragma once
// omniteam's own b2CollidePolygons (field/detail/box2d_collide_polygons.cpp): the library's
// separating-axis search four edges at a time, the library's own definition for pairs that
// touch.

#include <cstdint>

#include <box2d/b2_math.h>
#include <box2d/b2_polygon_shape.h>

namespace omni::field::detail {

/// Referenced by World::create, so the object with the replacement is always linked in
/// (Box2D's polygon contact reaches it through the library's procedure linkage table).
/// False if the library's own definition, which builds the manifold of touching pairs,
/// cannot be found in libbox2d.so.2.4.1.
bool box2d_collide_polygons_replaced();

/// max over poly1's edges i of min over poly2's corners j of nᵢ·(v₂ⱼ − v₁ᵢ), in poly2's
/// frame: the separation the library's search finds (bit for bit), SSE2 lanes over i.
float box2d_max_separation(const b2PolygonShape& poly1, const b2Transform& xf1, const b2PolygonShape& poly2,
                           const b2Transform& xf2);

/// How many polygon pairs, on this thread, the replacement found apart without the library.
std::uint64_t box2d_polygon_pairs_found_apart();

}  // namespace omni::field::detail
