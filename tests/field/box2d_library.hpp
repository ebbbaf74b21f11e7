#pragma once
// For the tests of omniteam's replacements of Box2D functions (field/detail/box2d_*.cpp):
// the library's own definition of a symbol, the one the program's code reaches, and the
// bodies those tests set up.

#include <dlfcn.h>

#include <box2d/box2d.h>

namespace omni::field::testing {

/// The definition in libbox2d.so.2.4.1 itself (already loaded by the test), or null.
inline void* box2d_library_symbol(const char* mangled_name) {
  void* library = dlopen("libbox2d.so.2.4.1", RTLD_NOW | RTLD_NOLOAD);
  return library == nullptr ? nullptr : dlsym(library, mangled_name);
}

/// The definition the dynamic loader binds the name to: the program's, where it has one.
inline void* bound_symbol(const char* mangled_name) { return dlsym(RTLD_DEFAULT, mangled_name); }

/// A dynamic body with one circle of `radius` [m] (density 1) at `position`.
inline b2Body* add_ball(b2World& world, b2Vec2 position, float radius, bool allow_sleep = true) {
  b2BodyDef def;
  def.type = b2_dynamicBody;
  def.allowSleep = allow_sleep;
  def.position = position;
  b2Body* body = world.CreateBody(&def);
  b2CircleShape circle;
  circle.m_radius = radius;
  body->CreateFixture(&circle, 1.0f);
  return body;
}

}  // namespace omni::field::testing
