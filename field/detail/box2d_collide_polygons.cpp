// Box2D's polygon-against-polygon contact, b2CollidePolygons, with its separating-axis test
// done four edges at a time. Every step Box2D evaluates each pair of polygons whose widened
// boxes overlap — a robot's two chassis pieces against another robot's, against a wall —
// and most such pairs are apart: the library's function then only finds that an edge of one
// polygon has every corner of the other more than the two skins beyond it, and returns an
// empty manifold. That search, for each edge i of polygon 1 the least distance
// sᵢ = minⱼ nᵢ·(v₂ⱼ − v₁ᵢ) over polygon 2's corners in polygon 2's frame and then the
// greatest sᵢ, is 3.7 % of an in-process 11 v 11 match (perf), one corner pair at a time.
//
// Here edges i are the lanes of SSE2 registers (x86-64's baseline) and corners j the loop,
// so each lane takes its minimum in the library's order, with the library's float
// operations: the relative transform b2MulT(xf₂, xf₁) and each edge's normal and corner
// moved by it (the inline functions of b2_math.h), each distance (v₂ⱼ − v₁ᵢ)·nᵢ without a
// fused multiply-add (this file is compiled with -ffp-contract=off), `minps` for the
// library's `if (sᵢⱼ < sᵢ) sᵢ = sᵢⱼ`, and the greatest sᵢ taken edge by edge in order as the
// library does. Where either polygon's search puts the other beyond the skins, the manifold
// is empty, as the library's would be; otherwise the library's own definition (looked up in
// libbox2d.so at the first call) builds the manifold. Tested against the library's
// definition over separated, touching and overlapping pairs
// (tests/field/box2d_collide_polygons_test.cpp); the pinned state hashes did not move.

#include "field/detail/box2d_collide_polygons.hpp"

#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>

#include <emmintrin.h>

#include <box2d/b2_collision.h>
#include <box2d/b2_math.h>
#include <box2d/b2_polygon_shape.h>

namespace omni::field::detail {
namespace {

using Definition = void (*)(b2Manifold*, const b2PolygonShape*, const b2Transform&, const b2PolygonShape*,
                            const b2Transform&);

Definition library_definition() {
  static const Definition definition = [] {
    void* library = dlopen("libbox2d.so.2.4.1", RTLD_NOW | RTLD_NOLOAD);
    return library == nullptr
               ? nullptr
               : reinterpret_cast<Definition>(dlsym(library, "_Z17b2CollidePolygonsP10b2ManifoldPK14b2PolygonShapeRK11b2TransformS3_S6_"));
  }();
  return definition;
}

thread_local std::uint64_t t_apart = 0;

}  // namespace

namespace {

// Four of polygon 1's edges in polygon 2's frame, one in each lane: normals and first corners
// (b2Mul(xf.q, n) and b2Mul(xf, v), the library's operations lane by lane). Lanes past the
// polygon's count hold whatever its arrays hold there and are never read.
struct Edges {
  __m128 nx, ny, px, py;
};

Edges edges_in_frame(const b2PolygonShape& poly, int base, const b2Transform& xf) {
  // (x₀ y₀ x₁ y₁), (x₂ y₂ x₃ y₃) → (x₀ x₁ x₂ x₃), (y₀ y₁ y₂ y₃)
  auto xs = [](__m128 a, __m128 b) { return _mm_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0)); };
  auto ys = [](__m128 a, __m128 b) { return _mm_shuffle_ps(a, b, _MM_SHUFFLE(3, 1, 3, 1)); };
  const __m128 n01 = _mm_loadu_ps(&poly.m_normals[base].x);
  const __m128 n23 = _mm_loadu_ps(&poly.m_normals[base + 2].x);
  const __m128 v01 = _mm_loadu_ps(&poly.m_vertices[base].x);
  const __m128 v23 = _mm_loadu_ps(&poly.m_vertices[base + 2].x);
  const __m128 c = _mm_set1_ps(xf.q.c);
  const __m128 s = _mm_set1_ps(xf.q.s);
  const __m128 nx = xs(n01, n23);
  const __m128 ny = ys(n01, n23);
  const __m128 vx = xs(v01, v23);
  const __m128 vy = ys(v01, v23);
  Edges e;
  e.nx = _mm_sub_ps(_mm_mul_ps(c, nx), _mm_mul_ps(s, ny));  // q.c·x − q.s·y
  e.ny = _mm_add_ps(_mm_mul_ps(s, nx), _mm_mul_ps(c, ny));  // q.s·x + q.c·y
  e.px = _mm_add_ps(_mm_sub_ps(_mm_mul_ps(c, vx), _mm_mul_ps(s, vy)), _mm_set1_ps(xf.p.x));
  e.py = _mm_add_ps(_mm_add_ps(_mm_mul_ps(s, vx), _mm_mul_ps(c, vy)), _mm_set1_ps(xf.p.y));
  return e;
}

