#pragma once
// omniteam's own b2PolygonShape::ComputeAABB (field/detail/box2d_polygon_aabb.cpp): the same
// bounding box, four coordinates at a time.

namespace omni::field::detail {

/// Referenced by World::create, so the object with the replacement is always linked in
/// (nothing else names it: Box2D reaches it through b2PolygonShape's virtual table, which
/// the dynamic loader fills at load time). Returns true.
bool box2d_polygon_aabb_replaced();

}  // namespace omni::field::detail
