// Box2D's broad-phase update after a step, b2Body::SynchronizeFixtures, replaced by one that
// remembers what the step before worked out. After every step Box2D bounds each moving
// fixture twice — at the transform the body had when the step began, and at the one it has
// now — to sweep its broad-phase box, and it works out the first transform's rotation anew
// (a sinf and a cosf). But a step begins where the one before ended: its first transform is
// the last step's second one, bit for bit, and so is its bound. This definition keeps, per
// broad-phase proxy, the transform it last bounded the fixture at and that bound, and per body
// the angle it last stood at and that angle's rotation; a bound or rotation is taken from the
// memo only when the angle's or the transform's bits are the ones it was worked out for, so
// every number is the library's (the rotation is a pure function of the angle, the bound of
// the shape and the transform). Each step of a 22-robot field then works out 23 rotations and
// 45 bounds instead of 46 and 90.
//
// A bound may be remembered only while the shape does not change: within a step of
// omniteam's world (Box2dStepScope, around World::step's b2World::Step), whose fixtures keep
// their shapes from creation to the world's end; the memo's entries carry the world's serial
// number, never reused in the process, so one world's bounds are never taken for another's.
// Outside such a scope (a b2World of someone else's, b2Body::SetType), for a body asleep and
// with the memo switched off, the library's own definition runs (World::create refuses to
// start if it cannot be found). The rotation and the bound are what the
// library computes, in its order: the first transform's position is the sweep's centre less
// the rotated local centre (no fused multiply-add: this file is compiled with
// -ffp-contract=off), each proxy's box the union of the two bounds, moved by the difference of
// their centres. Tested against the library's own definition world by world
// (tests/field/box2d_synchronize_test.cpp), and the pinned state hashes did not move.

#include "field/detail/box2d_synchronize.hpp"

#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>

#include <atomic>
#include <bit>
#include <cmath>

#include <box2d/b2_body.h>
#include <box2d/b2_broad_phase.h>
#include <box2d/b2_contact_manager.h>
#include <box2d/b2_fixture.h>
#include <box2d/b2_world.h>

namespace omni::field::detail {
namespace {

// Proxy ids are indices into the broad phase's tree of leaves and inner nodes: a field of 32
// robots of two pieces, the ball and the walls stays below 256.
constexpr int kEntries = 512;

// A transform as the bits of its p.x, p.y, q.s, q.c.
struct TransformBits {
  std::uint32_t p_x, p_y, q_s, q_c;
  bool operator==(const TransformBits&) const = default;
};

// Plain numbers (Box2D's vectors have constructors, and a thread-local array of them would
// be initialised at run time, with a guard on every access).
struct Entry {
  std::uint64_t world = 0;  // the world whose step bounded it; 0: no bound
  const b2Fixture* fixture = nullptr;
  std::int32_t child = 0;
  TransformBits transform = {};
  float bound[4] = {};              // lower x, lower y, upper x, upper y
  bool has_rotation = false;        // of the body whose first proxy this is
  std::uint32_t angle = 0;          // as bits
  float sine = 0.0f;
  float cosine = 0.0f;
};

thread_local std::uint64_t t_world = 0;
thread_local bool t_remember = true;
thread_local Entry t_entries[kEntries];
thread_local Box2dRecalls t_recalls;

std::atomic<std::uint64_t> g_serials{0};

TransformBits bits_of(const b2Transform& xf) {
  return {std::bit_cast<std::uint32_t>(xf.p.x), std::bit_cast<std::uint32_t>(xf.p.y), std::bit_cast<std::uint32_t>(xf.q.s),
          std::bit_cast<std::uint32_t>(xf.q.c)};
}

Entry* entry_of(int32 proxy) { return proxy >= 0 && proxy < kEntries ? &t_entries[proxy] : nullptr; }

using Definition = void (*)(b2Body*);

// The library's own b2Body::SynchronizeFixtures, looked up in libbox2d.so itself.
Definition library_definition() {
  static const Definition definition = [] {
    void* library = dlopen("libbox2d.so.2.4.1", RTLD_NOW | RTLD_NOLOAD);
    return library == nullptr ? nullptr
                              : reinterpret_cast<Definition>(dlsym(library, "_ZN6b2Body19SynchronizeFixturesEv"));
  }();
  return definition;
}

}  // namespace

bool box2d_synchronize_replaced() { return library_definition() != nullptr; }

std::uint64_t new_box2d_world_serial() { return g_serials.fetch_add(1, std::memory_order_relaxed) + 1; }

Box2dStepScope::Box2dStepScope(std::uint64_t serial) : previous_(t_world) { t_world = serial; }
Box2dStepScope::~Box2dStepScope() { t_world = previous_; }

void remember_box2d_bounds(bool on) { t_remember = on; }

Box2dRecalls box2d_recalls() { return t_recalls; }

}  // namespace omni::field::detail

