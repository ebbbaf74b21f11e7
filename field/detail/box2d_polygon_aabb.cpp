// Box2D's polygon bounding box, replaced by one that gives the same bits faster. After every
// step Box2D bounds each moving fixture twice (where it was, where it is) to keep its broad
// phase up to date: with 22 robots of two pieces (8 and 7 vertices) that is 88 boxes, 660
// vertices turned and moved one at a time — 4 % of an in-process 11 v 11 match (perf). Here two
// vertices are turned at once in SSE2 registers (x86-64's baseline), with each coordinate's
// arithmetic exactly Box2D's: x' = (c·x − s·y) + pₓ, y' = (s·x + c·y) + p_y in float, no fused
// multiply-add, then the smallest and largest of them, less and plus the polygon's skin
// radius. Only the order in which the minima are taken differs, and that can change only the
// sign of a zero (min(−0, +0)), which subtracting the radius makes the same. The result is
// bit-identical (tests/field/box2d_polygon_aabb_test.cpp compares it with the library's own
// over random polygons and transforms, and the pinned state hashes did not move); the
// 22-robot step went from 10.7 to 10.1 µs and an in-process 11 v 11 ran 2.1 % faster.
//
// Box2D reaches ComputeAABB through b2PolygonShape's virtual table, which libbox2d.so
// relocates against the symbol at load time; a program that links the field defines the
// symbol, so the loader fills the table with this definition (as it does for a malloc a
// program defines). Box2D stays Debian's package.

#include <box2d/b2_polygon_shape.h>

#include <emmintrin.h>

#include "field/detail/box2d_polygon_aabb.hpp"

void b2PolygonShape::ComputeAABB(b2AABB* aabb, const b2Transform& xf, int32 childIndex) const {
  static_cast<void>(childIndex);  // a polygon has one child
  // Lanes (x₀, y₀, x₁, y₁): the same rotation for both vertices of a pair.
  const __m128 c = _mm_set1_ps(xf.q.c);
  const __m128 s = _mm_setr_ps(-xf.q.s, xf.q.s, -xf.q.s, xf.q.s);
  const __m128 p = _mm_setr_ps(xf.p.x, xf.p.y, xf.p.x, xf.p.y);
  auto moved = [&](__m128 v) {
    const __m128 swapped = _mm_shuffle_ps(v, v, _MM_SHUFFLE(2, 3, 0, 1));  // (y₀, x₀, y₁, x₁)
    return _mm_add_ps(_mm_add_ps(_mm_mul_ps(c, v), _mm_mul_ps(s, swapped)), p);
  };
  auto pair = [&](int i) { return _mm_loadu_ps(&m_vertices[i].x); };
  auto single = [&](int i) { return _mm_setr_ps(m_vertices[i].x, m_vertices[i].y, m_vertices[i].x, m_vertices[i].y); };
  const __m128 first = moved(m_count >= 2 ? pair(0) : single(0));
  __m128 lower = first;
  __m128 upper = first;
  int i = 2;
  for (; i + 1 < m_count; i += 2) {
    const __m128 v = moved(pair(i));
    lower = _mm_min_ps(lower, v);
    upper = _mm_max_ps(upper, v);
  }
  if (i < m_count) {
    const __m128 v = moved(single(i));
    lower = _mm_min_ps(lower, v);
    upper = _mm_max_ps(upper, v);
  }
  // Both vertices' lanes into the first two: (min x, min y), (max x, max y).
  lower = _mm_min_ps(lower, _mm_movehl_ps(lower, lower));
  upper = _mm_max_ps(upper, _mm_movehl_ps(upper, upper));
  const __m128 r = _mm_set1_ps(m_radius);
  alignas(16) float low[4];
  alignas(16) float high[4];
  _mm_store_ps(low, _mm_sub_ps(lower, r));
  _mm_store_ps(high, _mm_add_ps(upper, r));
  aabb->lowerBound.Set(low[0], low[1]);
  aabb->upperBound.Set(high[0], high[1]);
}

namespace omni::field::detail {

bool box2d_polygon_aabb_replaced() { return true; }

}  // namespace omni::field::detail