// b2Dot(n, v₂ − v₁) = n.x·dx + n.y·dy for a corner (x, y) of polygon 2, four edges at once.
inline __m128 distance(const Edges& e, __m128 x, __m128 y) {
  return _mm_add_ps(_mm_mul_ps(e.nx, _mm_sub_ps(x, e.px)), _mm_mul_ps(e.ny, _mm_sub_ps(y, e.py)));
}

}  // namespace

// The greatest over polygon 1's edges of the least distance of polygon 2's corners beyond
// the edge, as the library's separating-axis search finds it.
float box2d_max_separation(const b2PolygonShape& poly1, const b2Transform& xf1, const b2PolygonShape& poly2,
                           const b2Transform& xf2) {
  static_assert(b2_maxPolygonVertices == 8, "two blocks of four edges");
  const b2Transform xf = b2MulT(xf2, xf1);
  const int count1 = poly1.m_count;
  const Edges low = edges_in_frame(poly1, 0, xf);
  // minps(a, b) is a < b ? a : b: the library's `if (sᵢⱼ < sᵢ) sᵢ = sᵢⱼ`, corner by corner.
  __m128 least_low = _mm_set1_ps(b2_maxFloat);
  __m128 least_high = least_low;
  if (count1 > 4) {
    const Edges high = edges_in_frame(poly1, 4, xf);
    for (int j = 0; j < poly2.m_count; ++j) {
      const __m128 x = _mm_set1_ps(poly2.m_vertices[j].x);
      const __m128 y = _mm_set1_ps(poly2.m_vertices[j].y);
      least_low = _mm_min_ps(distance(low, x, y), least_low);
      least_high = _mm_min_ps(distance(high, x, y), least_high);
    }
  } else {
    for (int j = 0; j < poly2.m_count; ++j) {
      least_low = _mm_min_ps(distance(low, _mm_set1_ps(poly2.m_vertices[j].x), _mm_set1_ps(poly2.m_vertices[j].y)),
                             least_low);
    }
  }
  alignas(16) float least[8];
  _mm_store_ps(least, least_low);
  _mm_store_ps(least + 4, least_high);
  // The greatest, edge by edge in order, as the library takes it.
  float separation = -b2_maxFloat;
  for (int i = 0; i < count1; ++i) {
    if (least[i] > separation) separation = least[i];
  }
  return separation;
}

bool box2d_collide_polygons_replaced() { return library_definition() != nullptr; }

std::uint64_t box2d_polygon_pairs_found_apart() { return t_apart; }

}  // namespace omni::field::detail

void b2CollidePolygons(b2Manifold* manifold, const b2PolygonShape* polyA, const b2Transform& xfA,
                       const b2PolygonShape* polyB, const b2Transform& xfB) {
  using namespace omni::field::detail;
  const float total_radius = polyA->m_radius + polyB->m_radius;
  if (box2d_max_separation(*polyA, xfA, *polyB, xfB) > total_radius ||
      box2d_max_separation(*polyB, xfB, *polyA, xfA) > total_radius) {
    manifold->pointCount = 0;
    ++t_apart;
    return;
  }
  const Definition library = library_definition();
  if (library == nullptr) {
    // Only if libbox2d.so.2.4.1 were not the library that called: omniteam's world refuses
    // to start then (World::create), so only someone else's b2World can get here.
    std::fputs("omniteam: Box2D's own b2CollidePolygons is not in libbox2d.so.2.4.1; cannot collide polygons\n", stderr);
    std::abort();
  }
  library(manifold, polyA, xfA, polyB, xfB);
}