void b2Body::SynchronizeFixtures() {
  using namespace omni::field::detail;
  const std::uint64_t world = t_world;
  const Definition library = library_definition();
  if (library == nullptr) {
    // Only if libbox2d.so.2.4.1 were not the library that called: omniteam's world refuses
    // to start then (World::create), so only someone else's b2World can get here.
    std::fputs("omniteam: Box2D's own b2Body::SynchronizeFixtures is not in libbox2d.so.2.4.1\n", stderr);
    std::abort();
  }
  if (world == 0 || !t_remember || (m_flags & e_awakeFlag) == 0) {
    library(this);
    return;
  }
  b2BroadPhase* broad_phase = &m_world->m_contactManager.m_broadPhase;
  // The body's rotation at the step's start: remembered under its first proxy.
  Entry* rotation =
      m_fixtureList != nullptr && m_fixtureList->m_proxyCount > 0 ? entry_of(m_fixtureList->m_proxies[0].proxyId) : nullptr;
  b2Transform xf1;
  if (rotation != nullptr && rotation->has_rotation && rotation->angle == std::bit_cast<std::uint32_t>(m_sweep.a0)) {
    xf1.q.s = rotation->sine;
    xf1.q.c = rotation->cosine;
    ++t_recalls.rotations;
  } else {
    ::sincosf(m_sweep.a0, &xf1.q.s, &xf1.q.c);  // b2Rot::Set, as the library's compiler made it
  }
  xf1.p = m_sweep.c0 - b2Mul(xf1.q, m_sweep.localCenter);
  for (b2Fixture* f = m_fixtureList; f != nullptr; f = f->m_next) {
    for (int32 i = 0; i < f->m_proxyCount; ++i) {
      b2FixtureProxy* proxy = f->m_proxies + i;
      Entry* entry = entry_of(proxy->proxyId);
      b2AABB aabb1;
      if (entry != nullptr && entry->world == world && entry->fixture == f && entry->child == proxy->childIndex &&
          entry->transform == bits_of(xf1)) {
        aabb1.lowerBound.Set(entry->bound[0], entry->bound[1]);
        aabb1.upperBound.Set(entry->bound[2], entry->bound[3]);
        ++t_recalls.bounds;
      } else {
        f->m_shape->ComputeAABB(&aabb1, xf1, proxy->childIndex);
      }
      b2AABB aabb2;
      f->m_shape->ComputeAABB(&aabb2, m_xf, proxy->childIndex);
      if (entry != nullptr) {
        entry->world = world;
        entry->fixture = f;
        entry->child = proxy->childIndex;
        entry->transform = bits_of(m_xf);
        entry->bound[0] = aabb2.lowerBound.x;
        entry->bound[1] = aabb2.lowerBound.y;
        entry->bound[2] = aabb2.upperBound.x;
        entry->bound[3] = aabb2.upperBound.y;
      }
      proxy->aabb.Combine(aabb1, aabb2);
      const b2Vec2 displacement = aabb2.GetCenter() - aabb1.GetCenter();
      broad_phase->MoveProxy(proxy->proxyId, proxy->aabb, displacement);
    }
  }
  // Where the step left the body: Box2D keeps m_xf.q the rotation of m_sweep.a
  // (SynchronizeTransform) wherever it synchronises the fixtures.
  if (rotation != nullptr) {
    rotation->has_rotation = true;
    rotation->angle = std::bit_cast<std::uint32_t>(m_sweep.a);
    rotation->sine = m_xf.q.s;
    rotation->cosine = m_xf.q.c;
  }
}
